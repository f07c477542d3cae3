"""``dd2lm validate BAG --mode open-loop|closed-loop --friction ...``: the model against a run (§4.3)."""
from __future__ import annotations

import argparse
import json

from dd2lm.cli.common import add_param_args, default_of, params_for_run

DESCRIPTION = """Simulate a recorded run with the arm model and compare. open-loop feeds the
recorded applied voltages to the model from the first measured state;
closed-loop feeds the recorded reference through the controller the bag's
config records name, with their gains (or --controller, --kp, --kv), and the
model. The arm parameters are --params/--set, else those the run's hardware
node recorded, else config/dd2lm.yaml. Prints the RMS error and
the variance accounted for (VAF) of positions and velocities per joint for
each friction model, and with --out writes plots like figures 4.16-4.24."""

def register(sub: argparse._SubParsersAction) -> None:
    from dd2lm_control.validation import validate, validation_plant
    from dd2lm_sim.arm_model import BACKENDS, build_arm_model
    from dd2lm_sim.friction import FRICTION_MODELS

    p = sub.add_parser("validate", help="compare the arm model with a recorded run",
                       description=DESCRIPTION)
    p.add_argument("bag", metavar="BAG", help="rosbag2 directory with joint_states and applied_voltage")
    p.add_argument("--mode", choices=("open-loop", "closed-loop"), default=default_of(validate, "mode"),
                   help="simulation mode (default: %(default)s)")
    friction = default_of(validation_plant, "friction")
    p.add_argument("--friction", nargs="+", choices=FRICTION_MODELS, default=[friction], metavar="MODEL",
                   help=f"friction model(s) to simulate: {', '.join(FRICTION_MODELS)} (default: {friction})")
    p.add_argument("--backend", default=default_of(build_arm_model, "backend"), choices=sorted(BACKENDS),
                   help="rigid-body model (default: %(default)s)")
    p.add_argument("--max-step", type=float, default=default_of(validation_plant, "max_step"), metavar="S",
                   help="largest integration step [s] (default: %(default)g)")
    p.add_argument("--controller", default=None, help="closed loop: controller name (default: the bag's)")
    p.add_argument("--kp", type=float, nargs="+", default=None, help="closed loop: kp, one or per joint")
    p.add_argument("--kv", type=float, nargs="+", default=None, help="closed loop: kv, one or per joint")
    p.add_argument("--out", metavar="DIR", help="write plots and metrics.json here")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    add_param_args(p)
    p.set_defaults(func=run)


def controller_for(args, rec, model):
    """The closed-loop controller on the arm ``model``: --controller/--kp/--kv over what the
    bag's config records (the stack's controller node, or an offline run's record)."""
    from dd2lm_control.controllers import make_controller

    cfg = rec.config.controller()
    name = args.controller or cfg.get("controller")
    if not name:
        raise ValueError(f"{rec.source}: the config topic names no controller (no controller node "
                         "record, no run record with one); pass --controller NAME")
    model_based = ("friction", "coulomb", "coulomb_width", "ki", "i_max")
    keys = ("kp", "kv", "v_max") + (model_based if name in ("feedforward", "computed_torque") else ())
    gains = {k: cfg[k] for k in keys if k in cfg and name == cfg.get("controller")}
    for key in ("kp", "kv"):
        value = getattr(args, key)
        if value is not None:
            if len(value) not in (1, 2):
                raise ValueError(f"--{key} takes one value or one per joint, got {len(value)}")
            gains[key] = value[0] if len(value) == 1 else tuple(value)
    return make_controller(name, model, **gains)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dd2lm_control.validation import arm_record_from_bag, validate, validation_plant
    from dd2lm_control.validation.plots import plot_validation
    from dd2lm_sim.arm_model import build_arm_model

    if not args.max_step > 0:
        raise ValueError(f"--max-step {args.max_step!r} must be > 0 s")
    rec = arm_record_from_bag(args.bag)
    params, source = params_for_run(args, rec.config)
    if args.mode == "closed-loop":
        rec.reference_at(rec.t[:1])          # names the missing reference topic before anything runs
    model = build_arm_model(params, backend=args.backend)
    sims, report = {}, {"bag": str(args.bag), "mode": args.mode, "parameters_from": source, "friction": {}}
    for friction in dict.fromkeys(args.friction):
        plant = validation_plant(model, friction, args.max_step)
        controller = controller_for(args, rec, model) if args.mode == "closed-loop" else None
        sims[friction], report["friction"][friction] = validate(rec, plant, args.mode, controller)
    if args.out:
        out = Path(args.out)
        report["plots"] = [str(p) for p in plot_validation(out, rec, sims, args.mode)]
        (out / "metrics.json").write_text(json.dumps(report, indent=2))
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"{args.mode} validation of {args.bag} ({len(rec.t)} samples, {rec.t[-1] - rec.t[0]:.3g} s; "
          f"parameters from {source})")
    print(f"{'friction':<10} {'joint':>5} {'rms q [rad]':>12} {'VAF q [%]':>10} {'rms v [rad/s]':>14} {'VAF v [%]':>10}")
    for friction, m in report["friction"].items():
        for j in range(2):
            print(f"{friction:<10} {j + 1:>5} {m['position']['rms'][j]:>12.4g} {m['position']['vaf'][j]:>10.2f} "
                  f"{m['velocity']['rms'][j]:>14.4g} {m['velocity']['vaf'][j]:>10.2f}")
    for p in report.get("plots", []):
        print(f"wrote {p}")
    return 0
