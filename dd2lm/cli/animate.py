"""``dd2lm animate BAG [--out F] [--fps N]``: a GIF of the arm in a recorded run."""
from __future__ import annotations

import argparse

from dd2lm.cli.common import add_param_args, params_for_run

DESCRIPTION = """Draw both links of the arm from the bag's joint_states, with the set point
(the reference) as a grey ghost and the tip's last second as a trail, one frame
per 1/fps s of the run, and write a GIF (matplotlib's Pillow writer) that plays
in real time. The link lengths are those of --params/--set, else those the run's
hardware node recorded (the arm it ran), else config/dd2lm.yaml's."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("animate", help="a GIF of the arm's links in a recorded run", description=DESCRIPTION)
    p.add_argument("bag", metavar="BAG", help="rosbag2 directory with joint_states (and reference)")
    p.add_argument("--out", metavar="F", default=None, help="GIF to write (default: BAG-arm.gif)")
    p.add_argument("--fps", type=float, default=25.0, metavar="N",
                   help="frames per second of run time, in (0, 100] (default: %(default)g)")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dd2lm_control.animation import animate_arm, frame_times
    from dd2lm_control.validation import arm_record_from_bag

    rec = arm_record_from_bag(args.bag)
    frames = len(frame_times(float(rec.t[-1]), args.fps))
    params, _ = params_for_run(args, rec.config)
    lengths = (params.arm.l1, params.arm.l2)
    out = Path(args.out) if args.out else Path(str(Path(args.bag).resolve()) + "-arm.gif")
    animate_arm(rec, out, lengths, args.fps)
    print(f"wrote {out}: {frames} frames at {args.fps:g} fps, {rec.t[-1]:.2f} s, "
          f"links {lengths[0]:g} m and {lengths[1]:g} m")
    return 0
