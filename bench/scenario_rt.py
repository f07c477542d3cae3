"""One closed-loop scenario end to end: real-time factor against the 20× target.

5 s at 1 kHz of the simulated plant (RK4, bond-graph backend by default) + the
nonlinear observer (poles −10, fed back θ1, θ2, ω1) + computed torque
(table 6.1 gains) on the demanding profile, with observed velocities in the
loop, as ``dd2lm_control.experiments.run`` runs it (no bag, no plots).
Prints the real-time factor (simulated seconds per second of this process's
CPU time, so a loaded machine does not distort it; wall time is shown too) for
each observer form and integrator, its ratio to the 20× target, and the
per-sample cost of each stage.
Run: ``python -m bench.scenario_rt [--backend NAME] [--form NAME ...]
[--integrator euler|rk4 ...]``: ``--backend`` is the rigid-body model of both
the plant and the controller's inverse model.
"""
from __future__ import annotations

import time

import numpy as np

TARGET_RTF = 20.0
DURATION_S = 5.0
RATE_HZ = 1000.0


BACKEND_CHOICES = ("bondgraph", "pinocchio")
FORM_CHOICES = ("bondgraph", "appendix-b")


def _spec(model, form, integrator: str):
    from dd2lm_control import gains as G
    from dd2lm_control.controllers import make_controller
    from dd2lm_control.experiments import RunSpec
    from dd2lm_control.experiments.arms import ArmSpec, MeasurementNoise
    from dd2lm_control.trajectories import make_profile

    return RunSpec("bench", make_profile("demanding"),
                   make_controller("computed_torque", model, **G.TABLE_6_1_COMPUTED_TORQUE),
                   feedback="observed", arm=ArmSpec(noise=MeasurementNoise()),
                   observer={"poles": (-10.0,) * 4, "integrator": integrator, "form": form},
                   rate=RATE_HZ, duration=DURATION_S)


def _per_call_us(fn, n: int = 3000) -> float:
    """CPU microseconds per call (process time: other loads on the machine do not count)."""
    t0 = time.process_time()
    for i in range(n):
        fn(i)
    return (time.process_time() - t0) / n * 1e6


def main(argv=None) -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backend", default="bondgraph", choices=BACKEND_CHOICES,
                    help="rigid-body model of the plant and of computed torque")
    ap.add_argument("--form", action="append", choices=FORM_CHOICES,
                    help="observer form(s) to time (repeatable; default: all)")
    ap.add_argument("--integrator", action="append", choices=("euler", "rk4"),
                    help="observer integrator(s) (repeatable; default: euler and rk4)")
    args = ap.parse_args(argv)
    from dd2lm_control.experiments import run
    from dd2lm_control.experiments.arms import ModelArm
    from dd2lm_control.observer import observer_form
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.params import load_params
    from dd2lm_sim.signals import JointState

    params = load_params()
    model = build_arm_model(params, args.backend)                   # setup, untimed
    names = args.form or FORM_CHOICES
    forms = {name: observer_form(params, name) for name in names}
    print(f"plant and computed torque: backend {args.backend}")
    for form in names:
        for integrator in args.integrator or ("euler", "rk4"):
            _time_run(run, model, form, forms[form], integrator)

    spec = _spec(model, forms[names[0]], "euler")
    from dd2lm_control.observer import Observer

    arm = ModelArm(model)
    arm.reset((0.0, 0.0), (0.0, 0.0))
    obs = Observer(forms[names[0]], poles=spec.observer["poles"], integrator="euler")
    obs.reset((0.0, 0.0), (0.0, 0.0))
    state = JointState(np.array([0.1, 0.2]), np.array([0.3, 0.4]))
    ref = spec.profile.sample(1.0)
    u = np.array([1.0, 0.5])
    stages = {
        "plant RK4 step": lambda i: arm.step(1e-3, u),
        "measurement": lambda i: arm.measure(),
        f"observer update ({names[0]}, Euler)": lambda i: obs.update(1e-3, state, u),
        "computed torque update": lambda i: spec.controller.update(i * 1e-3, state, ref),
        "profile sample": lambda i: spec.profile.sample(i * 1e-3),
    }
    total = 0.0
    for name, fn in stages.items():
        us = _per_call_us(fn)
        total += us
        print(f"  {name:26s} {us:7.1f} µs")
    print(f"  {'sum of stages':26s} {total:7.1f} µs per sample "
          f"(the 20x target allows {1e6 / RATE_HZ / TARGET_RTF:.0f} µs)")


def _time_run(run, model, name, form, integrator) -> None:
    spec = _spec(model, form, integrator)
    run(_spec(model, form, integrator), model)   # warm-up (first-call caches)
    t0, c0 = time.perf_counter(), time.process_time()
    result = run(spec, model)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rtf = DURATION_S / cpu
    rms = np.sqrt(np.mean((result.q_ref - result.q) ** 2, axis=0))
    print(f"observer {name:10s} {integrator:5s}: {DURATION_S:g} s at {RATE_HZ:g} Hz in {cpu:.2f} s CPU "
          f"({wall:.2f} s wall), real-time factor {rtf:.1f}x on CPU time "
          f"(target {TARGET_RTF:g}x, ratio {rtf / TARGET_RTF:.2f}); rms error {rms[0]:.4f}/{rms[1]:.4f} rad")


if __name__ == "__main__":
    main()
