"""The full ROS 2 stack in real time at 250, 500 and 1000 Hz, and in lockstep.

    python -m bench.stack_rate [--seconds 30] [--rates 250,500,1000] [--lockstep-seconds 5]

Each run is `dd2lm stack` on config/stack/computed_torque.yaml (simulated
arm + observer + computed torque with the bond-graph model + trajectory +
recorder, one process each). Printed per rate: achieved rate, tick jitter
and command age (p50/p99), the ticks the run should have had (expected:
first to last tick at the nominal period), those that ran, skipped and on
time (applying a command computed from the previous tick's state), the
on-time fraction = on time / expected (target ≥ 0.99 at 1 kHz; a skipped
tick is a miss), ticks the recorder missed (target 0) and CPU per process
[% of one core]; then lockstep steps
per wall second (target ≥ 1000). Ratios ≥ 1 meet a target. The machine's
load average and its CPU stalls (:mod:`bench.cpu_stalls`) are printed
first: real-time figures on a shared machine are pessimistic.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
from pathlib import Path

from dd2lm_sim.params import DEFAULT_PARAMS_FILE

CONFIG = DEFAULT_PARAMS_FILE.parent / "stack" / "computed_torque.yaml"
ON_TIME_TARGET = 0.99
LOCKSTEP_TARGET = 1000.0


def one_run(seconds: float, rate: float | None, lockstep: bool) -> dict:
    from dd2lm.cli.stack import run_and_summarize

    tmp = Path(tempfile.mkdtemp(prefix="dd2lm-bench-"))
    try:
        args = argparse.Namespace(config=str(CONFIG), duration=seconds, rate=rate,
                                  bag=str(tmp / "bag"), lockstep=lockstep, domain_id=None)
        summary, _ = run_and_summarize(args)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return summary


def row(s: dict) -> dict:
    recorded = s.get("ticks") or 0
    return {
        "rate_hz": s["nominal_rate_hz"], "achieved_hz": s.get("achieved_rate_hz"),
        "jitter_us_p50_p99": [s["tick_jitter_us"]["p50"], s["tick_jitter_us"]["p99"]],
        "command_age_ms_p50_p99": [s["command_age_ms"]["p50"], s["command_age_ms"]["p99"]],
        "expected_ticks": s.get("expected_ticks"), "ticks": recorded,
        "skipped_ticks": s.get("skipped_ticks"), "on_time_ticks": s.get("on_time_ticks"),
        "on_time_fraction": s.get("on_time_fraction"),
        "output_modes": s.get("output_modes"),
        "recorder_missed_ticks": (s.get("hw_ticks") or 0) - recorded,
        "gaps": s.get("gaps"),
        "cpu_percent": s.get("cpu_percent"), "failures": s.get("failures"),
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="real-time run length [s]")
    ap.add_argument("--rates", default="250,500,1000", help="comma-separated rates [Hz]")
    ap.add_argument("--lockstep-seconds", type=float, default=5.0, help="lockstep sim time [s]")
    args = ap.parse_args(argv)
    from .cpu_stalls import measure, summary_line

    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"on {os.cpu_count()} cores (real-time figures are pessimistic on a shared machine)")
    print(summary_line(measure(2.0)))
    results = {}
    for rate in (float(r) for r in args.rates.split(",")):
        r = row(one_run(args.seconds, rate, lockstep=False))
        results[rate] = r
        print(json.dumps(r), flush=True)
    if 1000.0 in results and results[1000.0]["on_time_fraction"] is not None:
        f = results[1000.0]["on_time_fraction"]
        print(f"1 kHz: {f:.4f} of the expected ticks apply the previous tick's command "
              f"({results[1000.0]['on_time_ticks']} of {results[1000.0]['expected_ticks']}, "
              f"{results[1000.0]['skipped_ticks']} skipped); ratio to the "
              f"{ON_TIME_TARGET} target: {f / ON_TIME_TARGET:.3f}; recorder missed "
              f"{results[1000.0]['recorder_missed_ticks']} ticks (target 0)")
    s = one_run(args.lockstep_seconds, 1000.0, lockstep=True)
    steps = s.get("lockstep_steps_per_s") or 0.0
    print(f"lockstep: {steps:.0f} steps/s ({s.get('ticks')} steps in "
          f"{s.get('received_span_s')} s from the first sample to the last); "
          f"ratio to the {LOCKSTEP_TARGET:.0f} steps/s target: {steps / LOCKSTEP_TARGET:.3f}; "
          f"CPU {s.get('cpu_percent')}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
