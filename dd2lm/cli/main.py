"""Entry point of the ``dd2lm`` command.

Each module in :data:`SUBCOMMANDS` has ``register(subparsers)``, which adds its
parser and sets ``func(args) -> int``. Heavy imports happen inside ``func`` so
``dd2lm --help`` stays fast.
"""
from __future__ import annotations

import argparse
import importlib
import sys

SUBCOMMANDS = (
    "dd2lm.cli.dynamics",
    "dd2lm.cli.urdf",
    "dd2lm.cli.demo",
    "dd2lm.cli.simulate",
    "dd2lm.cli.observer_gains",
    "dd2lm.cli.linearize",
    "dd2lm.cli.bondgraph",
    "dd2lm.cli.derive",
    "dd2lm.cli.draw",
    "dd2lm.cli.identify",
    "dd2lm.cli.friction_pipeline",
    "dd2lm.cli.validate",
    "dd2lm.cli.report",
    "dd2lm.cli.animate",
    "dd2lm.cli.stack",
    "dd2lm.cli.replay_observer",
    "dd2lm.cli.robustness",
    "dd2lm.cli.plant",
    "dd2lm.cli.thesis",
)


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dd2lm", description="Bond-graph control stack for the direct-drive two-link manipulator.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in SUBCOMMANDS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from dd2lm_sim.params import ParamError

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (CliError, ParamError, ValueError) as exc:
        message = " ".join(str(exc).split())  # one line, whatever the library said
        print(f"dd2lm {args.command}: error: {message}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
