"""``dd2lm replay-observer BAG``: the observer run offline over a recorded run (figure 5.8)."""
from __future__ import annotations

import argparse
import json

from dd2lm.cli.common import add_param_args, params_from_args

DESCRIPTION = """Run the nonlinear observer over a bag's joint_states and applied_voltage as
the on-line observer would, at the recording's rate or --rate, and compare
the observed velocities with the measured ones and with the differentiated
angles (figures 5.9-5.11). Each --poles set gives one replay; with --out, a
new bag per pole set (observed_joint_states replaced by the replay), plots
and metrics.json. Poles start with '-', so write them as --poles=-10,-10,-10,-10."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replay-observer", help="run the observer offline over a recorded bag",
                       description=DESCRIPTION)
    p.add_argument("bag", metavar="BAG", help="rosbag2 directory with joint_states and applied_voltage")
    p.add_argument("--poles", action="append", default=None, metavar="P1,P2,P3,P4",
                   help="observer poles [1/s], comma-separated; repeat to compare (default: -10,-10,-10,-10)")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="observer rate (default: the joint_states rate; the thesis's arm ran 34 Hz)")
    p.add_argument("--integrator", choices=("euler", "rk4"), default="euler", help="default: euler (§5.4.1)")
    p.add_argument("--friction", choices=("none", "viscous"), default="viscous",
                   help="friction in the observer model (default: viscous, §5.3.2)")
    p.add_argument("--form", choices=("bondgraph", "appendix-b"), default="bondgraph",
                   help="observer model: generated from the bond graph, or appendix B by hand")
    p.add_argument("--outputs", default="th1,th2,w1", help="fed-back outputs (default: th1,th2,w1)")
    p.add_argument("--out", metavar="DIR", help="write bags, plots and metrics.json here")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dd2lm_control.observer import Observer, observer_form
    from dd2lm_control.replay import plot_replays, replay_metrics, replay_observer, write_replay_bag
    from dd2lm_control.validation import arm_record_from_bag

    params = params_from_args(args)
    rec = arm_record_from_bag(args.bag)
    replays, report = {}, {"bag": str(args.bag), "rate_hz": args.rate, "integrator": args.integrator,
                           "friction": args.friction, "form": args.form, "replays": []}
    out = Path(args.out) if args.out else None
    form = observer_form(params, args.form, args.friction)
    for poles in args.poles or ["-10,-10,-10,-10"]:
        observer = Observer(form, poles=poles, outputs=args.outputs, integrator=args.integrator)
        label = f"poles {poles}"
        replays[label] = r = replay_observer(rec, observer, args.rate)
        entry = {"poles": poles, "achieved_poles": [complex(p).real for p in observer.gain.achieved],
                 **replay_metrics(r)}
        if out is not None:
            config = {**(rec.config or {}), "observer_replay": {k: report[k] for k in
                                                                ("rate_hz", "integrator", "friction", "form")},
                      "poles": poles}
            entry["bag"] = str(write_replay_bag(out / f"replay_{label.split()[1]}", r, rec, config))
        report["replays"].append(entry)
    if out is not None:
        report["plots"] = [str(p) for p in plot_replays(out, replays)]
        (out / "metrics.json").write_text(json.dumps(report, indent=2))
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"observer replay of {args.bag}: {args.integrator}, {args.friction} friction, {args.form} form, "
          f"{'the recorded rate' if args.rate is None else f'{args.rate:g} Hz'}")
    print(f"{'poles':<24} {'rms v1 obs-meas':>16} {'rms v2 obs-meas':>16} {'rms v2 obs-diff':>16}")
    for e in report["replays"]:
        print(f"{e['poles']:<24} {e['rms_v_obs_minus_measured'][0]:>16.4g} {e['rms_v_obs_minus_measured'][1]:>16.4g}"
              f" {e['rms_v_obs_minus_differentiated'][1]:>16.4g}")
    for p in report.get("plots", []):
        print(f"wrote {p}")
    return 0
