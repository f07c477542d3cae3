"""``dd2lm dynamics inverse|forward``: the arm's model over a CSV of states."""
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
        add_param_args(p)
        p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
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
