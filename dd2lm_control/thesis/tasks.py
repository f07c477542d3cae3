"""The thesis's results as tasks: each computes a few rows (sharing its runs) and their figures.

A :class:`Task` names the rows it makes before it runs, so ``--only ID``
picks the tasks to run without running the others. :func:`run_tasks` runs
tasks in ``jobs`` processes (longest first) and returns their rows in the
registry's order; a task that fails is reported by name, with its error,
instead of its rows.
"""
from __future__ import annotations

import importlib
import time
import traceback
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

#: chapter key -> heading of its report section, in report order
CHAPTERS = {
    "model": "Chapters 2-3 and appendix A: the model and the arm",
    "ch4": "Chapter 4: identification, validation, robustness",
    "ch5": "Chapter 5: the observer",
    "appc": "Appendix C: anti-aliasing filters",
    "ch6": "Chapter 6: computed torque",
    "distributed": "The distributed system (§3.5, §5.4.1, §6.4.3)",
}
#: the modules whose ``TASKS`` make up the registry, in report order
MODULES = ("model", "chapter4", "chapter5", "appendix_c", "chapter6", "distributed")


@dataclass(frozen=True)
class Context:
    """What a task needs besides its own code: where figures go (None: no figures)."""
    figures: Path | None = None

    def figure(self, name: str) -> Path | None:
        """Path for figure ``name`` (a .png), or None when figures are off."""
        if self.figures is None:
            return None
        self.figures.mkdir(parents=True, exist_ok=True)
        return self.figures / name


@dataclass(frozen=True)
class Task:
    """``fn(ctx) -> [Row]`` making exactly the rows ``ids``; ``cost`` [s] a rough run time."""
    name: str
    chapter: str
    ids: tuple[str, ...]
    fn: Callable
    cost: float = 1.0


@dataclass
class TaskResult:
    name: str
    rows: list = field(default_factory=list)
    seconds: float = 0.0
    error: str = ""


def task(chapter: str, ids, cost: float = 1.0):
    """Decorator: register ``fn`` as a :class:`Task` in its module's ``TASKS``."""
    def wrap(fn):
        import sys
        module = sys.modules[fn.__module__]
        module.__dict__.setdefault("TASKS", []).append(
            Task(f"{fn.__module__.rsplit('.', 1)[-1]}.{fn.__name__}", chapter, tuple(ids), fn, cost))
        return fn
    return wrap


def registry() -> list[Task]:
    """Every task, in report order."""
    tasks = []
    for name in MODULES:
        tasks += importlib.import_module(f"dd2lm_control.thesis.{name}").TASKS
    ids = [i for t in tasks for i in t.ids]
    dupes = sorted({i for i in ids if ids.count(i) > 1})
    if dupes:
        raise RuntimeError(f"row ids made by more than one task: {', '.join(dupes)}")
    return tasks


def row_ids() -> list[str]:
    return [i for t in registry() for i in t.ids]


def select(only=None) -> list[Task]:
    """The tasks that make the rows ``only`` (all when None); an unknown id is a ValueError."""
    tasks = registry()
    if not only:
        return tasks
    known = {i for t in tasks for i in t.ids}
    unknown = [i for i in only if i not in known]
    if unknown:
        raise ValueError(f"unknown row id {unknown[0]!r}; `dd2lm thesis --list` names them")
    wanted = set(only)
    return [t for t in tasks if wanted & set(t.ids)]


@lru_cache(maxsize=1)
def nominal_model():
    """The arm model of the default parameters, built once per process."""
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.params import load_params
    return build_arm_model(load_params())


def _run_one(args) -> TaskResult:
    name, figures = args
    t0 = time.perf_counter()
    task = next(t for t in registry() if t.name == name)
    try:
        rows = list(task.fn(Context(None if figures is None else Path(figures))))
        got = [r.id for r in rows]
        if got != list(task.ids):
            raise RuntimeError(f"task {name} made rows {got}, declared {list(task.ids)}")
        return TaskResult(name, rows, time.perf_counter() - t0)
    except Exception:
        return TaskResult(name, [], time.perf_counter() - t0, traceback.format_exc(limit=6))


def run_tasks(tasks: list[Task], jobs: int = 1, figures: Path | None = None) -> list[TaskResult]:
    """Run ``tasks`` in ``jobs`` processes; results in the order of ``tasks``."""
    if jobs < 1:
        raise ValueError(f"jobs = {jobs} must be >= 1")
    order = sorted(tasks, key=lambda t: -t.cost)
    args = [(t.name, None if figures is None else str(figures)) for t in order]
    if jobs == 1 or len(tasks) == 1:
        done = [_run_one(a) for a in args]
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            done = list(pool.map(_run_one, args))
    by_name = {r.name: r for r in done}
    return [by_name[t.name] for t in tasks]
