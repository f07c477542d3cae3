"""Options shared by the subcommands: the parameter file and overrides."""
from __future__ import annotations

import argparse


def add_param_args(parser: argparse.ArgumentParser) -> None:
    """Add ``--params F`` and repeatable ``--set KEY=VALUE``."""
    parser.add_argument("--params", metavar="F", default=None,
                        help="arm parameter file (default: config/dd2lm.yaml)")
    parser.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                        dest="overrides", help="override one parameter, e.g. --set b1=0 (repeatable)")


def params_from_args(args: argparse.Namespace):
    """Load the parameters named by :func:`add_param_args` options."""
    from dd2lm_sim.params import load_params
    return load_params(args.params, args.overrides)


def add_model_arg(parser: argparse.ArgumentParser) -> None:
    """Add the optional positional MODEL: a bond-graph file (default: the shipped DD2lm)."""
    parser.add_argument("model", nargs="?", default=None, metavar="MODEL",
                        help="bond-graph model file (default: config/models/dd2lm.yaml)")
