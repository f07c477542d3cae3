"""Where a tick's time goes: the stack with per-stage timestamps, per process or composed.

    python -m bench.stage_trace [--seconds 10] [--rate 1000] [--compose] [--lockstep] [--keep DIR]

Runs `dd2lm stack` on config/stack/computed_torque.yaml with
``DD2LM_TRACE_DIR`` set (:mod:`dd2lm.ros.trace`): the hardware node marks
when each tick was due, its state and applied voltage published and each
command received (DDS's reception time); the controller when it woke for a
state and when its command was ready to publish (the publish is in the hop back); the observer when it woke for a tick's
volts and published its estimate. Printed per stage (µs, p50 / p90 / p99 /
max over the ticks): the tick's lateness (published − due), the state's hop
to the controller, the controller's work, the command's hop back, the
slack left before the next tick was due (negative: the command came late),
the observer's hop and work, and how late the estimate was for the
controller's next state; then, over the ticks whose command came late, the
median of each stage and which stage exceeded its own median most.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np


def stages(trace: dict, period_ns: int) -> dict[str, np.ndarray]:
    """Per-tick stage durations [ns] (NaN where a mark is missing), ticks by stamp."""
    hw = trace.get("dd2lm_hw", {})
    ctl = trace.get("dd2lm_controller", {})
    obs = trace.get("dd2lm_observer", {})
    due = hw.get("due", {})
    stamps = sorted(due)

    def get(d: dict, name: str, keys) -> np.ndarray:
        table = d.get(name, {})
        return np.array([table.get(k, np.nan) for k in keys], float)

    d = get(hw, "due", stamps)
    state_out = get(hw, "state_out", stamps)
    applied_out = get(hw, "applied_out", stamps)
    wake = get(ctl, "ctl_wake", stamps)
    out = get(ctl, "ctl_out", stamps)
    rx = get(hw, "cmd_rx", stamps)
    o_wake = get(obs, "obs_wake", stamps)
    o_out = get(obs, "obs_out", stamps)
    # the estimate for the state at stamp s comes from the observer's step at the tick before
    prev = [k - period_ns for k in stamps]
    est_ready = get(obs, "obs_out", prev)
    return {
        "tick lateness (state published - due)": state_out - d,
        "hop hw -> controller (woke - state published)": wake - state_out,
        "controller work (command ready - woke)": out - wake,
        "hop controller -> hw (received - ready)": rx - out,
        "slack (next due - command received)": d + period_ns - rx,
        "hop hw -> observer (woke - volts published)": o_wake - applied_out,
        "observer work (published - woke)": o_out - o_wake,
        "estimate after the controller woke (ready - woke)": est_ready - wake,
        "end to end (command received - due)": rx - d,
    }


def table(durations: dict[str, np.ndarray]) -> list[str]:
    lines = [f"{'stage':52s} {'p50':>8s} {'p90':>8s} {'p99':>8s} {'max':>9s}  [µs], n"]
    for name, v in durations.items():
        v = v[np.isfinite(v)] / 1e3
        if v.size == 0:
            continue
        p50, p90, p99 = np.percentile(v, [50, 90, 99])
        lines.append(f"{name:52s} {p50:8.1f} {p90:8.1f} {p99:8.1f} {v.max():9.1f}  {v.size}")
    return lines


def late_ticks(durations: dict[str, np.ndarray]) -> list[str]:
    """The ticks whose command came after the next tick was due: each stage's median there,
    and how often each stage was the one furthest above its own overall median."""
    slack = durations["slack (next due - command received)"]
    late = np.isfinite(slack) & (slack < 0)
    keys = ["tick lateness (state published - due)", "hop hw -> controller (woke - state published)",
            "controller work (command ready - woke)", "hop controller -> hw (received - ready)"]
    if not late.any():
        return [f"late commands: 0 of {np.isfinite(slack).sum()} ticks"]
    excess = np.vstack([durations[k] - np.nanmedian(durations[k]) for k in keys])[:, late]
    worst = np.nanargmax(np.nan_to_num(excess, nan=-np.inf), axis=0)
    lines = [f"late commands: {late.sum()} of {np.isfinite(slack).sum()} ticks"]
    for i, k in enumerate(keys):
        lines.append(f"  {k:50s} median {np.nanmedian(durations[k][late]) / 1e3:8.1f} µs at late ticks; "
                     f"the largest excess in {np.sum(worst == i)} of them")
    return lines


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--compose", action="store_true")
    ap.add_argument("--lockstep", action="store_true")
    ap.add_argument("--keep", default=None, help="keep the trace files here")
    args = ap.parse_args(argv)
    from dd2lm.ros import trace

    from .stack_rate import one_run, row

    directory = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="dd2lm-trace-"))
    os.environ[trace.ENV] = str(directory)
    try:
        s = one_run(args.seconds, args.rate, args.lockstep, compose=args.compose)
        mode = "composed" if args.compose else "per_process"
        print(json.dumps(row(s, mode)))
        durations = stages(trace.load(directory), int(round(1e9 / args.rate)))
        if args.lockstep:  # its ticks are due in sim time: only the hops and the work compare
            durations = {k: v for k, v in durations.items() if "due" not in k}
        print("\n".join(table(durations)))
        if not args.lockstep:
            print("\n".join(late_ticks(durations)))
    finally:
        os.environ.pop(trace.ENV, None)
        if not args.keep:
            shutil.rmtree(directory, ignore_errors=True)


if __name__ == "__main__":
    main()
