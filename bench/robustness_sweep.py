"""Wall time of the §4.4 robustness sweep: parallel processes against the same runs one by one.

    python -m bench.robustness_sweep [--scenario test2-smooth-measured] [--rate 100] [--jobs N]

Prints the wall time of the 13 closed-loop runs (nominal, and mm, m2, k2_1,
k2_2 and both joints' stiction halved and doubled) through
``dd2lm_control.robustness.sweep`` and serially in this process; the ratio
serial/parallel is the speed-up (baseline: serial, 1.0).
"""
from __future__ import annotations

import argparse
import time


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="test2-smooth-measured")
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--jobs", type=int, default=None)
    args = ap.parse_args(argv)
    from dd2lm_control.experiments import ScenarioOptions
    from dd2lm_control.robustness import FACTORS, _evaluate, sweep, variations
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.params import load_params

    params = load_params()
    options = ScenarioOptions(rate=args.rate, form="appendix-b")
    t0 = time.perf_counter()
    sweep(args.scenario, build_arm_model(params), options, jobs=args.jobs)
    parallel = time.perf_counter() - t0
    source = (params, "bondgraph", None)
    tasks = [(args.scenario, options, source, None, None, None)]
    labels = variations(build_arm_model(params))
    tasks += [(args.scenario, options, source, label, f, None) for label in labels for f in FACTORS]
    t0 = time.perf_counter()
    for task in tasks:
        _evaluate(task)
    serial = time.perf_counter() - t0
    print(f"robustness sweep of {args.scenario} at {args.rate:g} Hz, {len(tasks)} runs: "
          f"parallel {parallel:.2f} s wall, serial {serial:.2f} s; speed-up {serial / parallel:.2f}x "
          "against the serial baseline")


if __name__ == "__main__":
    main()
