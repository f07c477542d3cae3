"""``dd2lm dynamics inverse|forward``: the arm's model over a CSV of states; ``--model FILE``:
any bond-graph file's generated inverse and forward models, one column per joint."""
from __future__ import annotations

import argparse
import sys

from dd2lm.cli.common import add_param_args, default_of, params_from_args

INVERSE_IN = ("q1", "q2", "v1", "v2", "a1", "a2")
INVERSE_OUT = ("tau1", "tau2", "u1", "u2")
FORWARD_IN = ("q1", "q2", "v1", "v2", "u1", "u2")
FORWARD_OUT = ("a1", "a2")


def register(sub: argparse._SubParsersAction) -> None:
    from dd2lm_sim.arm_model import BACKENDS, ArmModel, build_arm_model
    from dd2lm_sim.friction import FRICTION_MODELS

    parser = sub.add_parser("dynamics", help="inverse or forward dynamics over a CSV of states",
                            description="Inverse or forward dynamics of the arm with its motors.")
    modes = parser.add_subparsers(dest="mode", metavar="MODE", required=True)
    docs = {
        "inverse": ("columns q1,q2,v1,v2,a1,a2 (rad, rad/s, rad/s²; q2 relative) -> "
                    "tau1,tau2 [N·m] (eq 6.34-6.35) and u1,u2 [V] (eq 6.36)"),
        "forward": "columns q1,q2,v1,v2,u1,u2 (u in volts) -> a1,a2 [rad/s²]",
    }
    for mode, doc in docs.items():
        p = modes.add_parser(mode, help=doc, description=doc)
        p.add_argument("csv", metavar="IN.csv", help="input CSV with a header ('-' for stdin)")
        p.add_argument("--backend", default=default_of(build_arm_model, "backend"), choices=sorted(BACKENDS),
                       help="rigid-body model (default: %(default)s)")
        p.add_argument("--friction", default=default_of(ArmModel.inverse_torque, "friction"),
                       choices=FRICTION_MODELS, help="joint friction law (default: %(default)s, as eq 6.34-6.35)")
        p.add_argument("--model", metavar="FILE", default=None,
                       help="bond-graph model file (e.g. from `dd2lm bondgraph from-urdf`): columns "
                            "q1..qn, v1..vn, then a1..an (inverse) or the inputs (forward): tau1..taun "
                            "for joint torques, u1..un [V] for motors; the inverse prints tau1..taun "
                            "[N*m] (and u1..un with motors), with the file's own friction "
                            "(default: the DD2lm, columns above)")
        add_param_args(p)
        p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.model is not None:
        return run_model(args)
    import numpy as np

    from dd2lm_control.csv_table import read_table, write_columns
    from dd2lm_sim.arm_model import build_arm_model

    params = params_from_args(args)
    model = build_arm_model(params, backend=args.backend)
    columns = INVERSE_IN if args.mode == "inverse" else FORWARD_IN
    table = read_table(args.csv, columns)
    out = []
    for q1, q2, v1, v2, x1, x2 in table:
        q, v, x = np.array([q1, q2]), np.array([v1, v2]), np.array([x1, x2])
        if args.mode == "inverse":
            tau = model.inverse_torque(q, v, x, args.friction)
            out.append(np.concatenate([tau, model.motor_voltage(v, tau)]))
        else:
            out.append(model.forward_from_voltage(q, v, x, args.friction))
    write_columns(sys.stdout, INVERSE_OUT if args.mode == "inverse" else FORWARD_OUT, np.array(out))
    return 0


def _columns(prefix: str, n: int) -> list[str]:
    return [f"{prefix}{i}" for i in range(1, n + 1)]


def run_model(args: argparse.Namespace) -> int:
    """Inverse or forward dynamics of the bond-graph file ``args.model`` (generated code)."""
    import numpy as np

    from dd2lm_control.csv_table import read_table, write_columns
    from dd2lm_sim.bondgraph.forms import motor_law, torque_driven
    from dd2lm_sim.bondgraph.model import load_model
    from dd2lm_sim.bondgraph.numeric import JointMap, load_form
    from dd2lm_sim.params import load_params, parse_overrides

    for option, value, default in (("--backend", args.backend, default_of_backend()),
                                   ("--friction", args.friction, default_of_friction())):
        if value != default:
            raise ValueError(f"{option} {value}: not with --model (the model file's own bond graph "
                             "and friction elements are used)")
    model = load_model(args.model)
    n = len(model.joints)
    if n == 0:
        raise ValueError(f"{model.source}: the model has no 'joints' to map the columns onto")
    # --set of a number the model file gives overrides it there; the rest are Params fields
    overrides = parse_overrides(args.overrides)
    local = {k: v for k, v in overrides.items() if k in model.parameters
             and not isinstance(model.parameters[k], str)}
    params = load_params(args.params, {k: v for k, v in overrides.items() if k not in local})
    motors = not torque_driven(model)
    form = load_form(args.mode, params, args.model, local)
    joints = JointMap(form)
    q_v = _columns("q", n) + _columns("v", n)
    if args.mode == "inverse":
        table = read_table(args.csv, q_v + _columns("a", n))
        out = []
        for row in table:
            x = joints.state(row[:n], row[n:2 * n])
            tau = form.y(x, row[2 * n:])
            volts = form.fns.motor_voltages(x.tolist(), tau.tolist()) if motors else ()
            out.append(np.concatenate([tau, volts]))
        names = _columns("tau", n) + (_columns("u", n) if motors else [])
    else:
        inputs = ([s.name for s in motor_law(model).inputs] if motors
                  else [model.elements[j.actuator].input for j in model.joints])
        if sorted(inputs) != sorted(form.input_names):
            raise ValueError(f"{model.source}: the model's inputs ({', '.join(form.input_names)}) are "
                             f"not one per joint's actuator ({', '.join(inputs)})")
        order = [inputs.index(name) for name in form.input_names]   # file order from joint order
        table = read_table(args.csv, q_v + _columns("u" if motors else "tau", n))
        out = [form.joint_acceleration(joints.state(row[:n], row[n:2 * n]), row[2 * n:][order])
               for row in table]
        names = _columns("a", n)
    write_columns(sys.stdout, names, np.array(out).reshape(len(out), len(names)))
    return 0


def default_of_backend() -> str:
    from dd2lm_sim.arm_model import build_arm_model
    return default_of(build_arm_model, "backend")


def default_of_friction() -> str:
    from dd2lm_sim.arm_model import ArmModel
    return default_of(ArmModel.inverse_torque, "friction")
