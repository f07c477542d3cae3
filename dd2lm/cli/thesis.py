"""``dd2lm thesis``: rerun the thesis's tables and figures and set our numbers beside them."""
from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("thesis", help="rerun the thesis's tables and figures, our numbers beside its",
                       description="Run every row (a number of the thesis, ours, the tolerance, the "
                                   "verdict and, where they differ, the cause) in parallel processes. "
                                   "With --out: DIR/report.md (a section per chapter), DIR/rows.json "
                                   "and DIR/figures/*.png. See docs/thesis.md.")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="write report.md, rows.json and figures/ here (default: print only)")
    p.add_argument("--json", action="store_true", help='print {"rows": [...]} as JSON')
    p.add_argument("--only", nargs="+", metavar="ID", default=None, help="run only these rows")
    p.add_argument("--list", action="store_true", help="name the rows, one per line, and exit")
    p.add_argument("--jobs", type=int, default=2, metavar="N", help="processes (default 2)")
    p.add_argument("--stack", default="auto", metavar="auto|none|FILE",
                   help="the ROS 2 stack's summary shown beside the distributed row: auto (the "
                        "latest runs/demo-*/summary.json, else a 1 s lockstep run of "
                        "config/stack/computed_torque.yaml), none, or a summary JSON file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dd2lm_control.thesis import report as R
    from dd2lm_control.thesis import rerun, row_ids
    from dd2lm_control.thesis.distributed import STACK_ROW

    if args.list:
        print("\n".join(row_ids()))
        return 0
    if args.jobs < 1:
        raise ValueError(f"--jobs {args.jobs} must be >= 1")
    out = Path(args.out) if args.out else None
    result = rerun(args.only, args.jobs, out / R.FIGURES if out else None)
    rows = result.rows
    if args.stack != "none" and any(r["id"] == STACK_ROW for r in rows):
        text = stack_figure(args.stack)
        rows = [dict(r, beside=text) if r["id"] == STACK_ROW else r for r in rows]
    if out is not None:
        for path in R.write(out, rows, result.errors, result.wall_s, result.jobs):
            if not args.json:
                print(f"wrote {path}")
    if args.json:
        print(json.dumps({"rows": rows}, indent=1, ensure_ascii=False))
    else:
        for r in rows:
            print(f"{r['id']:<34} {r['verdict']:<10} thesis {R.values(r['thesis'], 4)}  "
                  f"ours {R.values(r['project'], 4)}")
        c = R.counts(rows)["all"]
        print(f"{c['rows']} rows: {c['reproduced']} reproduced, {c['differs']} differ "
              f"({result.wall_s:.0f} s, {result.jobs} process{'es' if result.jobs > 1 else ''})")
    for name, error in result.errors:
        print(f"dd2lm thesis: task {name} failed:\n{error}")
    return 1 if result.errors else 0


def stack_figure(choice: str) -> str:
    """One line on the ROS 2 stack running the observer and computed torque together."""
    if choice == "auto":
        demos = sorted(Path("runs").glob("demo-*/summary.json"))
        path = demos[-1] if demos else None
        summary = json.loads(path.read_text()) if path else _lockstep_summary()
        source = str(path) if path else "a 1 s lockstep run of config/stack/computed_torque.yaml"
    else:
        path = Path(choice)
        summary, source = json.loads(path.read_text()), str(path)
    if summary is None:
        return "the ROS 2 stack could not be run here"
    modes = summary.get("output_modes", {})
    return (f"the ROS 2 stack runs the observer and computed torque together at "
            f"{summary.get('achieved_rate_hz', summary.get('nominal_rate_hz'))} Hz "
            f"({summary.get('mode')}, {summary.get('ticks')} ticks, {modes.get('command', 0)} of them "
            f"applying a command, command age {summary.get('command_age_ms', {}).get('p50')} ms, "
            f"{summary.get('lockstep_steps_per_s', 'n/a')} lockstep steps/s of wall time; from {source})")


def _lockstep_summary():
    """The summary of a 1 s lockstep run of the main configuration, or None."""
    from dd2lm.cli.stack import run_and_summarize
    try:
        args = argparse.Namespace(config="config/stack/computed_torque.yaml", duration=1.0, rate=None,
                                  bag=None, lockstep=True, domain_id=None)
        summary, result = run_and_summarize(args)
    except Exception as exc:  # no ROS here: say so beside the row instead of failing the rerun
        return {"mode": f"not run: {exc}"}
    import shutil
    if result.bag is not None:
        shutil.rmtree(Path(result.bag).parent, ignore_errors=True)
    return summary
