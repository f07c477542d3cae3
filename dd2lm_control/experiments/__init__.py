"""Offline experiments: controller + observer + simulated arm in one process.

``run_scenario(name, model, options, out_dir)`` runs every run of a
scenario (see :mod:`.scenarios`) on the nominal arm model (an
:class:`~dd2lm_sim.arm_model.ArmModel` built once), and, given an output directory, writes
per run a bag with the stack's topics and PNG plots, plus ``metrics.json``
and comparison plots for the scenario.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

from dd2lm_control.experiments.loop import RunResult, RunSpec, run
from dd2lm_control.experiments.metrics import metrics
from dd2lm_control.experiments.scenarios import SCENARIOS, ScenarioOptions, build_runs

__all__ = ["SCENARIOS", "ScenarioOptions", "RunSpec", "RunResult", "run", "metrics",
           "build_runs", "run_scenario"]


def _slug(label: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", label.lower()).strip("-")


def run_scenario(name: str, model, options: ScenarioOptions | None = None,
                 out_dir: str | Path | None = None, write_bag: bool = True,
                 plots: bool = True) -> tuple[dict, list[RunResult]]:
    """Run scenario ``name`` on ``model``; returns its report (config and metrics per run) and results."""
    from dd2lm_control.experiments import run_output

    options = options or ScenarioOptions()
    specs = build_runs(name, model, options)
    results = [run(spec, model) for spec in specs]
    report = {"scenario": name, "description": SCENARIOS[name][0], "runs": []}
    root = Path(out_dir) / name if out_dir is not None else None
    if root is not None:
        root.mkdir(parents=True, exist_ok=True)
    for res in results:
        entry = {"config": run_output.summary(res), "metrics": metrics(res)}
        if root is not None:
            run_dir = root / _slug(res.spec.label)
            run_dir.mkdir(exist_ok=True)
            files = []
            if write_bag:
                files.append(run_output.write_bag(res, run_dir / "bag", entry["config"]))
            if plots:
                files += run_output.plot_run(res, run_dir, f"{name} ({res.spec.label})")
            entry["files"] = [str(f) for f in files]
        report["runs"].append(entry)
    if root is not None:
        if plots and len(results) > 1:
            report["comparison_plot"] = str(run_output.plot_comparison(results, root, name))
        if plots and all(r.v_obs is not None for r in results) and name.startswith("observer"):
            report["observer_plot"] = str(run_output.plot_observer(results, root, name))
        (root / "metrics.json").write_text(json.dumps(report, indent=2))
    return report, results
