"""``dd2lm urdf``: print the arm's URDF for RViz and other tools."""
from __future__ import annotations

import argparse
import sys

from dd2lm.cli.common import add_param_args, params_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("urdf", help="print the arm's URDF",
                       description="Print the URDF of the arm built from the parameter file.")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dd2lm_sim.rigid_body import urdf
    sys.stdout.write(urdf(params_from_args(args)))
    return 0
