"""``dd2lm stack``: run the ROS 2 stack, one process per node (or composed), and print its summary."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("stack", help="run the ROS 2 stack (one process per node) and summarise it",
                       description="Start the hardware, observer, controller, trajectory and "
                       "recorder nodes, run, stop them cleanly and print a JSON summary.")
    p.add_argument("--config", required=True, metavar="FILE",
                   help="stack parameter file, e.g. config/stack/computed_torque.yaml")
    p.add_argument("--duration", type=float, default=5.0, metavar="S",
                   help="run length [s] (sim time in lockstep; default: %(default)g)")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="sample rate [Hz] (default: the file's, else 1000)")
    p.add_argument("--bag", default=None, metavar="DIR",
                   help="keep the bag here (default: a temporary directory, removed after the "
                        "summary unless the run failed)")
    p.add_argument("--lockstep", action="store_true",
                   help="step the simulated arm only when each command has arrived (sim time, "
                        "deterministic)")
    p.add_argument("--compose", action="store_true",
                   help="run the trajectory, observer and controller nodes in one process on one "
                        "executor (the hardware node and the recorder stay apart); same nodes, "
                        "topics, parameters and bag")
    p.add_argument("--model", default=None, metavar="FILE",
                   help="the arm's bond-graph model file (e.g. config/models/three_link.yaml); "
                        "default: the stack file's launcher.model_file, else the DD2lm's")
    p.add_argument("--params", default=None, metavar="FILE",
                   help="the arm's parameter file (e.g. config/three_link.yaml); default: the "
                        "stack file's launcher.params_file, else config/dd2lm.yaml")
    add_overlay_arg(p)
    add_domain_arg(p)
    p.set_defaults(func=run)


def add_overlay_arg(p: argparse.ArgumentParser) -> None:
    """``--params-overlay F [F ...]``: parameter overlays of the model nodes (also dd2lm demo)."""
    p.add_argument("--params-overlay", nargs="+", action="extend", default=[], metavar="F",
                   help="parameter overlays (config/dd2lm.yaml's format, e.g. from identify "
                        "--write-params) the controller and observer read after the stack file and "
                        "its launcher block's params_overlay; the hardware node keeps the arm's own")


def add_domain_arg(p: argparse.ArgumentParser) -> None:
    """``--domain-id N``: the run's ROS domain (also dd2lm demo)."""
    p.add_argument("--domain-id", type=int, default=None, metavar="N",
                   help="ROS_DOMAIN_ID of the run, 0-232 (default: the environment's ROS_DOMAIN_ID "
                        "if set, else one in 100-230 that no DDS participant on this machine "
                        "uses); printed at the start, so other tools can watch the run")


def announce(stack, source: str, stream=None) -> None:
    """Say which ROS domain the run is on (to stderr: stdout is the JSON summary)."""
    import sys
    d = stack.domain
    print(f"dd2lm: ROS_DOMAIN_ID={d} ({source}); watch with e.g. "
          f"ROS_DOMAIN_ID={d} ros2 topic echo /dd2lm/joint_states", file=stream or sys.stderr, flush=True)


def run_and_summarize(args: argparse.Namespace, during=None, stream=None) -> tuple[dict, object]:
    """Run the stack for ``args`` and return (summary dict, RunResult); the ROS domain in use
    is printed to ``stream`` (default: stderr) once the nodes start."""
    from dd2lm.stack.launcher import StackError, make_plan, requested_domain, run_stack
    from dd2lm.stack.summary import run_warnings, summarize
    from dd2lm_control.bag import BagError

    try:
        domain, source = requested_domain(args.domain_id)
        plan = make_plan(args.config, args.duration, args.rate, args.bag, args.lockstep, domain,
                         overlays=getattr(args, "params_overlay", ()),
                         compose=getattr(args, "compose", False),
                         params_file=getattr(args, "params", None),
                         model_file=getattr(args, "model", None))
    except StackError as exc:
        raise ValueError(str(exc)) from exc
    result = run_stack(plan, during, started=lambda stack: announce(stack, source, stream))
    rate = plan.rate_hz
    summary = {"config": str(plan.config), "mode": "lockstep" if plan.lockstep else "real_time",
               "nominal_rate_hz": float(rate), "domain_id": result.domain_id, "nodes": plan.nodes,
               "processes": plan.processes(), "params_overlay": [str(f) for f in plan.overlays],
               "params_file": str(plan.params_file),
               "model_file": str(plan.model_file) if plan.model_file else None}
    try:
        summary.update(summarize(result.bag, float(rate)))
    except BagError as exc:
        result.failures.append(f"no summary: {exc}")
    summary.update(cpu_percent=result.cpu, wall_s=round(result.wall_s, 3),
                   exit_codes=result.exit_codes, bag=str(result.bag), ok=result.ok,
                   failures=result.failures)
    warnings = run_warnings(summary)
    if warnings:
        summary["warnings"] = warnings
    if plan.lockstep and summary.get("ticks"):
        # ticks over the wall time between the first and last sample's reception:
        # start-up and the flush on stop are not steps
        span = summary.get("received_span_s") or result.wall_s
        summary["lockstep_steps_per_s"] = round((summary["ticks"] - 1) / max(span, 1e-9), 1)
    return summary, result


def run(args: argparse.Namespace) -> int:
    import json
    import shutil
    import sys

    summary, result = run_and_summarize(args)
    if args.bag is None:
        if result.ok:   # the temporary bag goes, and the summary says so rather than name it
            shutil.rmtree(result.bag.parent, ignore_errors=True)
            summary["bag"] = None
            summary["bag_note"] = "removed after the summary; --bag DIR keeps it"
        else:
            summary["bag_note"] = "kept: the run failed"
    if result.logs and not result.ok:
        summary["logs"] = str(next(iter(result.logs.values())).parent)
    for warning in summary.get("warnings", []):
        print(f"dd2lm stack: warning: {warning}", file=sys.stderr)
    print(json.dumps(summary, indent=2))
    return 0 if result.ok else 1
