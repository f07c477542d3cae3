"""``dd2lm robustness --scenario NAME``: closed-loop sensitivity to parameter errors (§4.4)."""
from __future__ import annotations

import argparse
import json

from dd2lm.cli.common import add_param_args, default_of, params_from_args


def register(sub: argparse._SubParsersAction) -> None:
    from dd2lm_control.observer import FORMS, observer_form
    from dd2lm_control.robustness import FACTORS, VARIATIONS
    from dd2lm_sim.friction import FRICTION_MODELS

    p = sub.add_parser("robustness", help="halve and double arm parameters in a closed-loop scenario",
                       description="Halve and double each of mm, m2, k2_1, k2_2 and each joint's "
                                   "stiction levels in the simulated arm (the controller keeps the "
                                   "nominal values), run the scenario's first run for each in "
                                   "parallel processes, and tabulate the RMS tracking error and its "
                                   "change from nominal (§4.4, figures 4.25-4.26).")
    p.add_argument("--scenario", required=True, help="a `dd2lm simulate` scenario, e.g. test2-smooth-measured")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                   help="control rate (default: %(default)g Hz, the rate of the thesis's tests, §4.3.1)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="default: the profile's")
    p.add_argument("--friction", choices=FRICTION_MODELS, default=None,
                   help="arm friction model (default: the scenario's)")
    p.add_argument("--form", choices=FORMS, default=default_of(observer_form, "form"),
                   help="observer form for scenarios with an observer (default: %(default)s)")
    p.add_argument("--parameters", nargs="+", choices=list(VARIATIONS), default=list(VARIATIONS),
                   metavar="P", help=f"parameters to vary (default: all of {', '.join(VARIATIONS)})")
    p.add_argument("--factors", type=float, nargs="+", default=list(FACTORS),
                   help=f"factors on each parameter (default: {' '.join(f'{f:g}' for f in FACTORS)})")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: one per core)")
    p.add_argument("--out", metavar="DIR", help="write robustness.json and the plots here")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dd2lm_control import robustness as R
    from dd2lm_control.experiments import ScenarioOptions
    from dd2lm_sim.arm_model import build_arm_model

    params = params_from_args(args)
    if args.jobs is not None and args.jobs < 1:
        raise ValueError(f"--jobs {args.jobs} must be >= 1")
    options = ScenarioOptions(rate=args.rate, duration=args.duration, form=args.form)
    nominal, variants = R.sweep(args.scenario, build_arm_model(params), options, args.friction,
                                args.jobs, args.parameters, args.factors)
    rows = R.table(nominal, variants)
    report = {"scenario": args.scenario, "rate_hz": args.rate, "friction": args.friction, "table": rows}
    if args.out:
        report["plots"] = [str(p) for p in R.plot(args.out, nominal, variants)]
        (Path(args.out) / "robustness.json").write_text(json.dumps(report, indent=2))
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"robustness of {args.scenario} at {args.rate:g} Hz (RMS tracking error, change from nominal)")
    print(f"{'parameter':<12} {'factor':>6} {'rms e1 [rad]':>13} {'change':>8} {'rms e2 [rad]':>13} {'change':>8}")
    for r in rows:
        e, c = r["rms_error"], r["change_percent"]
        print(f"{r['parameter']:<12} {r['factor']:>6g} {e[0]:>13.4g} {c[0]:>+7.1f}% {e[1]:>13.4g} {c[1]:>+7.1f}%")
    for p in report.get("plots", []):
        print(f"wrote {p}")
    return 0
