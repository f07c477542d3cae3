"""``dd2lm demo``: the main job (`make demo`).

Runs the ROS 2 stack on the simulated arm — the nonlinear observer and
computed torque with the bond-graph inverse model on the demanding profile,
both with the friction identified from the arm's own identification runs
(config/stack/computed_torque_friction.yaml), one process per node at 1 kHz, in
lockstep by default (deterministic: the plant steps when each command has
arrived) or ``--real-time`` — records the bag, writes the plots and prints
the run summary.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from dd2lm.cli.stack import add_domain_arg, add_overlay_arg
from dd2lm_control import interface
from dd2lm_sim.params import DEFAULT_PARAMS_FILE

CONFIG = DEFAULT_PARAMS_FILE.parent / "stack" / "computed_torque_friction.yaml"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the main job (make demo): the stack, a bag, plots, a summary",
                       description=__doc__.split("\n\n")[1].replace("\n", " "))
    p.add_argument("--config", default=str(CONFIG), metavar="FILE",
                   help="stack file (default: %(default)s)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="run length [s] (default: the whole profile)")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="sample rate [Hz] (default: the stack file's, else 1000)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output directory for bag, plots and summary (default: runs/demo-<time>)")
    p.add_argument("--real-time", action="store_true",
                   help="run against the wall clock instead of in lockstep")
    add_overlay_arg(p)
    add_domain_arg(p)
    p.set_defaults(func=run)


def profile_duration(config: Path) -> float:
    """The length [s] of the trajectory node's profile in a stack file."""
    import yaml

    from dd2lm.nodes.trajectory_node import TrajectoryParameters, build_profile
    from dd2lm.stack.launcher import node_block
    from dd2lm_sim.schema import build

    block = node_block(yaml.safe_load(Path(config).read_text()), interface.TRAJECTORY_NODE)
    given = {k: block[k] for k in ("profile", "amplitude", "ramp", "hold") if k in block}
    return build_profile(build(TrajectoryParameters, given, str(config))).duration


def run(args: argparse.Namespace) -> int:
    import json

    from dd2lm.cli.stack import run_and_summarize
    from dd2lm_control.report import write_report
    from dd2lm_control.validation.arm_record import arm_record_from_bag

    out = Path(args.out or f"runs/demo-{time.strftime('%Y%m%d-%H%M%S')}")
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"--out {out} exists and is not empty")
    out.mkdir(parents=True, exist_ok=True)
    duration = args.duration or profile_duration(Path(args.config))
    mode = "real time" if args.real_time else "lockstep"
    print(f"dd2lm demo: {Path(args.config).name}, {duration:.2f} s, {mode}; output in {out}", flush=True)
    stack_args = argparse.Namespace(config=args.config, duration=duration, rate=args.rate,
                                    bag=str(out / "bag"), lockstep=not args.real_time,
                                    domain_id=args.domain_id, params_overlay=args.params_overlay)
    summary, result = run_and_summarize(stack_args, stream=sys.stdout)
    if (out / "bag").exists():
        try:
            from dd2lm_sim.params import load_params
            rec = arm_record_from_bag(out / "bag")
            _, files = write_report(rec, out, load_params().amplifier.v_max, animation=True)
            summary["plots"] = [str(f) for f in files]
        except ValueError as exc:  # BagError: a run too short to plot
            summary["plots"] = f"not written: {exc}"
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))
    return 0 if result.ok else 1
