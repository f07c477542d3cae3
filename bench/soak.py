"""Soak: the full stack at 1 kHz in real time for 10 minutes (``--minutes`` for less).

``python -m bench.soak [--minutes M] [--config F] [--rate HZ]`` starts every
node as ``dd2lm stack`` does (hardware node on the simulated arm, trajectory,
observer, computed-torque controller, recorder), samples each process's
resident memory every few seconds, and prints:

- resident memory per node after warm-up (the first 20 % of the run, at
  least 30 s or half the run) and at the end, and its growth; target < 5 %;
- deadline misses per minute (ticks that did not apply the command for the
  previous tick's state), from the hardware node's /diagnostics in the bag;
- achieved tick rate, bag size and size per minute, number of bag splits.

Not part of the test suite (it takes the whole run).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from dd2lm_control import interface

TARGET_GROWTH = 0.05  # fraction of the warmed-up resident memory
ROOT = Path(__file__).resolve().parent.parent


def rss_bytes(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def hw_diagnostics(bag: Path) -> list[tuple[int, dict]]:
    """(bag time ns, values) of the hardware node's /diagnostics, read from the bag."""
    from rosbags.highlevel import AnyReader

    from dd2lm_control.bag import TYPESTORE
    out = []
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        conns = [c for c in reader.connections if c.topic == interface.DIAGNOSTICS]
        for conn, t, raw in reader.messages(connections=conns):
            for s in reader.deserialize(raw, conn.msgtype).status:
                if s.name.startswith(interface.HW_NODE):
                    out.append((t, {kv.key: kv.value for kv in s.values}))
    return out


def misses_per_minute(diag: list[tuple[int, dict]]) -> list[int]:
    """Deadline misses in each whole minute of the run (cumulative counters differenced)."""
    if not diag:
        return []
    t0 = diag[0][0]
    per: dict[int, int] = {}
    prev = 0
    for t, v in diag:
        total = int(v["deadline_misses"])
        minute = int((t - t0) // 60_000_000_000)
        per[minute] = per.get(minute, 0) + total - prev
        prev = total
    return [per.get(m, 0) for m in range(max(per) + 1)]


def soak(minutes: float, config: Path, rate: float, out_dir: Path) -> dict:
    from dd2lm.stack.launcher import Stack, make_plan

    duration = minutes * 60.0
    plan = make_plan(config, duration, rate, out_dir / "bag")
    stack = Stack(plan)
    samples: list[tuple[float, dict]] = []
    warm = max(min(0.2 * duration, duration / 2), min(30.0, duration / 2))
    try:
        stack.start()
        if not stack.wait_ready():
            raise SystemExit("soak: the stack did not start: " + "; ".join(stack.failures))
        t0 = time.monotonic()
        hw = stack.procs[interface.HW_NODE]
        while hw.poll() is None and time.monotonic() - t0 < duration + 60:
            samples.append((time.monotonic() - t0,
                            {n: rss_bytes(p.pid) for n, p in stack.procs.items()}))
            time.sleep(2.0)
            stack.dead()
    finally:
        stack.stop()
    failures = list(stack.failures)
    after_warm = next((s for t, s in samples if t >= warm), samples[0][1])
    end = samples[-1][1]
    memory = {}
    for name in stack.procs:
        a, b = after_warm.get(name), end.get(name)
        if a and b:
            memory[name] = {"warm_MiB": round(a / 2**20, 1), "end_MiB": round(b / 2**20, 1),
                            "growth_pct": round(100.0 * (b - a) / a, 2)}
    diag = hw_diagnostics(stack.bag)
    last = diag[-1][1] if diag else {}
    ticks = int(last.get("ticks", 0))
    per_min = misses_per_minute(diag)
    if len(per_min) > 1 and duration % 60 > 1e-6:
        per_min = per_min[:int(duration // 60)]  # whole minutes only
    bag_bytes = sum(f.stat().st_size for f in stack.bag.glob("*.mcap"))
    return {
        "minutes": minutes, "rate_hz": rate, "config": str(config), "failures": failures,
        "memory": memory,
        "max_growth_pct": max((m["growth_pct"] for m in memory.values()), default=None),
        "ticks": ticks, "achieved_rate_hz": round(ticks / duration, 1),
        "deadline_misses": int(last.get("deadline_misses", 0)),
        "deadline_misses_per_minute": per_min,
        "timeout_ticks": int(last.get("timeout_ticks", 0)),
        "rejected_commands": int(last.get("rejected_commands", 0)),
        "bag_MiB": round(bag_bytes / 2**20, 1),
        "bag_MiB_per_minute": round(bag_bytes / 2**20 / minutes, 1),
        "bag_splits": len(list(stack.bag.glob("*.mcap"))),
    }


def main(argv: list[str] | None = None) -> None:
    import tempfile

    parser = argparse.ArgumentParser(prog="python -m bench.soak", description=__doc__.split("\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--rate", type=float, default=1000.0)
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "stack" / "computed_torque.yaml")
    parser.add_argument("--keep", type=Path, default=None, help="write the run (bag, logs) here")
    args = parser.parse_args(argv)
    if not args.minutes > 0:
        parser.error("--minutes must be > 0")
    out = args.keep or Path(tempfile.mkdtemp(prefix="dd2lm-soak-"))
    result = soak(args.minutes, args.config, args.rate, out)
    print(json.dumps(result, indent=1))
    growth = result["max_growth_pct"]
    if growth is not None:
        print(f"resident memory growth: max {growth:.2f} % over the nodes, target < "
              f"{100 * TARGET_GROWTH:g} % (ratio {growth / (100 * TARGET_GROWTH):.2f})")
    per = result["deadline_misses_per_minute"]
    if per:
        print(f"deadline misses per minute: mean {sum(per) / len(per):.0f} of "
              f"{60 * args.rate:.0f} ticks ({100 * sum(per) / len(per) / (60 * args.rate):.2f} %)")
    print(f"bag: {result['bag_MiB']} MiB ({result['bag_MiB_per_minute']} MiB/min, "
          f"{result['bag_splits']} splits) in {out}")
    if not args.keep:
        import shutil
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
