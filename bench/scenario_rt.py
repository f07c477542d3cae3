"""The stack's closed loop offline: real-time factor against the 20× target.

The loop config/stack/computed_torque.yaml runs (read from it, with the nodes'
defaults for what it leaves out): computed torque with the file's gains on the
bond-graph inverse model, observed velocities from the observer of the file
(RK4, poles −40, fed back θ1, θ2, ω1), the demanding profile as the file sets it,
and the simulated arm as the hardware node runs it (stiction, RK4, behind the
simulated DAQ with its noise), at the file's rate, as
``dd2lm_control.experiments.run`` runs it (no bag, no plots). Prints the
real-time factor (simulated seconds per second of this process's CPU time, so
a loaded machine distorts it less; wall time too) as the median and spread of
``--repeats`` runs (≥ 5), its ratio to the 20× target, and the per-sample cost
of each stage, with the host's speed for plain Python at the time
(:func:`bench._stack_setup.python_speed`: a shared host's speed swings 2× and
more between phases, and this figure with it).
Run: ``python -m bench.scenario_rt [--seconds S] [--repeats N] [--config FILE]``.
"""
from __future__ import annotations

import time

import numpy as np

TARGET_RTF = 20.0


def _spec(model, setup: dict, seconds: float):
    from dd2lm_control.controllers import make_controller
    from dd2lm_control.experiments import RunSpec
    from dd2lm_control.experiments.arms import QUIET, ArmSpec, MeasurementNoise
    from dd2lm_control.trajectories import make_profile

    name, gains = setup["controller"]
    sim = setup["sim"]
    if sim["integrator"] != "rk4" or sim["backend"] != setup["model_backend"]:
        raise SystemExit(f"bench.scenario_rt: the offline DAQ arm runs RK4 on the controller's model; "
                         f"{setup['file']} asks for {sim['integrator']} on {sim['backend']}")
    feedback = "observed" if setup["velocity_source"] == "observed" else "measured"
    return RunSpec("bench", make_profile(setup["profile"][0], **setup["profile"][1]),
                   make_controller(name, model, **gains), feedback=feedback,
                   arm=ArmSpec(kind="daq", friction=sim["friction"],
                               noise=MeasurementNoise() if sim["noise"] else QUIET, substeps=sim["substeps"]),
                   observer=dict(setup["observer"]), rate=setup["rate_hz"], duration=seconds,
                   seed=setup["seed"])


def _per_call_us(fn, n: int = 3000) -> float:
    """CPU microseconds per call (process time: other loads on the machine do not count)."""
    t0 = time.process_time()
    for i in range(n):
        fn(i)
    return (time.process_time() - t0) / n * 1e6


def main(argv=None) -> None:
    import argparse
    from pathlib import Path

    from bench._stack_setup import STACK_FILE, describe, python_speed, spread, stack_setup

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated time per run [s] (default: 5)")
    ap.add_argument("--repeats", type=int, default=5, help="timed runs, >= 5 (default: 5)")
    ap.add_argument("--config", type=Path, default=STACK_FILE, help="stack file (default: computed_torque.yaml)")
    args = ap.parse_args(argv)
    if args.repeats < 5:
        ap.error(f"--repeats {args.repeats} is out of range: at least 5 runs give a median and a spread")
    from dd2lm_control.experiments import run
    from dd2lm_control.experiments.loop import _observer
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.params import load_params
    from dd2lm_sim.signals import JointState

    setup = stack_setup(args.config)
    params = load_params()
    model = build_arm_model(params, setup["model_backend"])            # setup, untimed
    print(describe(setup))
    print(python_speed())
    run(_spec(model, setup, 0.2), model)                                # warm-up (first-call caches)
    cpu_rtf, wall_rtf, rms = [], [], None
    for _ in range(args.repeats):
        spec = _spec(model, setup, args.seconds)
        t0, c0 = time.perf_counter(), time.process_time()
        result = run(spec, model)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        cpu_rtf.append(args.seconds / cpu)
        wall_rtf.append(args.seconds / wall)
        rms = np.sqrt(np.mean((result.q_ref - result.q) ** 2, axis=0))
    med = float(np.median(cpu_rtf))
    print(f"{args.seconds:g} s at {setup['rate_hz']:g} Hz: real-time factor on CPU time {spread(cpu_rtf)} "
          f"(wall time {spread(wall_rtf)}); target {TARGET_RTF:g}x, ratio of the median {med / TARGET_RTF:.2f}; "
          f"rms error {rms[0]:.4f}/{rms[1]:.4f} rad")

    from dd2lm_control.experiments.arms import build_arm
    spec = _spec(model, setup, 1.0)
    arm = build_arm(spec.arm, model, spec.seed)
    arm.reset((0.0, 0.0), (0.0, 0.0))
    obs = _observer(model, spec.observer)
    obs.reset((0.0, 0.0), (0.0, 0.0))
    state = JointState(np.array([0.1, 0.2]), np.array([0.3, 0.4]))
    ref = spec.profile.sample(1.0)
    u = np.array([1.0, 0.5])
    dt = 1.0 / setup["rate_hz"]
    stages = {
        f"plant {setup['sim']['integrator']} step + DAQ": lambda i: arm.step(dt, u),
        "DAQ read + calibration": lambda i: arm.read(),
        f"observer update ({spec.observer['integrator']})": lambda i: obs.update(dt, state, u),
        f"{setup['controller'][0]} update": lambda i: spec.controller.update(i * dt, state, ref),
        "profile sample": lambda i: spec.profile.sample(i * dt),
    }
    total = 0.0
    for name, fn in stages.items():
        us = _per_call_us(fn)
        total += us
        print(f"  {name:30s} {us:7.1f} µs")
    arm.close()
    print(f"  {'sum of stages':30s} {total:7.1f} µs per sample "
          f"(the 20x target allows {1e6 / setup['rate_hz'] / TARGET_RTF:.0f} µs)")


if __name__ == "__main__":
    main()
