"""``dd2lm identify BAG --joint N --method svf|svd|linear``: joint inertia and friction (§4.2)."""
from __future__ import annotations

import argparse
import json

from dd2lm.cli.common import add_param_args, params_for_run
from dd2lm_control import interface

DESCRIPTION = """Least-squares identification of one joint's inertia I, viscous slope B and
stiction levels f1 (w > 0), f2 (w < 0) of eq 4.3 from a bag with joint_states
and applied_voltage topics. Methods: svf (state variable filter, eq 4.9), svd
(integrated eq 4.10, pseudo-inverse), linear (svf without stiction). k2, k3 = k2
and ra come from --model FILE's motor law (a bond-graph file with motors, e.g.
config/models/three_link.yaml), else from --params/--set, else from the
parameters the bag's hardware node recorded, else config/dd2lm.yaml. Any joint
1..n of an n-joint record. Results in SI units; an estimate no joint can
have (I <= 0, B < 0, f1 or f2 < 0) is flagged with the reason."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("identify", help="identify a joint's inertia and friction from a bag",
                       description=DESCRIPTION)
    p.add_argument("bag", metavar="BAG", help="rosbag2 directory (MCAP)")
    p.add_argument("--joint", type=int, required=True, metavar="N",
                   help="joint number, 1..n (1 or 2 for the DD2lm)")
    p.add_argument("--model", metavar="FILE", default=None,
                   help="bond-graph model file whose motor law gives k2, k3 and ra of the joint "
                        "(default: the parameters' motor constants)")
    p.add_argument("--method", choices=("svf", "svd", "linear"), default="svf",
                   help="identification method (default: %(default)s)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", metavar="DIR", help="write plots of the data and of the identified model")
    p.add_argument("--cutoff", type=float, default=20.0, metavar="HZ",
                   help="zero-phase first-order Butterworth pre-filter cutoff (default: %(default)g Hz)")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="resampling rate (default: the joint_states median rate)")
    p.add_argument("--svf-pole", type=float, default=10.0, metavar="RAD_S",
                   help="state variable filter pole λ, C(s) = (s+λ)² (default: %(default)g rad/s)")
    p.add_argument("--stationary-threshold", type=float, default=None, metavar="RAD_S",
                   help="speed below which stiction holds the link (default: from the noise level)")
    p.add_argument("--velocity", choices=("measured", "angle"), default="measured",
                   help="velocity signal: the measured one (tachometer) or the differentiated angle "
                        "(for a noisy tachometer, as the thesis did for joint 2; default: %(default)s)")
    p.add_argument("--write-params", metavar="OVERLAY", default=None,
                   help="write the identified keys as a parameter overlay (config/dd2lm.yaml's format; "
                        "an existing overlay keeps its other keys)")
    p.add_argument("--motion-topic", default=interface.JOINT_STATES, help="JointState topic (default: %(default)s)")
    p.add_argument("--voltage-topic", default=interface.APPLIED_VOLTAGE,
                   help="Float64MultiArray voltage topic (default: %(default)s)")
    add_param_args(p)
    p.set_defaults(func=run)


NAMES = {"svf": "state variable filter, eq 4.9", "svd": "SVD on the integrated eq 4.10",
         "linear": "state variable filter, linear friction"}


def run(args: argparse.Namespace) -> int:
    from dd2lm_control.identification import (
        fit,
        model_motor_constants,
        motor_constants,
        prepare_record,
        record_from_bag,
    )

    from dd2lm_control.run_config import read_config

    if args.joint < 1:
        raise ValueError(f"--joint {args.joint} is out of range: must be 1..n (n the record's joints)")
    record = record_from_bag(args.bag, args.joint, args.motion_topic, args.voltage_topic)
    params, source = params_for_run(args, read_config(args.bag))
    if args.model is not None:
        motor = model_motor_constants(args.model, args.joint, params)
        source = f"{args.model}'s motors"
    else:
        motor = motor_constants(params, args.joint)
    segments, prepared, thr = prepare_record(record, args.cutoff, args.rate, args.stationary_threshold,
                                               args.velocity)
    result = fit(prepared, motor, args.method, args.joint, thr,
                 args.svf_pole)
    written = {}
    if args.write_params:
        from dd2lm_control.identification.overlay import write_overlay
        written = write_overlay(args.write_params, result, str(args.bag), NAMES[result.method])
    plots = []
    if args.plot:
        from dd2lm_control.identification.plots import plot_identification
        from dd2lm_control.identification.simulate import simulate_joint
        sim = [simulate_joint(result, motor, s.t, s.u, p.q[0], p.v[0]) for s, p in zip(segments, prepared)]
        plots = [str(p) for p in plot_identification(args.plot, segments, prepared, result, sim)]
    if args.json:
        out = result.as_dict()
        out.update(bag=str(args.bag), k2=motor.k2, k3=motor.k3, ra=motor.ra, parameters_from=source,
                   plots=plots, written=written, overlay=args.write_params)
        print(json.dumps(out, indent=2))
        return 0
    r = result
    flagged = {f["parameter"]: f for f in r.nonphysical()}

    def mark(name):
        return "  NON-PHYSICAL" if name in flagged else ""
    print(f"joint {r.joint}, {r.method} ({NAMES[r.method]}): {r.samples} samples in {r.segments} "
          f"segment(s), {r.stationary_samples} held by stiction (|w| <= {r.stationary_threshold:.3g} rad/s)")
    print(f"  I  = {r.I:.5g} kg*m^2{mark('I')}")
    print(f"  B  = {r.B:.5g} N*m*s/rad{mark('B')}")
    if r.f1 is not None:
        print(f"  f1 = {r.f1:.5g} N*m  (w > 0){mark('f1')}")
        print(f"  f2 = {r.f2:.5g} N*m  (w < 0){mark('f2')}")
    print(f"  condition number {r.condition_number:.4g}, relative residual {r.residual:.4g}")
    print(f"  (k2 = {motor.k2:g} N*m/A, k3 = {motor.k3:g} V*s/rad, ra = {motor.ra:g} ohm, from {source})")
    for f in flagged.values():
        print(f"  non-physical {f['parameter']} = {f['value']:.3g}: {f['reason']}")
    if written:
        print(f"  wrote {', '.join(f'{k} = {v:.5g}' for k, v in written.items())} to {args.write_params}")
    for p in plots:
        print(f"  wrote {p}")
    return 0
