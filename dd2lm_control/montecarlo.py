"""Monte-Carlo robustness: the closed loop over many plausible arms (issue 18, §3).

§4.4 halves and doubles one parameter at a time (:mod:`dd2lm_control.robustness`);
this draws whole parameter sets. Each sample's arm has every parameter of
``spreads`` drawn uniformly within ±FRACTION of its nominal value (the
others nominal); the controller and the observer keep the nominal values,
as a real controller keeps its own model. The arm is the DD2lm or that of a
bond-graph model file (n joints); a spread key is one of the arm's parameters
(:func:`dd2lm_sim.arm_variant.arm_keys`: its model file's, e.g. ``m2`` or ``J3``
of an imported arm, and its joints' motor and friction values), set everywhere
it lives (:func:`~dd2lm_sim.arm_variant.arm_variant`). Every sample runs the
scenario's first run once, with noise seed ``seed + 1 + i``; the samples run as
batches of arms stepped together
(:func:`dd2lm_control.experiments.batch_loop.run_batch`), the batches in ``jobs``
processes.
"""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

#: relative spreads (±, uniform) of the default draws: masses, motor constants, stiction levels
MASS_SPREAD, MOTOR_SPREAD, STICTION_SPREAD = 0.2, 0.1, 0.5
METRICS = ("rms_error", "max_error", "final_error")
#: parameters a row of montecarlo_params.png
PLOT_COLUMNS = 6


def default_spreads(model) -> dict[str, float]:
    """The default draws of ``model``'s arm: the masses link 1 carries (the DD2lm's second motor
    ``mm`` and the outer links' ``m2`` ... ``mn``, as §4.4 varies mm and m2) ±20 %, each
    joint's motor constant ``k2_j`` ±10 % and stiction levels ``f1_j``, ``f2_j`` ±50 % (those of
    them the arm has; for the DD2lm mm, m2, k2_1, k2_2, f1_1, f2_1, f1_2, f2_2)."""
    from dd2lm_sim.arm_variant import arm_keys

    keys, n = arm_keys(model), model.n_joints
    out = {k: MASS_SPREAD for k in ("mm", *(f"m{j}" for j in range(2, n + 1))) if k in keys}
    out.update({f"k2_{j}": MOTOR_SPREAD for j in range(1, n + 1) if f"k2_{j}" in keys})
    for j in range(1, n + 1):
        out.update({k: STICTION_SPREAD for k in (f"f1_{j}", f"f2_{j}") if k in keys})
    return out


def parse_spreads(items, model=None) -> dict[str, float]:
    """``KEY=FRACTION`` strings as {key: fraction}; a fraction is in [0, 1); with ``model``
    (an ArmModel) each key must be one of its arm's parameters (:func:`check_spreads`)."""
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
        if not 0.0 <= fraction < 1.0:
            raise ValueError(f"--spread {key}={text}: the fraction must be in [0, 1) (a relative "
                             "half-width: the value is drawn within ±FRACTION of nominal)")
        out[key] = fraction
    if model is not None:
        check_spreads(model, out)
    return out


def check_spreads(model, spreads) -> dict[str, float]:
    """The nominal value of each key of ``spreads`` on ``model``'s arm; a ValueError naming the
    first key that is not a parameter of the arm, and the allowed keys."""
    from dd2lm_sim.arm_variant import nominal_values

    try:
        return nominal_values(model, spreads)
    except ValueError as exc:
        raise ValueError(f"--spread: {exc}") from None


def draw(model, spreads: dict[str, float], samples: int, seed: int) -> list[dict[str, float]]:
    """``samples`` value sets {key: value} for ``model``'s arm, each key uniform in
    nominal·[1 − f, 1 + f]."""
    if samples < 1:
        raise ValueError(f"--samples {samples} must be >= 1")
    values = check_spreads(model, spreads)
    rng = np.random.default_rng(seed)
    keys = list(spreads)
    nominal = np.array([values[k] for k in keys])
    factors = 1.0 + rng.uniform(-1.0, 1.0, (samples, len(keys))) * np.array([spreads[k] for k in keys])
    return [dict(zip(keys, (nominal * f).tolist())) for f in factors]


def _batch(task):
    """Worker: one batch of samples of the scenario's first run."""
    from dd2lm_control.experiments.batch_loop import run_batch
    from dd2lm_sim.arm_model import build_arm_model

    from dd2lm_sim.arm_variant import arm_variant

    scenario, options, (params, backend, model_file), friction, drawn, seeds = task
    nominal = build_arm_model(params, backend, model_file)
    spec = scenario_spec(scenario, nominal, options, friction)
    base = spec.overrides or {}
    arms = [arm_variant(nominal, {**base, **values}, strict=False) for values in drawn]
    result = run_batch(spec, nominal, [a.params for a in arms], seeds,
                       model_values=[a.model_values for a in arms])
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
    """Run ``samples`` arms drawn around ``model``'s parameters through ``scenario``'s first run
    (``spreads``: {key: fraction}, default :func:`default_spreads`).

    Returns ``{"samples": [{"params": {...}, "seed": s, "metrics": {...}}, ...], "summary":
    {...}, ...}``: per sample the drawn parameters, its noise seed and its RMS, largest and
    final tracking error per joint [rad]; the summary gives per metric and joint the mean,
    std, median, 5th and 95th percentiles and the worst sample; also the scenario, the model
    file (None: the DD2lm's), the joints' names, the spreads, the parameters' nominal values
    and the seed.
    """
    spreads = dict(default_spreads(model) if spreads is None else spreads)
    if jobs < 1 or batch < 1:
        raise ValueError(f"jobs = {jobs} and batch = {batch} must be >= 1")
    scenario_spec(scenario, model, options, friction)      # a bad scenario fails here, not in a worker
    drawn = draw(model, spreads, samples, seed)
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
    return {"scenario": scenario, "model_file": None if model.model_file is None else str(model.model_file),
            "joints": list(model.joint_names), "spreads": spreads,
            "nominal": check_spreads(model, spreads), "seed": seed, "samples": rows,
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


def arm_name(model_file) -> str:
    """The arm of ``model_file`` for a plot's title: the file's name, or the DD2lm (None)."""
    return Path(model_file).name if model_file else "the DD2lm"


def plot(out_dir: str | Path, report: dict) -> list[Path]:
    """``montecarlo_hist.png``: the RMS tracking error's histogram per joint;
    ``montecarlo_params.png``: each joint's RMS error against each drawn parameter (as a
    fraction of its nominal value; at most :data:`PLOT_COLUMNS` parameters a row)."""
    from dd2lm_control.plotting import pyplot, save

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rms = np.array([s["metrics"]["rms_error"] for s in report["samples"]])
    n, nj = rms.shape
    fig, axes = pyplot().subplots(1, nj, figsize=(max(10.0, 3.6 * nj), 3.6), squeeze=False)
    for j, ax in enumerate(axes[0]):
        ax.hist(rms[:, j], bins=max(10, min(60, n // 10)), color=f"C{j}")
        ax.axvline(np.median(rms[:, j]), color="k", lw=1.0, label="median")
        ax.set_xlabel(f"RMS tracking error, joint {j + 1} [rad]")
        ax.set_ylabel("samples")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    arm = arm_name(report.get("model_file"))
    fig.suptitle(f"Monte-Carlo: {report['scenario']} on {arm}, {n} arms")
    paths = [save(fig, out / "montecarlo_hist.png")]
    keys = list(report["spreads"])
    cols = min(len(keys), PLOT_COLUMNS)
    blocks = -(-len(keys) // cols)
    fig, axes = pyplot().subplots(nj * blocks, cols, figsize=(2.6 * cols, 2.4 * nj * blocks),
                                  squeeze=False, sharey="row")
    for k, key in enumerate(keys):
        block, c = divmod(k, cols)
        values = np.array([s["params"][key] for s in report["samples"]]) / report["nominal"][key]
        for j in range(nj):
            ax = axes[block * nj + j][c]
            ax.plot(values, rms[:, j], ".", ms=2, color=f"C{j}")
            ax.grid(alpha=0.3)
            if j == nj - 1:
                ax.set_xlabel(f"{key} / nominal")
            if c == 0:
                ax.set_ylabel(f"RMS error j{j + 1} [rad]")
    for k in range(len(keys), blocks * cols):          # the last row's empty places
        for j in range(nj):
            axes[(blocks - 1) * nj + j][k % cols].set_visible(False)
    fig.suptitle(f"Monte-Carlo on {arm}: tracking error against each drawn parameter")
    paths.append(save(fig, out / "montecarlo_params.png"))
    return paths
