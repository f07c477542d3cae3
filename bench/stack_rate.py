"""The full ROS 2 stack in real time at 250, 500 and 1000 Hz, and in lockstep: per process and composed.

    python -m bench.stack_rate [--seconds 30] [--rates 250,500,1000] [--lockstep-seconds 5]
                               [--compose both|on|off] [--pairs 1]

Each run is `dd2lm stack` on config/stack/computed_torque.yaml (simulated
arm + observer + computed torque with the bond-graph model + trajectory +
recorder), one process per node (``per_process``) or with the trajectory,
observer and controller composed in one process (``composed``, `dd2lm stack
--compose`). With ``--compose both`` (the default) every rate and lockstep
run ``--pairs`` alternated pairs, the order swapped from pair to pair, so
both see the same phases of a shared host. Printed per run: achieved rate,
tick jitter and command age (p50/p99), the ticks the run should have had
(expected: first to last tick at the nominal period), those that ran,
skipped and on time (applying a command computed from the previous tick's
state), the on-time fraction = on time / expected (a skipped tick is a
miss), ticks the recorder missed (target 0) and CPU per process [% of one
core]; then per mode the median and range over its runs, with ratios to the
targets (ratios >= 1 meet them): per process >= 0.99 on time at 1 kHz and
>= 1000 lockstep steps/s; composed >= 0.995 on time at 1 kHz, command age
p99 <= 1.2 periods, >= 1500 lockstep steps/s. The machine's load average and
its CPU stalls (:mod:`bench.cpu_stalls`) are printed first and last:
real-time figures on a shared machine are pessimistic.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import tempfile
from pathlib import Path

from dd2lm_sim.params import DEFAULT_PARAMS_FILE

CONFIG = DEFAULT_PARAMS_FILE.parent / "stack" / "computed_torque.yaml"
#: mode -> (1 kHz on-time fraction >=, 1 kHz command age p99 <= [periods] or None, lockstep steps/s >=)
TARGETS = {"per_process": (0.99, None, 1000.0), "composed": (0.995, 1.2, 1500.0)}
MODES = {"on": ("composed",), "off": ("per_process",), "both": ("per_process", "composed")}


def one_run(seconds: float, rate: float | None, lockstep: bool, compose: bool = False) -> dict:
    from dd2lm.cli.stack import run_and_summarize

    tmp = Path(tempfile.mkdtemp(prefix="dd2lm-bench-"))
    try:
        args = argparse.Namespace(config=str(CONFIG), duration=seconds, rate=rate,
                                  bag=str(tmp / "bag"), lockstep=lockstep, domain_id=None,
                                  compose=compose)
        summary, _ = run_and_summarize(args)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return summary


def row(s: dict, mode: str) -> dict:
    recorded = s.get("ticks") or 0
    return {
        "mode": mode, "rate_hz": s["nominal_rate_hz"], "achieved_hz": s.get("achieved_rate_hz"),
        "jitter_us_p50_p99": [(s.get("tick_jitter_us") or {}).get(q) for q in ("p50", "p99")],
        "command_age_ms_p50_p99": [(s.get("command_age_ms") or {}).get(q) for q in ("p50", "p99")],
        "expected_ticks": s.get("expected_ticks"), "ticks": recorded,
        "skipped_ticks": s.get("skipped_ticks"), "on_time_ticks": s.get("on_time_ticks"),
        "on_time_fraction": s.get("on_time_fraction"),
        "output_modes": s.get("output_modes"),
        "recorder_missed_ticks": s.get("recorder_missed_ticks"),
        "gaps": s.get("gaps"),
        "cpu_percent": s.get("cpu_percent"), "failures": s.get("failures"),
        "lockstep_steps_per_s": s.get("lockstep_steps_per_s"),
        "received_span_s": s.get("received_span_s"),
    }


def spread(values) -> str:
    """'median (min-max, n)' of the numbers among ``values`` ('-' if none)."""
    v = [x for x in values if x is not None]
    if not v:
        return "-"
    return f"{statistics.median(v):.4g} ({min(v):.4g}-{max(v):.4g}, n={len(v)})"


def pairs(modes: tuple[str, ...], n: int) -> list[str]:
    """``n`` rounds of ``modes``, the order reversed every other round (A B, B A, A B, ...)."""
    out = []
    for i in range(n):
        out += list(modes if i % 2 == 0 else reversed(modes))
    return out


def report_rate(rate: float, rows: list[dict]) -> None:
    """Median and range per mode at one rate, with the 1 kHz ratios to the targets."""
    for mode in dict.fromkeys(r["mode"] for r in rows):
        mine = [r for r in rows if r["mode"] == mode]
        on_time = [r["on_time_fraction"] for r in mine]
        age = [r["command_age_ms_p50_p99"][1] * rate / 1000.0 for r in mine
               if r["command_age_ms_p50_p99"][1] is not None]
        line = (f"{rate:g} Hz {mode}: on time {spread(on_time)}, command age p99 {spread(age)} periods, "
                f"skipped {spread([r['skipped_ticks'] for r in mine])}, "
                f"recorder missed {spread([r['recorder_missed_ticks'] for r in mine])}")
        if rate == 1000.0:
            f_target, age_target, _ = TARGETS[mode]
            f = statistics.median([x for x in on_time if x is not None] or [0.0])
            line += f"; on-time ratio to {f_target}: {f / f_target:.3f}"
            if age_target is not None and age:
                line += f", age ratio {age_target} / p99: {age_target / statistics.median(age):.3f}"
        print(line, flush=True)


def report_lockstep(rows: list[dict]) -> None:
    for mode in dict.fromkeys(r["mode"] for r in rows):
        steps = [r["lockstep_steps_per_s"] for r in rows if r["mode"] == mode]
        target = TARGETS[mode][2]
        med = statistics.median([x or 0.0 for x in steps])
        print(f"lockstep {mode}: {spread(steps)} steps/s; ratio to the {target:.0f} steps/s target: "
              f"{med / target:.3f}", flush=True)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="real-time run length [s]")
    ap.add_argument("--rates", default="250,500,1000", help="comma-separated rates [Hz]; '' for none")
    ap.add_argument("--lockstep-seconds", type=float, default=5.0, help="lockstep sim time [s]; 0 skips")
    ap.add_argument("--compose", choices=sorted(MODES), default="both",
                    help="composed, per process, or both side by side (default)")
    ap.add_argument("--pairs", type=int, default=1, help="alternated rounds of the modes per rate")
    args = ap.parse_args(argv)
    from .cpu_stalls import measure, summary_line

    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"on {os.cpu_count()} cores (real-time figures are pessimistic on a shared machine)")
    print(summary_line(measure(2.0)))
    order = pairs(MODES[args.compose], max(args.pairs, 1))
    rates = [float(r) for r in args.rates.split(",") if r.strip()]
    for rate in rates:
        rows = []
        for mode in order:
            r = row(one_run(args.seconds, rate, lockstep=False, compose=mode == "composed"), mode)
            rows.append(r)
            print(json.dumps(r), flush=True)
        report_rate(rate, rows)
    if args.lockstep_seconds > 0:
        rows = []
        for mode in order:
            r = row(one_run(args.lockstep_seconds, 1000.0, lockstep=True, compose=mode == "composed"), mode)
            rows.append(r)
            print(json.dumps(r), flush=True)
        report_lockstep(rows)
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(summary_line(measure(2.0)))


if __name__ == "__main__":
    main()
