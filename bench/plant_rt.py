"""Real-time factor of the simulated arm alone: 10 s at 1 kHz with RK4.

    python -m bench.plant_rt [--seconds 10] [--repeats 3] [--backend NAME ...] [--integrator rk4|euler ...]

The plant runs the full model (stiction with stick/slip location on both
joints, amplifier voltage and current limits, back-emf) under a saturating
reversing drive, on the generated bond-graph model (the default backend: one
generated ``mass_bias`` call per evaluation) and on Pinocchio (the
cross-check), each with RK4 and Euler. Prints simulated seconds per CPU second (and per wall second) and
the ratio to the 100× target (ratio ≥ 1 meets it); best of ``--repeats``.
"""
from __future__ import annotations

import argparse
import math
import time

TARGET = 100.0
BACKEND_CHOICES = ("bondgraph", "pinocchio")


def drive(n: int, dt: float) -> list[tuple[float, float]]:
    return [(30.0 * math.sin(2 * math.pi * 0.5 * k * dt),
             8.0 * math.sin(2 * math.pi * 0.8 * k * dt + 1.0)) for k in range(n)]


def real_time_factor(params, backend: str, integrator: str, seconds: float, repeats: int,
                     friction="stiction") -> tuple[float, float]:
    """(simulated/CPU seconds, simulated/wall seconds), best of ``repeats``."""
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.plant import Plant
    dt = 1e-3
    demands = drive(int(round(seconds / dt)), dt)
    model = build_arm_model(params, backend)
    cpu = wall = math.inf
    for _ in range(repeats):
        plant = Plant(model, friction=friction, integrator=integrator)
        step = plant.step
        c0, w0 = time.process_time(), time.perf_counter()
        for u in demands:
            step(dt, u)
        cpu = min(cpu, time.process_time() - c0)
        wall = min(wall, time.perf_counter() - w0)
    return seconds / cpu, seconds / wall


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated time [s]")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--backend", action="append", choices=BACKEND_CHOICES,
                    help="rigid-body backend(s) to time (repeatable; default: all)")
    ap.add_argument("--integrator", action="append", choices=("rk4", "euler"),
                    help="integrator(s) to time (repeatable; default: rk4 and euler)")
    args = ap.parse_args(argv)
    from dd2lm_sim.params import load_params
    params = load_params()
    print(f"plant alone, {args.seconds:g} s at 1 kHz, target {TARGET:g}x real time "
          "(CPU time; wall time in brackets, lower when the cores are shared)")
    for backend in args.backend or BACKEND_CHOICES:
        for integrator in args.integrator or ("rk4", "euler"):
            cpu, wall = real_time_factor(params, backend, integrator, args.seconds, args.repeats)
            print(f"  {backend:12s} {integrator:5s}: {cpu:7.1f}x real time [{wall:6.1f}x], "
                  f"ratio to target {cpu / TARGET:5.2f}, {1e3 / cpu:6.2f} us/step")


if __name__ == "__main__":
    main()
