"""Options shared by the subcommands: the parameter file and overrides, pole lists."""
from __future__ import annotations

import argparse
import math
import re

from dd2lm_control import interface


def add_param_args(parser: argparse.ArgumentParser) -> None:
    """Add ``--params F [OVERLAY ...]`` (a base file, then overlays merged in order) and
    repeatable ``--set KEY=VALUE``."""
    parser.add_argument("--params", metavar="F", nargs="+", action="extend", default=None,
                        help="arm parameter file, then overlays merged in order (e.g. what identify "
                             "--write-params wrote; default: config/dd2lm.yaml)")
    parser.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                        dest="overrides", help="override one parameter, e.g. --set b1=0 (repeatable)")


def params_from_args(args: argparse.Namespace):
    """Load the parameters named by :func:`add_param_args` options."""
    from dd2lm_sim.params import load_params
    return load_params(args.params, args.overrides)


def params_for_run(args: argparse.Namespace, config, node: str = interface.HW_NODE) -> tuple[object, str]:
    """The parameters of a recorded run and where they came from: ``--params``/``--set`` when
    given, else those node ``node`` recorded on the bag's ``config`` (default: the hardware
    node's, the arm that ran), else config/dd2lm.yaml. ``config`` is a
    :class:`dd2lm_control.run_config.RunConfig`."""
    from dd2lm_sim.params import load_params
    if args.params is not None or args.overrides:
        return params_from_args(args), "--params/--set"
    recorded = config.arm_parameters(node) if config else {}
    if recorded:
        return load_params(None, recorded), f"the bag's config ({node}'s parameters)"
    return load_params(), "config/dd2lm.yaml"


def add_model_arg(parser: argparse.ArgumentParser) -> None:
    """Add the optional positional MODEL: a bond-graph file (default: the shipped DD2lm)."""
    parser.add_argument("model", nargs="?", default=None, metavar="MODEL",
                        help="bond-graph model file (default: config/models/dd2lm.yaml)")


def add_model_option(parser: argparse.ArgumentParser, positional: bool = False) -> None:
    """Add ``--model FILE`` (a bond-graph file; e.g. from ``dd2lm bondgraph from-urdf``); with
    ``positional``, the command's MODEL positional names it too (:func:`model_path` reads either)."""
    parser.add_argument("--model", metavar="FILE", dest="model_file", default=None,
                        help="bond-graph model file" + (" (the same as MODEL)" if positional else
                                                        " (default: config/models/dd2lm.yaml)"))


def model_path(args: argparse.Namespace):
    """The model file of :func:`add_model_option` (and MODEL, if the command has it); None: the
    DD2lm's. Both given and different: a ValueError naming them."""
    positional = getattr(args, "model", None)
    if args.model_file is not None and positional is not None and args.model_file != positional:
        raise ValueError(f"MODEL {positional} and --model {args.model_file}: give the model file once")
    return args.model_file if args.model_file is not None else positional


#: what argparse reads as a value rather than an option: anything that starts like a negative
#: number ("-10", "-.5", "-10,-10,-10,-10", "-5+2j,-5-2j"; no option of ours starts so)
_NEGATIVE_VALUE = re.compile(r"^-\.?\d")


def pole_list(text: str) -> tuple[complex | float, ...]:
    """argparse type of a pole list: comma-separated numbers [1/s] with negative real parts."""
    try:
        poles = tuple(complex(p.strip()) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"'{text}' must be comma-separated numbers [1/s], e.g. -10,-10,-10,-10") from None
    bad = [p for p in poles if not (math.isfinite(p.real) and math.isfinite(p.imag) and p.real < 0)]
    if bad:
        raise argparse.ArgumentTypeError(
            f"'{text}': pole {_pole_text(bad[0])} is out of range: each pole's real part must be "
            "< 0 1/s (a stable observer)")
    return tuple(p.real if p.imag == 0 else p for p in poles)


def _pole_text(p: complex) -> str:
    return f"{p.real:g}" if p.imag == 0 else f"{p.real:g}{p.imag:+g}j"


def poles_text(poles) -> str:
    """A pole list as the option takes it: '-10,-10,-10,-10'."""
    return ",".join(_pole_text(complex(p)) for p in poles)


def add_poles_arg(parser: argparse.ArgumentParser, default, repeat: bool = False,
                  help: str = "observer poles [1/s], comma-separated") -> None:
    """Add ``--poles P1,P2,...`` (:func:`pole_list`; ``repeat``: once per comparison). A list
    that starts with '-' reads as the value: ``--poles -10,-10,-10,-10`` works as
    ``--poles=-10,-10,-10,-10`` does."""
    text = poles_text(default)
    parser.add_argument("--poles", type=pole_list, action="append" if repeat else "store",
                        default=None if repeat else pole_list(text), metavar="P1,P2,...",
                        help=f"{help} (default: {text}" + ("; repeat to compare)" if repeat else ")"))
    parser._negative_number_matcher = _NEGATIVE_VALUE  # argparse's own hook for negative values


def default_of(factory, name: str):
    """The default of parameter ``name`` of ``factory`` (a function or class): what a command
    passes on when its option is not given, so its help cannot drift from the code."""
    import inspect
    return inspect.signature(factory).parameters[name].default
