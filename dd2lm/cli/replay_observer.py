"""``dd2lm replay-observer BAG``: the observer run offline over a recorded run (figure 5.8)."""
from __future__ import annotations

import argparse
import json

from dd2lm.cli.common import add_param_args, add_poles_arg, default_of, params_for_run, poles_text

DESCRIPTION = """Run the nonlinear observer over a bag's joint_states and applied_voltage as
the on-line observer would, at the recording's rate or --rate, and compare
the observed velocities with the measured ones and with the differentiated
angles (figures 5.9-5.11). Each --poles set gives one replay; with --out, a
new bag per pole set (observed_joint_states replaced by the replay), plots
and metrics.json (bag folders and plots named by the poles, e.g.
replay_poles_10_10_10_10). The arm parameters are --params/--set, else those the
bag's observer node recorded, else config/dd2lm.yaml."""


def register(sub: argparse._SubParsersAction) -> None:
    from dd2lm_control.observer import DEFAULT_OUTPUTS, DEFAULT_POLES, FORMS, INTEGRATORS, Observer, observer_form

    p = sub.add_parser("replay-observer", help="run the observer offline over a recorded bag",
                       description=DESCRIPTION)
    p.add_argument("bag", metavar="BAG", help="rosbag2 directory with joint_states and applied_voltage")
    add_poles_arg(p, DEFAULT_POLES, repeat=True)
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="observer rate (default: the joint_states rate; the thesis's arm ran 34 Hz)")
    p.add_argument("--integrator", choices=INTEGRATORS, default=default_of(Observer, "integrator"),
                   help="integration per sample (default: %(default)s, §5.4.1)")
    p.add_argument("--friction", choices=("none", "viscous"), default=default_of(observer_form, "friction"),
                   help="friction in the observer model (default: %(default)s, §5.3.2)")
    p.add_argument("--form", choices=FORMS, default=default_of(observer_form, "form"),
                   help="observer model: generated from the bond graph, or appendix B by hand "
                        "(default: %(default)s)")
    p.add_argument("--outputs", default=",".join(DEFAULT_OUTPUTS),
                   help="fed-back outputs (default: %(default)s)")
    p.add_argument("--out", metavar="DIR", help="write bags, plots and metrics.json here")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dd2lm_control import interface
    from dd2lm_control.observer import DEFAULT_POLES, Observer, observer_form
    from dd2lm_control.replay import plot_replays, replay_metrics, replay_observer, slug, write_replay_bag
    from dd2lm_control.validation import arm_record_from_bag

    rec = arm_record_from_bag(args.bag)
    params, source = params_for_run(args, rec.config, interface.OBSERVER_NODE)
    replays, report = {}, {"bag": str(args.bag), "rate_hz": args.rate, "integrator": args.integrator,
                           "friction": args.friction, "form": args.form, "parameters_from": source,
                           "replays": []}
    out = Path(args.out) if args.out else None
    form = observer_form(params, args.form, args.friction)
    observer_node = f"{interface.NAMESPACE}/{interface.OBSERVER_NODE}"
    recorded = [r for r in rec.config.records if r.get("node") != observer_node]
    for poles in args.poles or [DEFAULT_POLES]:
        text = poles_text(poles)
        observer = Observer(form, poles=poles, outputs=args.outputs, integrator=args.integrator)
        label = f"poles {text}"
        replays[label] = r = replay_observer(rec, observer, args.rate)
        entry = {"poles": text, "achieved_poles": [complex(p).real for p in observer.gain.achieved],
                 **replay_metrics(r)}
        if out is not None:
            # the replay's observer stands in for the recorded one: its record replaces that node's
            replay = {"node": observer_node, "parameters": {
                "form": args.form, "poles": list(poles) if all(isinstance(p, float) for p in poles) else text,
                "outputs": args.outputs, "integrator": args.integrator, "model_friction": args.friction,
                "rate_hz": args.rate, "replay_of": str(args.bag)}}
            entry["bag"] = str(write_replay_bag(out / f"replay_{slug(label)}", r, rec,
                                                recorded + [replay]))
        report["replays"].append(entry)
    if out is not None:
        report["plots"] = [str(p) for p in plot_replays(out, replays, f"recorded run: {rec.config.title()}")]
        (out / "metrics.json").write_text(json.dumps(report, indent=2))
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"observer replay of {args.bag}: {args.integrator}, {args.friction} friction, {args.form} form, "
          f"{'the recorded rate' if args.rate is None else f'{args.rate:g} Hz'}; parameters from {source}")
    print(f"{'poles':<24} {'rms v1 obs-meas':>16} {'rms v2 obs-meas':>16} {'rms v2 obs-diff':>16}")
    for e in report["replays"]:
        print(f"{e['poles']:<24} {e['rms_v_obs_minus_measured'][0]:>16.4g} {e['rms_v_obs_minus_measured'][1]:>16.4g}"
              f" {e['rms_v_obs_minus_differentiated'][1]:>16.4g}")
    for p in report.get("plots", []):
        print(f"wrote {p}")
    return 0
