"""Monte-Carlo robustness: the closed loop over many plausible arms (issue 18, §3).

§4.4 halves and doubles one parameter at a time (:mod:`dd2lm_control.robustness`);
this draws whole parameter sets. Each sample's arm has every parameter of
``spreads`` drawn uniformly within ±FRACTION of its nominal value (the
others nominal); the controller and the observer keep the nominal values,
as a real controller keeps its own model. Every sample runs the scenario's
first run once, with noise seed ``seed + 1 + i``; the samples run as batches of
arms stepped together (:func:`dd2lm_control.experiments.batch_loop.run_batch`),
the batches in ``jobs`` processes.
"""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

#: parameter -> default relative spread (±, uniform): masses, motor constants, stiction levels
DEFAULT_SPREADS = {"mm": 0.2, "m2": 0.2, "k2_1": 0.1, "k2_2": 0.1,
                   "f1_1": 0.5, "f2_1": 0.5, "f1_2": 0.5, "f2_2": 0.5}
METRICS = ("rms_error", "max_error", "final_error")


def parse_spreads(items) -> dict[str, float]:
    """``KEY=FRACTION`` strings as {key: fraction}; a fraction is in [0, 1)."""
    from dd2lm_sim.params import resolve_key

    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        try:
            fraction = float(text)
        except ValueError:
            fraction = None
        if not sep or not key or fraction is None:
            raise ValueError(f"--spread '{item}' must look like KEY=FRACTION, e.g. mm=0.2")
        resolve_key(key)
        if not 0.0 <= fraction < 1.0:
            raise ValueError(f"--spread {key}={text}: the fraction must be in [0, 1) (a relative "
                             "half-width: the value is drawn within ±FRACTION of nominal)")
        out[key] = fraction
    return out


def nominal_value(params, key: str) -> float:
    """The nominal value of parameter ``key`` (``mm`` or ``arm.mm``) in ``params``."""
    from dd2lm_sim.params import resolve_key

    group, leaf = resolve_key(key)
    value = getattr(getattr(params, group), leaf)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"parameter {key} = {value!r} is not a number to spread")
    return float(value)


def draw(params, spreads: dict[str, float], samples: int, seed: int) -> list[dict[str, float]]:
    """``samples`` override sets {key: value}, each key uniform in nominal·[1 − f, 1 + f]."""
    if samples < 1:
        raise ValueError(f"--samples {samples} must be >= 1")
    rng = np.random.default_rng(seed)
    keys = list(spreads)
    nominal = np.array([nominal_value(params, k) for k in keys])
    factors = 1.0 + rng.uniform(-1.0, 1.0, (samples, len(keys))) * np.array([spreads[k] for k in keys])
    return [dict(zip(keys, (nominal * f).tolist())) for f in factors]


def _batch(task):
    """Worker: one batch of samples of the scenario's first run."""
    from dd2lm_control.experiments.batch_loop import run_batch
    from dd2lm_sim.arm_model import build_arm_model

    scenario, options, (params, backend, model_file), friction, overrides, seeds = task
    nominal = build_arm_model(params, backend, model_file)
    spec = scenario_spec(scenario, nominal, options, friction)
    base = spec.overrides or {}
    result = run_batch(spec, nominal, [params.replace(**{**base, **o}) for o in overrides], seeds)
    return {m: getattr(result, m) for m in METRICS}


def scenario_spec(scenario: str, model, options, friction: str | None = None):
    """The scenario's first run on the nominal ``model``, with ``friction`` in the arm if given."""
    from dd2lm_control.experiments import build_runs
    from dd2lm_control.experiments.batch_loop import check_batchable

    spec = build_runs(scenario, model, options)[0]
    if friction is not None:
        spec = replace(spec, arm=replace(spec.arm, friction=friction))
    check_batchable(spec)
    return spec


def monte_carlo(scenario: str, model, options, samples: int, seed: int = 0, spreads=None,
                friction: str | None = None, jobs: int = 1, batch: int = 500) -> dict:
    """Run ``samples`` arms drawn around ``model``'s parameters through ``scenario``'s first run.

    Returns ``{"samples": [{"params": {...}, "seed": s, "metrics": {...}}, ...], "summary":
    {...}}``: per sample the drawn parameters, its noise seed and its RMS, largest and final
    tracking error per joint [rad]; the summary gives per metric and joint the mean, std,
    median, 5th and 95th percentiles and the worst sample.
    """
    spreads = dict(DEFAULT_SPREADS if spreads is None else spreads)
    if jobs < 1 or batch < 1:
        raise ValueError(f"jobs = {jobs} and batch = {batch} must be >= 1")
    scenario_spec(scenario, model, options, friction)      # a bad scenario fails here, not in a worker
    drawn = draw(model.params, spreads, samples, seed)
    seeds = [seed + 1 + i for i in range(samples)]
    source = (model.params, model.backend, model.model_file)
    size = min(batch, -(-samples // jobs))
    tasks = [(scenario, options, source, friction, drawn[i:i + size], seeds[i:i + size])
             for i in range(0, samples, size)]
    if jobs == 1:
        parts = [_batch(t) for t in tasks]
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            parts = list(pool.map(_batch, tasks))
    metrics = {m: np.concatenate([p[m] for p in parts]) for m in METRICS}
    rows = [{"params": drawn[i], "seed": seeds[i],
             "metrics": {m: metrics[m][i].tolist() for m in METRICS}} for i in range(samples)]
    return {"scenario": scenario, "spreads": spreads, "seed": seed, "samples": rows,
            "summary": summary(metrics)}


def summary(metrics: dict[str, np.ndarray]) -> dict:
    """Per metric and joint: mean, std, median, p5, p95 and max [rad], and the worst sample."""
    out = {}
    for name, values in metrics.items():
        out[name] = {"mean": values.mean(axis=0).tolist(), "std": values.std(axis=0).tolist(),
                     "median": np.median(values, axis=0).tolist(),
                     "p5": np.percentile(values, 5, axis=0).tolist(),
                     "p95": np.percentile(values, 95, axis=0).tolist(),
                     "max": values.max(axis=0).tolist(),
                     "worst_sample": np.argmax(values, axis=0).tolist()}
    return out


def plot(out_dir: str | Path, report: dict) -> list[Path]:
    """``montecarlo_hist.png``: the RMS tracking error's histogram per joint;
    ``montecarlo_params.png``: each joint's RMS error against each drawn parameter."""
    from dd2lm_control.plotting import pyplot, save

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rms = np.array([s["metrics"]["rms_error"] for s in report["samples"]])
    n = len(rms)
    fig, axes = pyplot().subplots(1, 2, figsize=(10, 3.6))
    for j, ax in enumerate(axes):
        ax.hist(rms[:, j], bins=max(10, min(60, n // 10)), color=f"C{j}")
        ax.axvline(np.median(rms[:, j]), color="k", lw=1.0, label="median")
        ax.set_xlabel(f"RMS tracking error, joint {j + 1} [rad]")
        ax.set_ylabel("samples")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Monte-Carlo: {report['scenario']}, {n} arms")
    paths = [save(fig, out / "montecarlo_hist.png")]
    keys = list(report["spreads"])
    fig, axes = pyplot().subplots(2, len(keys), figsize=(2.6 * len(keys), 5.2), squeeze=False, sharey="row")
    for k, key in enumerate(keys):
        values = np.array([s["params"][key] for s in report["samples"]])
        for j in (0, 1):
            ax = axes[j][k]
            ax.plot(values, rms[:, j], ".", ms=2, color=f"C{j}")
            ax.grid(alpha=0.3)
            if j == 1:
                ax.set_xlabel(key)
            if k == 0:
                ax.set_ylabel(f"RMS error j{j + 1} [rad]")
    fig.suptitle("Monte-Carlo: tracking error against each drawn parameter")
    paths.append(save(fig, out / "montecarlo_params.png"))
    return paths
