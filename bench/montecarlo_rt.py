"""Monte-Carlo throughput: N closed-loop runs of 5 s at 1 kHz against the issue-18 target.

    python -m bench.montecarlo_rt [--samples 1000] [--seconds 5] [--jobs 2] [--repeats 3]

Runs ``dd2lm_control.montecarlo.monte_carlo`` on its default scenario
(ct-observed-stiction: computed torque on observed velocities, RK4 observer at
poles −40, stiction and noise in the arm; the default spreads) ``--repeats``
times and prints, as median and spread of the repeats, the wall time, the
arm-seconds simulated per wall minute and the real-time factor per run on
average (arm-seconds per wall second: 1,000 runs of 5 s in 180 s is 27.8×),
each with its ratio to the target: 1,000 runs of 5 s in < 180 s, ≥ 25,000
arm-seconds per wall minute, ≥ 28× real time per run. The workers' start
and model loading are inside the timing. On a shared machine the wall time
depends on the others' load, so the CPU time of this process and its workers
is printed too, with the wall time it means on ``--jobs`` free cores.
"""
from __future__ import annotations

import argparse
import resource
import time

TARGET_WALL = 180.0         # [s] for 1,000 runs of 5 s
TARGET_ARM_S_PER_MIN = 25_000.0
TARGET_RTF = 28.0


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000, help="runs per repeat (default: 1000)")
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated time per run [s] (default: 5)")
    ap.add_argument("--jobs", type=int, default=2, help="processes (default: 2, the target's cores)")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats (default: 3)")
    args = ap.parse_args(argv)
    if args.samples < 1 or args.repeats < 1 or args.jobs < 1:
        ap.error("--samples, --repeats and --jobs must be >= 1")
    import numpy as np

    from bench._stack_setup import spread
    from dd2lm.cli.robustness import MC_SCENARIO
    from dd2lm_control.experiments import ScenarioOptions
    from dd2lm_control.montecarlo import monte_carlo
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.params import load_params

    model = build_arm_model(load_params())
    options = ScenarioOptions(rate=1000.0, duration=args.seconds)
    walls, cpus, rms = [], [], None
    for r in range(args.repeats):
        t0, c0 = time.perf_counter(), _cpu()
        report = monte_carlo(MC_SCENARIO, model, options, args.samples, seed=r, jobs=args.jobs)
        walls.append(time.perf_counter() - t0)
        cpus.append(_cpu() - c0)
        rms = report["summary"]["rms_error"]["median"]
    walls, cpus = np.array(walls), np.array(cpus)
    arm_seconds = args.samples * args.seconds
    per_min = arm_seconds / walls * 60.0
    rtf = arm_seconds / walls
    wall_1000 = walls * (1000 * 5.0) / arm_seconds
    print(f"{args.samples} runs of {args.seconds:g} s at 1 kHz ({MC_SCENARIO}), {args.jobs} processes, "
          f"{args.repeats} repeats; median rms error {rms[0]:.4f}/{rms[1]:.4f} rad")
    print(f"  wall time                      {spread(walls)} s")
    print(f"  1,000 runs of 5 s would take   {spread(wall_1000)} s; target < {TARGET_WALL:g} s, "
          f"ratio {TARGET_WALL / np.median(wall_1000):.2f}")
    print(f"  arm-seconds per wall minute    {spread(per_min)}; target >= {TARGET_ARM_S_PER_MIN:,.0f}, "
          f"ratio {np.median(per_min) / TARGET_ARM_S_PER_MIN:.2f}")
    print(f"  real time per run, average     {spread(rtf)}x; target >= {TARGET_RTF:g}x, "
          f"ratio {np.median(rtf) / TARGET_RTF:.2f}")
    free = cpus / args.jobs * (1000 * 5.0) / arm_seconds
    print(f"  CPU time (process + workers)   {spread(cpus)} s: 1,000 runs of 5 s on {args.jobs} free cores "
          f"{spread(free)} s, ratio to the target {TARGET_WALL / np.median(free):.2f}")


def _cpu() -> float:
    """CPU seconds of this process and its finished workers (user + system)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    workers = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + workers.ru_utime + workers.ru_stime


if __name__ == "__main__":
    main()
