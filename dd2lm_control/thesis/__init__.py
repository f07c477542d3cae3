"""The thesis's tables and figures rerun, each number beside ours (`dd2lm thesis`).

A chapter module (:mod:`.model`, :mod:`.chapter4`, :mod:`.chapter5`,
:mod:`.appendix_c`, :mod:`.chapter6`, :mod:`.distributed`) registers
:class:`~.tasks.Task` objects, each computing a few :class:`~.rows.Row`
objects from shared runs; :func:`rerun` runs the tasks (in processes) and
returns the rows as dicts, :mod:`.report` writes report.md and rows.json.
ROS-free: the CLI adds the ROS stack's figure beside the distributed row.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from dd2lm_control.thesis.tasks import CHAPTERS, registry, row_ids, run_tasks, select

__all__ = ["CHAPTERS", "Rerun", "registry", "rerun", "row_ids"]


@dataclass(frozen=True)
class Rerun:
    """The rows (dicts, registry order), failed tasks (name, traceback), wall time [s], jobs."""
    rows: list
    errors: list
    wall_s: float
    jobs: int


def rerun(only=None, jobs: int = 1, figures: Path | None = None) -> Rerun:
    """Run the tasks making the rows ``only`` (all when None) in ``jobs`` processes, figures
    into ``figures`` (None: no figures)."""
    t0 = time.perf_counter()
    results = run_tasks(select(only), jobs, figures)
    wanted = set(only) if only else None
    rows = [r.as_dict() for res in results for r in res.rows if wanted is None or r.id in wanted]
    errors = [(res.name, res.error) for res in results if res.error]
    return Rerun(rows, errors, time.perf_counter() - t0, jobs)
