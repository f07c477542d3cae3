"""``dd2lm report BAG [--out DIR]``: standard plots and a one-page summary of a run."""
from __future__ import annotations

import argparse

from dd2lm.cli.common import add_param_args, params_for_run


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="plots and a one-page summary of a recorded run",
                       description="Plot a run's positions and set points, measured and observed "
                                   "velocities, applied and commanded voltages and tracking errors "
                                   "(time from the run's start), and write summary.md with its "
                                   "configuration, tracking errors, peaks, voltage saturation and timing.")
    p.add_argument("bag", metavar="BAG", help="rosbag2 directory with joint_states and applied_voltage")
    p.add_argument("--out", metavar="DIR", default=None, help="output directory (default: BAG-report)")
    p.add_argument("--animate", action="store_true", help="also write arm.gif (see dd2lm animate)")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dd2lm_control.report import write_report
    from dd2lm_control.validation import arm_record_from_bag

    rec = arm_record_from_bag(args.bag)
    params, _ = params_for_run(args, rec.config)
    out = Path(args.out) if args.out else Path(str(Path(args.bag)) + "-report")
    _, files = write_report(rec, out, params.amplifier.v_max, args.animate,
                            (params.arm.l1, params.arm.l2))
    print((out / "summary.md").read_text())
    for f in files:
        print(f"wrote {f}")
    return 0
