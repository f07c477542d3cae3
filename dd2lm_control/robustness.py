"""Robustness of the closed loop to parameter errors (§4.4, figures 4.25-4.26).

Each of the arm's :func:`variations` — for the DD2lm mm, m2, k2_1, k2_2 and
the stiction levels (f1, f2) of each joint; for another arm the masses link 1
carries, each motor constant and each joint's stiction levels, the keys of
the Monte-Carlo's default spreads — is halved and doubled in the simulated
arm while the controller and the observer keep the nominal parameters, as a
real controller would keep its own; every variant runs the scenario's first
run in its own process (concurrent.futures) with the same noise seed, and is
compared with the nominal run. A worker rebuilds the nominal arm model from
its parameters, backend and file (a bond-graph model does not pickle) and
runs the variant through ``RunSpec.overrides``: the arm alone gets a model of
the perturbed values, set wherever they live (:mod:`dd2lm_sim.arm_variant`).
"""
from __future__ import annotations

import re
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

FACTORS = (0.5, 2.0)
_STICTION = re.compile(r"f[12]_([1-9][0-9]*)")


def variations(model) -> dict[str, tuple[str, ...]]:
    """label -> the keys scaled together, for the arm of ``model`` (an ArmModel): each key of
    the Monte-Carlo's default spreads on its own, a joint's two stiction levels together as
    ``stiction j``."""
    from dd2lm_control.montecarlo import default_spreads

    out: dict[str, tuple[str, ...]] = {}
    for key in default_spreads(model):
        hit = _STICTION.fullmatch(key)
        label = f"stiction {hit.group(1)}" if hit else key
        out[label] = out.get(label, ()) + (key,)
    return out


@dataclass(frozen=True)
class Variant:
    """One run: ``label`` and ``factor`` (None for nominal); t [s], q, q_ref (N, n) [rad]."""
    label: str
    factor: float | None
    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray

    @property
    def rms_error(self) -> np.ndarray:
        """RMS tracking error θd − θ per joint [rad]."""
        return np.sqrt(np.mean((self.q_ref - self.q) ** 2, axis=0))


def overrides(model, label: str, factor: float) -> dict[str, float]:
    """The values of variation ``label`` of ``model``'s arm multiplied by ``factor``:
    ``{key: value}`` (:func:`dd2lm_sim.arm_variant.arm_keys`' keys)."""
    from dd2lm_sim.arm_variant import nominal_values

    return {key: value * factor for key, value in nominal_values(model, variations(model)[label]).items()}


def _evaluate(task) -> Variant:
    """Worker: run the scenario's first run with the arm of one variant; the controller and
    the observer keep the nominal model."""
    from dd2lm_control.experiments import build_runs, run
    from dd2lm_sim.arm_model import build_arm_model

    scenario, options, (params, backend, model_file), label, factor, friction = task
    nominal = build_arm_model(params, backend, model_file)
    spec = build_runs(scenario, nominal, options)[0]          # controller on the nominal model
    if friction is not None:
        spec = replace(spec, arm=replace(spec.arm, friction=friction))
    if factor is not None:                                    # the arm alone is perturbed
        spec = replace(spec, overrides={**(spec.overrides or {}), **overrides(nominal, label, factor)})
    result = run(spec, nominal)
    return Variant(label, factor, result.t, result.q, result.q_ref)


def sweep(scenario: str, model, options, friction: str | None = None, jobs: int | None = None,
          labels=None, factors=FACTORS) -> tuple[Variant, list[Variant]]:
    """The nominal run and every (label, factor) variant of the nominal arm ``model``
    (an ArmModel), evaluated in ``jobs`` processes; ``labels`` of :func:`variations`
    (None: all of them)."""
    known = variations(model)
    labels = tuple(known) if labels is None else tuple(labels)
    for label in labels:
        if label not in known:
            raise ValueError(f"unknown parameter '{label}' for this arm; choose from {', '.join(known)}")
    for factor in factors:
        if not factor > 0:
            raise ValueError(f"factor {factor!r} must be > 0")
    source = (model.params, model.backend, model.model_file)   # a bond-graph model does not pickle
    tasks = [(scenario, options, source, None, None, friction)]
    tasks += [(scenario, options, source, label, f, friction) for label in labels for f in factors]
    from dd2lm_control.experiments import build_runs
    build_runs(scenario, model, options)                  # a bad scenario fails here, not in a worker
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        results = list(pool.map(_evaluate, tasks))
    return results[0], results[1:]


def table(nominal: Variant, variants: list[Variant]) -> list[dict]:
    """Per variant: RMS tracking error per joint, its change from nominal [%], and the RMS
    deviation from the nominal trajectory [rad]."""
    base = nominal.rms_error
    zeros = [0.0] * len(base)
    rows = [{"parameter": "nominal", "factor": 1.0, "rms_error": base.tolist(),
             "change_percent": zeros, "rms_from_nominal": zeros}]
    for v in variants:
        e = v.rms_error
        rows.append({"parameter": v.label, "factor": v.factor, "rms_error": e.tolist(),
                     "change_percent": (100.0 * (e - base) / base).tolist(),
                     "rms_from_nominal": np.sqrt(np.mean((v.q - nominal.q) ** 2, axis=0)).tolist()})
    return rows


def plot(out_dir: str | Path, nominal: Variant, variants: list[Variant], per_figure: int = 3,
         arm: str = "the DD2lm") -> list[Path]:
    """Figures like 4.25-4.26: link positions for ×factor against nominal and the set point
    (``arm``: the arm's name, for the title)."""
    from dd2lm_control.plotting import TIME_LABEL, pyplot, save

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    labels = list(dict.fromkeys(v.label for v in variants))
    paths = []
    for start in range(0, len(labels), per_figure):
        group = labels[start:start + per_figure]
        joints = nominal.q.shape[1]
        fig, axes = pyplot().subplots(len(group), joints, sharex=True,
                                      figsize=(5 * joints, 2.6 * len(group)), squeeze=False)
        for row, label in zip(axes, group):
            for j, ax in enumerate(row):
                ax.plot(nominal.t, nominal.q_ref[:, j], "k--", lw=0.8, label="set point")
                ax.plot(nominal.t, nominal.q[:, j], "k-", lw=1.0, label="nominal")
                for k, v in enumerate(x for x in variants if x.label == label):
                    ax.plot(v.t, v.q[:, j], f"C{k}", lw=1.0, label=f"{label} ×{v.factor:g}")
                ax.set_ylabel(f"link {j + 1} [rad]")
                ax.grid(alpha=0.3)
                ax.legend(loc="best", fontsize=7)
        for ax in axes[-1]:
            ax.set_xlabel(TIME_LABEL)
        fig.suptitle(f"Robustness on {arm}: closed loop with one arm parameter halved or doubled")
        paths.append(save(fig, out / f"robustness_{start // per_figure + 1}.png"))
    return paths
