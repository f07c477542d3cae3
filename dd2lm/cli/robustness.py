"""``dd2lm robustness --scenario NAME``: closed-loop sensitivity to parameter errors (§4.4);
``--samples N``: the Monte-Carlo distribution over N drawn arms (:mod:`dd2lm_control.montecarlo`),
of the DD2lm or of a bond-graph model file's arm (``--model FILE --params FILE``)."""
from __future__ import annotations

import argparse
import json

from dd2lm.cli.common import add_model_option, add_param_args, default_of, model_path, params_from_args

#: the Monte-Carlo's default scenario: the stack's loop on the model arm (the DD2lm's,
#: config/stack/computed_torque.yaml), on another arm the loop of config/stack/three_link.yaml
MC_SCENARIO = "ct-observed-stiction"
MC_SCENARIO_OTHER_ARM = "ct-compensated"


def register(sub: argparse._SubParsersAction) -> None:
    from dd2lm_control import montecarlo as M
    from dd2lm_control.observer import FORMS, observer_form
    from dd2lm_control.robustness import FACTORS
    from dd2lm_sim.friction import FRICTION_MODELS

    p = sub.add_parser("robustness", help="halve and double arm parameters in a closed-loop scenario",
                       description="Halve and double each of mm, m2, k2_1, k2_2 and each joint's "
                                   "stiction levels (another arm: the masses link 1 carries, each "
                                   "k2_j and each joint's stiction levels) in the simulated arm (the "
                                   "controller keeps the "
                                   "nominal values), run the scenario's first run for each in "
                                   "parallel processes, and tabulate the RMS tracking error and its "
                                   "change from nominal (§4.4, figures 4.25-4.26). With --samples N: "
                                   "draw N arms around nominal (--spread), run the scenario's first "
                                   "run once for each (the arms stepped together as arrays) and give "
                                   "the distribution of the tracking error; the arm is the DD2lm or "
                                   "that of a bond-graph file (--model FILE, with its --params FILE).")
    p.add_argument("--scenario", default=None,
                   help="a `dd2lm simulate` scenario, e.g. test2-smooth-measured (required for the sweep; "
                        f"with --samples the default is {MC_SCENARIO}, with --model "
                        f"{MC_SCENARIO_OTHER_ARM})")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="control rate (default: 100 Hz, the rate of the thesis's tests, §4.3.1; with "
                        "--samples 1000 Hz)")
    p.add_argument("--samples", type=int, default=None, metavar="N",
                   help="Monte-Carlo: N arms drawn around nominal instead of the halve/double sweep")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="Monte-Carlo: seed of the draws (sample i's noise seed is S + 1 + i; default 0)")
    p.add_argument("--spread", action="append", default=None, metavar="KEY=FRACTION",
                   help="Monte-Carlo: draw KEY, a parameter of the arm (of its model file, e.g. m2 or "
                        "J3, or a joint's k2_j, ra_j, b_j, B_j, f1_j, f2_j), uniformly within "
                        "±FRACTION of nominal (repeatable; default: the masses mm, m2..mn "
                        f"±{M.MASS_SPREAD:g}, each joint's k2_j ±{M.MOTOR_SPREAD:g} and f1_j, f2_j "
                        f"±{M.STICTION_SPREAD:g}, those the arm has)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="default: the profile's")
    p.add_argument("--friction", choices=FRICTION_MODELS, default=None,
                   help="arm friction model (default: the scenario's)")
    p.add_argument("--form", choices=FORMS, default=default_of(observer_form, "form"),
                   help="observer form for scenarios with an observer (default: %(default)s)")
    p.add_argument("--parameters", nargs="+", default=None, metavar="P",
                   help="parameters to vary (default: all of the arm's; the DD2lm's: mm, m2, k2_1, "
                        "k2_2, 'stiction 1', 'stiction 2')")
    p.add_argument("--factors", type=float, nargs="+", default=list(FACTORS),
                   help=f"factors on each parameter (default: {' '.join(f'{f:g}' for f in FACTORS)})")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: one per core)")
    p.add_argument("--out", metavar="DIR", help="write robustness.json (montecarlo.json) and the plots here")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    add_model_option(p)
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dd2lm_control import montecarlo as M
    from dd2lm_control import robustness as R
    from dd2lm_control.experiments import ScenarioOptions
    from dd2lm_sim.arm_model import build_arm_model

    params = params_from_args(args)
    if args.jobs is not None and args.jobs < 1:
        raise ValueError(f"--jobs {args.jobs} must be >= 1")
    if args.samples is not None:
        return _monte_carlo(args, params)
    if args.spread:
        raise ValueError("--spread draws the arms of a Monte-Carlo run: give --samples N too")
    if args.scenario is None:
        raise ValueError("--scenario NAME is required for the halve/double sweep (or give --samples N)")
    args.rate = 100.0 if args.rate is None else args.rate
    options = ScenarioOptions(rate=args.rate, duration=args.duration, form=args.form)
    model = build_arm_model(params, model_file=model_path(args))
    nominal, variants = R.sweep(args.scenario, model, options, args.friction,
                                args.jobs, args.parameters, args.factors)
    rows = R.table(nominal, variants)
    report = {"scenario": args.scenario, "rate_hz": args.rate, "friction": args.friction,
              "model_file": None if model.model_file is None else str(model.model_file), "table": rows}
    if args.out:
        report["plots"] = [str(p) for p in R.plot(args.out, nominal, variants,
                                                  arm=M.arm_name(model.model_file))]
        (Path(args.out) / "robustness.json").write_text(json.dumps(report, indent=2))
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    joints = range(1, len(rows[0]["rms_error"]) + 1)
    print(f"robustness of {args.scenario} at {args.rate:g} Hz on {model.model_file or 'the DD2lm'} "
          "(RMS tracking error, change from nominal)")
    print(f"{'parameter':<12} {'factor':>6}" + "".join(f" {f'rms e{j} [rad]':>13} {'change':>8}" for j in joints))
    for r in rows:
        e, c = r["rms_error"], r["change_percent"]
        print(f"{r['parameter']:<12} {r['factor']:>6g}" + "".join(f" {x:>13.4g} {y:>+7.1f}%" for x, y in zip(e, c)))
    for p in report.get("plots", []):
        print(f"wrote {p}")
    return 0


def _monte_carlo(args: argparse.Namespace, params) -> int:
    import os
    from pathlib import Path

    from dd2lm_control import montecarlo as M
    from dd2lm_control.experiments import ScenarioOptions
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.bondgraph.model import DEFAULT_MODEL_FILE

    rate = 1000.0 if args.rate is None else args.rate
    model = build_arm_model(params, model_file=model_path(args))
    dd2lm = model.model_file is None or Path(model.model_file).resolve() == DEFAULT_MODEL_FILE.resolve()
    scenario = args.scenario or (MC_SCENARIO if dd2lm else MC_SCENARIO_OTHER_ARM)
    spreads = M.parse_spreads(args.spread, model) if args.spread else None
    options = ScenarioOptions(rate=rate, duration=args.duration, form=args.form)
    jobs = args.jobs or min(os.cpu_count() or 1, 2)
    report = M.monte_carlo(scenario, model, options, args.samples, args.seed, spreads, args.friction, jobs)
    report["rate_hz"] = rate
    if args.out:
        report["plots"] = [str(p) for p in M.plot(args.out, report)]
        (Path(args.out) / "montecarlo.json").write_text(json.dumps(report, indent=2))
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    arm = model.model_file or "the DD2lm"
    print(f"Monte-Carlo of {scenario} at {rate:g} Hz on {arm}: {args.samples} arms, seed {args.seed}, "
          "spreads " + ", ".join(f"{k} ±{v:g}" for k, v in report["spreads"].items()))
    for name in M.METRICS:
        s = report["summary"][name]
        print(f"{name} [rad]")
        for j, joint in enumerate(report["joints"]):
            print(f"  {joint}: median {s['median'][j]:.4g} (p5 {s['p5'][j]:.4g}, p95 {s['p95'][j]:.4g}, "
                  f"max {s['max'][j]:.4g})")
    for p in report.get("plots", []):
        print(f"wrote {p}")
    return 0
