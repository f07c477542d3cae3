"""``dd2lm simulate``: run one of the thesis's experiments offline.

Controller + observer + simulated arm in one process; writes a bag with the
ROS stack's topics, PNG plots and metrics.json under ``--out``. ``--model FILE``
runs the arm of another bond-graph file (with ``--params`` its parameter file);
the computed-torque scenarios (``ct-*``) size themselves from its joints.
"""
from __future__ import annotations

import argparse
import json

from dd2lm.cli.common import add_model_option, add_param_args, default_of, model_path, params_from_args


def register(sub: argparse._SubParsersAction) -> None:
    from dd2lm_control.observer import FORMS, observer_form
    from dd2lm_sim.arm_model import BACKENDS, build_arm_model

    p = sub.add_parser("simulate", help="run a thesis experiment offline (controller + observer + arm)",
                       description="Run a scenario: controller + observer + simulated arm in one process. "
                                   "Writes OUT/SCENARIO/RUN/{bag,positions.png,velocities.png,voltages.png} "
                                   "and OUT/SCENARIO/metrics.json.")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--scenario", metavar="NAME", help="scenario to run (see --list)")
    what.add_argument("--list", action="store_true", help="name the scenarios, one line each")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="write bags, plots and metrics.json under DIR (default: print metrics only)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--arm", choices=("model", "daq"), default=None,
                   help="model: the forward model (SIMULAB configuration); daq: the simulated "
                        "hardware behind its DAQ (default: the scenario's choice)")
    p.add_argument("--form", choices=FORMS, default=default_of(observer_form, "form"),
                   help="observer model: the generated bond-graph form or appendix B by hand "
                        "(default: %(default)s)")
    p.add_argument("--backend", default=default_of(build_arm_model, "backend"), choices=sorted(BACKENDS),
                   help="inverse-model backend of the controllers (default: %(default)s)")
    p.add_argument("--rate", type=float, default=None,
                   help="sample rate [Hz] (default: the scenario's, 1000 unless it says)")
    p.add_argument("--duration", type=float, default=None, help="seconds to run (default: the profile's)")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default: %(default)s)")
    p.add_argument("--differentiate", type=int, action="append", default=[], metavar="J",
                   help="measure joint J's velocity (1..n) as the difference of its position, as the "
                        "thesis did for link 2 (repeatable)")
    p.add_argument("--preset", choices=("modern", "thesis"), default="modern",
                   help="modern: the project's defaults (1 kHz, tachometers, no transport delay); "
                        "thesis: what the thesis ran (100 Hz in chapter 4, the 34 Hz Euler observer "
                        "with 15 Hz input filters and the frictionless gain design, 28 Hz computed "
                        "torque, link 2's velocity differentiated, the CONIC link; docs/thesis.md) "
                        "(default: modern)")
    p.add_argument("--link", choices=("none", "conic"), default=None,
                   help="the link between the controller's modules: none, or conic: the thesis's "
                        "ethernet (1/400 s per value, 8 values a sample) with its rate limit and "
                        "transport delay, for the modules on the Sun (default: the preset's)")
    p.add_argument("--no-bag", action="store_true", help="with --out: skip the bag")
    add_model_option(p)
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dd2lm_control.experiments import SCENARIOS, ScenarioOptions, run_scenario
    from dd2lm_sim.arm_model import build_arm_model

    if args.list:
        width = max(map(len, SCENARIOS))
        for name, (description, _) in SCENARIOS.items():
            print(f"{name:<{width}}  {description}")
        return 0
    if args.duration is not None and not args.duration > 0:
        raise ValueError(f"--duration {args.duration} must be > 0 s")
    from dd2lm_control.controllers import joint_count

    model = build_arm_model(params_from_args(args), model_file=model_path(args))
    n = joint_count(model)
    bad = [j for j in args.differentiate if not 1 <= j <= n]
    if bad:
        raise ValueError(f"--differentiate {bad[0]} is out of range: must be a joint 1..{n}")
    options = ScenarioOptions(arm=args.arm, form=args.form, backend=args.backend, rate=args.rate,
                              seed=args.seed, duration=args.duration, preset=args.preset,
                              link=args.link,
                              differentiate=(tuple(j in args.differentiate for j in range(1, n + 1))
                                             if args.differentiate else None))
    report, _ = run_scenario(args.scenario, model, options, args.out, write_bag=not args.no_bag)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"{report['scenario']}: {report['description']}")
    for entry in report["runs"]:
        m = entry["metrics"]
        line = (f"  {entry['config']['label']:<32} rms error {_pair(m['rms_position_error_rad'])} rad, "
                f"max {_pair(m['max_position_error_rad'])} rad, rms volts {_pair(m['rms_voltage_V'], 2)} V, "
                f"saturated {_pair(m['saturated_fraction'], 3)}")
        if "rms_velocity_estimate_error_rad_s" in m:
            line += f", velocity estimate rms error {_pair(m['rms_velocity_estimate_error_rad_s'])} rad/s"
        print(line)
    if args.out:
        print(f"wrote {args.out}/{report['scenario']}/ (metrics.json, plots{'' if args.no_bag else ', bags'})")
    return 0


def _pair(values, digits: int = 4) -> str:
    return "/".join(f"{v:.{digits}g}" for v in values)
