"""How much of each CPU this machine really gives: a busy loop per CPU that times its own gaps.

    python -m bench.cpu_stalls [--seconds 2]

One process per CPU, pinned to it, reads the monotonic clock in a tight
loop; any step longer than ``GAP`` is time the CPU ran something else — on
an otherwise idle virtual machine, the host (steal). The time per loop (``loop_ns``) measures how fast the CPU runs
Python just then: on a shared host it varies by a factor of two within an
hour, and every figure of ``bench.stack_rate`` with it. The probe runs at
normal priority: at SCHED_FIFO the kernel's real-time throttling
(``sched_rt_runtime_us``, 95 % by default) would stop it for 50 ms a second
and read as stalls. Printed per CPU: the share of the time lost in gaps, their count,
the longest, and the time per loop. A 1 kHz loop cannot meet every deadline on a CPU that
stalls for several milliseconds, whatever the software does, so
``bench.stack_rate`` prints these figures before its runs.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time

GAP = 50_000  # ns: a longer step between two clock reads is a stall


def _probe(cpu: int, seconds: float, out) -> None:
    os.sched_setaffinity(0, {cpu})
    lost, count, longest, loops = 0, 0, 0, 0
    t = time.monotonic_ns()
    end = t + int(seconds * 1e9)
    while t < end:
        now = time.monotonic_ns()
        step = now - t
        loops += 1
        if step > GAP:
            lost += step
            count += 1
            longest = max(longest, step)
        t = now
    out.put({"cpu": cpu, "lost_percent": round(100 * lost / (seconds * 1e9), 2),
             "stalls": count, "longest_ms": round(longest * 1e-6, 2),
             "loop_ns": round((seconds * 1e9 - lost) / loops, 1)})


def measure(seconds: float = 2.0) -> list[dict]:
    """Per CPU of this process's affinity: lost_percent, stalls (> GAP), longest_ms and
    loop_ns (time per loop outside the stalls)."""
    queue = mp.Queue()
    cpus = sorted(os.sched_getaffinity(0))
    procs = [mp.Process(target=_probe, args=(cpu, seconds, queue)) for cpu in cpus]
    for p in procs:
        p.start()
    results = [queue.get(timeout=seconds + 30) for _ in procs]
    for p in procs:
        p.join()
    return sorted(results, key=lambda r: r["cpu"])


def summary_line(results: list[dict]) -> str:
    return "CPU stalls (busy loop per CPU): " + "; ".join(
        f"cpu{r['cpu']} lost {r['lost_percent']} % in {r['stalls']} stalls > "
        f"{GAP // 1000} µs, longest {r['longest_ms']} ms, {r['loop_ns']} ns a loop"
        for r in results)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0, help="probe length [s]")
    args = ap.parse_args(argv)
    results = measure(args.seconds)
    print(summary_line(results))
    print(json.dumps(results))


if __name__ == "__main__":
    main()
