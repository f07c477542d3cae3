"""The thesis's loop closed: identify the arm's friction, then control with it (ch 4 -> ch 6).

:func:`run_pipeline` runs, offline and deterministic for a seed:

1. the identification runs of §4.2.3 on the simulated hardware (scenarios
   ``identification-joint1`` and ``identification-joint2``, bags written);
2. ``identify`` on each bag (svf; joint 2 on the differentiated angle, its
   tachometer being too noisy, as in the thesis), written as one parameter
   overlay (:mod:`.overlay`) — the friction the controller and observer get
   comes from the arm's recorded runs, not from the simulator's file;
3. the demo's closed loop (:data:`DEMO`: computed torque kp 25, kv 10 on
   the observer's RK4 estimate, poles −40, demanding profile, the arm with
   stiction behind the simulated DAQ at 1 kHz) twice: ``before`` — the
   model's viscous friction only, the observer viscous — and ``after`` — the
   identified overlay, Coulomb compensation on θ̇d's sign and the observer's
   smooth friction law.

It returns the identified values and both runs' tracking metrics; `dd2lm
friction-pipeline` prints them and docs/friction-pipeline.md gives the figures.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: The identification run of each joint and how its bag is identified.
IDENTIFICATION = ((1, "identification-joint1", "measured"), (2, "identification-joint2", "angle"))


@dataclass(frozen=True)
class DemoLoop:
    """The demo's closed loop (config/stack/computed_torque*.yaml) as an offline run."""
    kp: tuple[float, float] = (25.0, 25.0)      # [1/s²]
    kv: tuple[float, float] = (10.0, 10.0)      # [1/s]
    poles: tuple = (-40.0,) * 4                 # [1/s]
    outputs: str = "th1,th2,w1"
    profile: str = "demanding"
    seed: int = 1
    rate_hz: float = 1000.0
    coulomb_width: float = 0.05                 # [rad/s], the controller's zero crossing
    friction_width: float | None = None         # [rad/s], the observer's (None: its default)
    ki: tuple[float, float] = (0.0, 0.0)        # [1/s³]
    options: dict = field(default_factory=dict)


DEMO = DemoLoop()


def identify_bag(bag, joint: int, velocity: str, params, method: str = "svf"):
    """One joint's :class:`IdentificationResult` from a bag (the `dd2lm identify` defaults)."""
    from dd2lm_control.identification import fit, motor_constants, prepare_record, record_from_bag

    record = record_from_bag(bag, joint)
    _, prepared, thr = prepare_record(record, velocity=velocity)
    return fit(prepared, motor_constants(params, joint), method, joint, thr)


def closed_loop(arm_model, model_params, compensate: bool, loop: DemoLoop = DEMO):
    """One run of ``loop`` on ``arm_model`` (the simulated arm), its controller and observer
    on ``model_params``; ``compensate``: Coulomb compensation and the smooth observer law."""
    from dd2lm_control.controllers import make_controller
    from dd2lm_control.experiments import RunSpec, run
    from dd2lm_control.experiments.arms import ArmSpec, MeasurementNoise
    from dd2lm_control.observer import observer_form
    from dd2lm_control.trajectories import make_profile
    from dd2lm_sim.arm_model import build_arm_model

    model = build_arm_model(model_params)
    extra = {"coulomb": True, "coulomb_width": loop.coulomb_width, "ki": loop.ki} if compensate else {}
    controller = make_controller("computed_torque", model, kp=loop.kp, kv=loop.kv, **extra)
    form = observer_form(model_params, "bondgraph", "smooth" if compensate else "viscous",
                         width=loop.friction_width)
    spec = RunSpec("after" if compensate else "before", make_profile(loop.profile), controller,
                   feedback="observed", arm=ArmSpec(kind="daq", friction="stiction", noise=MeasurementNoise()),
                   observer={"form": form, "poles": loop.poles, "outputs": loop.outputs, "integrator": "rk4"},
                   rate=loop.rate_hz, seed=loop.seed)
    return run(spec, arm_model)


def tracking(result) -> dict:
    """RMS, max and final |θd − θ| [rad] per joint of a run."""
    e = result.q_ref - result.q
    return {"rms_rad": np.sqrt(np.mean(e ** 2, axis=0)).tolist(),
            "max_rad": np.abs(e).max(axis=0).tolist(), "final_rad": np.abs(e[-1]).tolist()}


def run_pipeline(out_dir, params=None, seed: int = 0, loop: DemoLoop = DEMO,
                 overlay: str | Path | None = None) -> dict:
    """Identification runs -> overlay -> closed loop before and after, under ``out_dir``.

    ``params``: the simulated arm's parameters (default config/dd2lm.yaml);
    ``seed``: the identification runs' noise; ``overlay``: where the overlay
    goes (default ``out_dir/identified.yaml``). Writes ``pipeline.json``.
    """
    from dd2lm_control.experiments import ScenarioOptions, run_scenario
    from dd2lm_control.identification.overlay import write_overlay
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.params import load_params

    out = Path(out_dir)
    base = params if params is not None else load_params()
    arm = build_arm_model(base)
    overlay = Path(overlay) if overlay is not None else out / "identified.yaml"
    if overlay.exists():
        overlay.unlink()   # one pipeline, one overlay
    identified = {}
    for joint, scenario, velocity in IDENTIFICATION:
        report, _ = run_scenario(scenario, arm, ScenarioOptions(seed=seed), out, plots=False)
        bag = Path(report["runs"][0]["files"][0])
        result = identify_bag(bag, joint, velocity, base)
        shown = f"{bag} (dd2lm simulate --scenario {scenario} --seed {seed}; velocity {velocity})"
        write_overlay(overlay, result, shown, "state variable filter, eq 4.9")
        identified[f"joint{joint}"] = {"I": result.I, "B": result.B, "f1": result.f1, "f2": result.f2,
                                       "bag": str(bag)}
    model_params = _overlaid(base, overlay)
    before = tracking(closed_loop(arm, base, False, loop))
    after = tracking(closed_loop(arm, model_params, True, loop))
    summary = {"overlay": str(overlay), "identified": identified, "before": before, "after": after,
               "simulator": {k: list(getattr(base.friction, k)) for k in ("B", "f1", "f2")}}
    (out / "pipeline.json").write_text(json.dumps(summary, indent=2))
    return summary


def _overlaid(params, overlay):
    """``params`` with an overlay's keys on top."""
    from dd2lm_control.identification.overlay import read_overlay
    from dd2lm_sim.params import apply_overrides
    return apply_overrides(params, {k: v for k, (v, _) in read_overlay(overlay).items()})
