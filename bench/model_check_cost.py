"""The controller's model cross-check: CPU cost of one evaluation against its 5 % budget.

One evaluation (both inverse models, bondgraph and pinocchio, at one state
and acceleration) and one computed-torque update (the law the tick runs)
are timed in alternated pairs of 2000 calls each, process time (other loads
on the machine do not count), 7 pairs by default. The average cost per tick
at ``cross_check_every`` = N is evaluation/N; the target is < 5 % of the
1 kHz tick (50 µs); the ratio printed is target over cost (≥ 1 passes).
"""
from __future__ import annotations

import time

import numpy as np

TARGET_FRACTION = 0.05


def _per_call_us(fn, n: int) -> float:
    t0 = time.process_time()
    for _ in range(n):
        fn()
    return (time.process_time() - t0) / n * 1e6


def main(argv=None) -> None:
    import argparse

    from bench._stack_setup import spread
    from dd2lm.nodes.controller_node import CROSS_CHECK_EVERY
    from dd2lm_control.controllers import make_controller
    from dd2lm_control.cores.model_check import ModelCrossCheck
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.params import load_params
    from dd2lm_sim.signals import JointState, Reference

    ap = argparse.ArgumentParser(prog="python -m bench.model_check_cost", description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=7)
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--every", type=int, default=CROSS_CHECK_EVERY)
    ap.add_argument("--rate", type=float, default=1000.0, help="tick rate [Hz]")
    args = ap.parse_args(argv)
    params = load_params()
    model = build_arm_model(params)
    check = ModelCrossCheck(model, build_arm_model(params, "pinocchio"), 1, 1e-6)
    law = make_controller("computed_torque", model, coulomb=True)
    q, v, a = np.array([0.3, -0.2]), np.array([0.5, 1.0]), np.array([2.0, -3.0])
    state, ref = JointState(q, v), Reference(q + 0.01, v, a)
    evals, laws = [], []
    for _ in range(args.pairs):
        evals.append(_per_call_us(lambda: check.discrepancy(q, v, a), args.calls))
        laws.append(_per_call_us(lambda: law.update(0.0, state, ref), args.calls))
    tick_us = 1e6 / args.rate
    per_tick = np.median(evals) / args.every
    print(f"one cross-check evaluation: {spread(evals)} µs CPU; one computed-torque update: {spread(laws)} µs")
    print(f"every {args.every} samples at {args.rate:g} Hz: {per_tick:.2f} µs per tick = "
          f"{100 * per_tick / tick_us:.3f} % of the tick (target < {100 * TARGET_FRACTION:g} %: ratio "
          f"{TARGET_FRACTION * tick_us / per_tick:.1f}); every sample would cost "
          f"{100 * np.median(evals) / tick_us:.1f} %")


if __name__ == "__main__":
    main()
