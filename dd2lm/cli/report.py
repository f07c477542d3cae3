"""``dd2lm report BAG [--out DIR]``: standard plots and a one-page summary of a run."""
from __future__ import annotations

import argparse

from dd2lm.cli.common import add_param_args, params_from_args
from dd2lm_control import interface


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="plots and a one-page summary of a recorded run",
                       description="Plot a run's positions and set points, measured and observed "
                                   "velocities and voltages, and write summary.md with its tracking "
                                   "errors, peaks, voltage saturation and timing.")
    p.add_argument("bag", metavar="BAG", help="rosbag2 directory with joint_states and applied_voltage")
    p.add_argument("--out", metavar="DIR", default=None, help="output directory (default: BAG-report)")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dd2lm_control.bag import BagError, read_topics
    from dd2lm_control.report import write_report
    from dd2lm_control.validation import arm_record_from_bag

    params = params_from_args(args)
    rec = arm_record_from_bag(args.bag)
    try:
        cmd = read_topics(args.bag, [interface.VOLTAGE_COMMAND])[interface.VOLTAGE_COMMAND]
        command = (cmd.t, cmd.values["data"][:, :2])
    except BagError:
        command = None
    out = Path(args.out) if args.out else Path(str(Path(args.bag)) + "-report")
    _, files = write_report(rec, out, params.amplifier.v_max, command)
    print((out / "summary.md").read_text())
    for f in files:
        print(f"wrote {f}")
    return 0
