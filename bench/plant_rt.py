"""Real-time factor of the simulated arm alone, as the stack's hardware node runs it.

    python -m bench.plant_rt [--seconds 10] [--repeats 5] [--config FILE] [--backend NAME ...] [--integrator rk4|euler ...]

The plant of config/stack/computed_torque.yaml's hardware node (read from the
file, with the node's defaults: the bond-graph backend, stiction with
stick/slip located on both joints, RK4, one step per 1 ms sample) plus
amplifier voltage and current limits and back-emf, under a saturating
reversing drive, for 10 s at the file's rate; ``--backend``/``--integrator``
time others beside it. Prints simulated seconds per CPU second (and per wall
second) as the median and spread of ``--repeats`` runs (≥ 5), and the median's
ratio to the 100× target (≥ 1 meets it).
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


def real_time_factors(params, backend: str, integrator: str, seconds: float, repeats: int,
                      friction="stiction", substeps: int = 1, dt: float = 1e-3) -> tuple[list, list]:
    """(simulated/CPU seconds, simulated/wall seconds) of each of ``repeats`` runs."""
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.plant import Plant
    demands = drive(int(round(seconds / dt)), dt)
    model = build_arm_model(params, backend)
    cpu, wall = [], []
    for _ in range(repeats):
        plant = Plant(model, friction=friction, integrator=integrator, substeps=substeps)
        step = plant.step
        c0, w0 = time.process_time(), time.perf_counter()
        for u in demands:
            step(dt, u)
        cpu.append(seconds / (time.process_time() - c0))
        wall.append(seconds / (time.perf_counter() - w0))
    return cpu, wall


def main(argv=None) -> None:
    from pathlib import Path

    import numpy as np

    from bench._stack_setup import STACK_FILE, spread, stack_setup

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated time per run [s]")
    ap.add_argument("--repeats", type=int, default=5, help="timed runs, >= 5 (default: 5)")
    ap.add_argument("--config", type=Path, default=STACK_FILE, help="stack file (default: computed_torque.yaml)")
    ap.add_argument("--backend", action="append", choices=BACKEND_CHOICES,
                    help="also time this rigid-body backend (repeatable)")
    ap.add_argument("--integrator", action="append", choices=("rk4", "euler"),
                    help="also time this integrator (repeatable)")
    args = ap.parse_args(argv)
    if args.repeats < 5:
        ap.error(f"--repeats {args.repeats} is out of range: at least 5 runs give a median and a spread")
    from dd2lm_sim.params import load_params
    params = load_params()
    setup = stack_setup(args.config)
    sim, dt = setup["sim"], 1.0 / setup["rate_hz"]
    print(f"plant alone as {Path(setup['file']).name}'s hardware node runs it: {sim['backend']}, "
          f"{sim['friction']}, {sim['integrator']} x{sim['substeps']} per {dt * 1e3:g} ms sample; "
          f"{args.seconds:g} s, target {TARGET:g}x real time (CPU time; wall time in brackets, lower when "
          "the cores are shared)")
    runs = [(sim["backend"], sim["integrator"])]
    runs += [(b, i) for b in (args.backend or []) for i in (args.integrator or [sim["integrator"]])]
    runs += [(sim["backend"], i) for i in (args.integrator or []) if not args.backend]
    for backend, integrator in dict.fromkeys(runs):
        cpu, wall = real_time_factors(params, backend, integrator, args.seconds, args.repeats,
                                      sim["friction"], sim["substeps"], dt)
        med = float(np.median(cpu))
        print(f"  {backend:10s} {integrator:5s}: {spread(cpu)}x real time [{spread(wall)}x], "
              f"ratio of the median to the target {med / TARGET:5.2f}, {dt * 1e6 / med:6.2f} us/step")


if __name__ == "__main__":
    main()
