"""Soak: the full stack, every tick commanded, for 10 minutes (``--minutes`` for a shorter smoke run).

``python -m bench.soak [--minutes M] [--config F] [--rate HZ] [--real-time] [--keep DIR]``
starts every node as ``dd2lm stack`` does (hardware node on the simulated arm,
trajectory, observer, computed-torque controller, recorder) and runs it for M
minutes of wall time. By default in lockstep: the arm steps only once the
command for the last state has come, so every tick runs the whole loop
(sample, estimate, reference, command, output, record) whatever else the host
is doing; ``--real-time`` soaks against the wall clock at ``--rate`` instead,
where a host that cannot hold the rate turns ticks into timeouts (0 V), and the
report says how many. Each process's resident memory is sampled every 2 s. Prints:

- resident memory per node after warm-up (20 % of the run, at least 30 s or
  half the run) and at the end, and its growth; target < 5 %;
- the workload: ticks, the share of ticks that applied a command (lockstep:
  all but the first), timeouts, ticks per second;
- bag integrity, read back from the bag message by message: every split
  readable, one ``joint_states`` per tick with no stamp missing between the
  first and the last, one labelled ``applied_voltage`` per tick, a
  ``voltage_command`` for every state, the counts against the hardware node's
  own (its last /diagnostics); bag size, per minute, splits.

Not part of the test suite nor of ``make bench`` (it takes the whole run).
"""
from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from pathlib import Path

from dd2lm_control import interface

TARGET_GROWTH = 0.05  # fraction of the warmed-up resident memory
ROOT = Path(__file__).resolve().parent.parent
SAMPLE_S = 2.0        # [s] between resident-memory samples


def rss_bytes(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def bag_integrity(bag: Path, rate_hz: float) -> dict:
    """Read the bag back once, message by message (only stamps kept), and check it is the run's
    whole record."""
    from rosbags.highlevel import AnyReader

    from dd2lm_control.bag import TYPESTORE
    from dd2lm_control.interface import ns, parse_label, stamp_field, topic_name

    period = round(1e9 / rate_hz)
    states, applied, commands = set(), Counter(), set()
    counts: Counter = Counter()
    ticks, hw_diag = set(), {}
    first = last = None
    names = {topic_name(n): n for n in interface.RECORDED}
    unreadable = None
    splits = sorted(bag.glob("*.mcap"))
    try:
        with AnyReader([bag], default_typestore=TYPESTORE) as reader:   # every split, every message
            for conn, _, raw in reader.messages():
                name = names.get(conn.topic, conn.topic)
                counts[name] += 1
                msg = reader.deserialize(raw, conn.msgtype)
                if name == interface.JOINT_STATES:
                    stamp = ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
                    states.add(stamp)
                    first = stamp if first is None else min(first, stamp)
                    last = stamp if last is None else max(last, stamp)
                elif name == interface.APPLIED_VOLTAGE:
                    label = parse_label(msg.layout.dim[0].label if msg.layout.dim else "")
                    mode, tick = label.get("mode", "unlabelled"), stamp_field(label, "tick_ns")
                    if mode not in ("handshake", "shutdown") and tick not in ticks:
                        ticks.add(tick)
                        applied[mode] += 1
                elif name == interface.VOLTAGE_COMMAND:
                    label = parse_label(msg.layout.dim[0].label if msg.layout.dim else "")
                    commands.add(stamp_field(label))
                elif name == interface.DIAGNOSTICS:
                    for status in msg.status:
                        if status.name.startswith(interface.HW_NODE):
                            hw_diag = {kv.key: kv.value for kv in status.values}
    except Exception as exc:  # rosbags raises several types for an unreadable bag
        unreadable = f"{type(exc).__name__}: {exc}"
    expected = (last - first) // period + 1 if first is not None else 0
    run_states = {s for s in states if s in ticks}
    n_ticks = len(ticks)
    commanded = applied.get("command", 0)
    return {
        "splits": len(splits), "unreadable": unreadable,
        "messages": dict(counts),
        "ticks": n_ticks, "expected_ticks": int(expected), "missing_states": int(expected - len(states)),
        "hw_ticks": int(hw_diag["ticks"]) if "ticks" in hw_diag else None,
        "output_modes": dict(applied),
        "commanded_fraction": round(commanded / max(n_ticks - 1, 1), 6),
        "states_without_command": len(run_states - commands - {max(run_states, default=None)}),
        "bag_MiB": round(sum(f.stat().st_size for f in splits) / 2**20, 1),
    }


def soak(minutes: float, config: Path, rate: float | None, out_dir: Path, lockstep: bool) -> dict:
    from dd2lm.stack.launcher import Stack, make_plan

    wall = minutes * 60.0
    # lockstep: sim time runs slower than the wall clock, so the run is stopped on the wall clock
    plan = make_plan(config, wall * (100.0 if lockstep else 1.0), rate, out_dir / "bag", lockstep)
    stack = Stack(plan)
    samples: list[tuple[float, dict]] = []
    warm = max(min(0.2 * wall, wall / 2), min(30.0, wall / 2))
    try:
        stack.start()
        if not stack.wait_ready():
            raise SystemExit("soak: the stack did not start: " + "; ".join(stack.failures))
        t0 = time.monotonic()
        hw = stack.procs[interface.HW_NODE]
        while hw.poll() is None and time.monotonic() - t0 < wall:
            samples.append((time.monotonic() - t0, {n: rss_bytes(p.pid) for n, p in stack.procs.items()}))
            time.sleep(SAMPLE_S)
            stack.dead()
        ran = time.monotonic() - t0
    finally:
        stack.stop()
    after_warm = next((s for t, s in samples if t >= warm), samples[0][1])
    end = samples[-1][1]
    memory = {}
    for name in stack.procs:
        a, b = after_warm.get(name), end.get(name)
        if a and b:
            memory[name] = {"warm_MiB": round(a / 2**20, 1), "end_MiB": round(b / 2**20, 1),
                            "growth_pct": round(100.0 * (b - a) / a, 2)}
    integrity = bag_integrity(stack.bag, plan.rate_hz)
    return {
        "minutes": minutes, "wall_s": round(ran, 1), "mode": "lockstep" if lockstep else "real time",
        "rate_hz": plan.rate_hz, "config": str(config), "failures": list(stack.failures),
        "memory": memory, "max_growth_pct": max((m["growth_pct"] for m in memory.values()), default=None),
        "ticks_per_s": round(integrity["ticks"] / ran, 1), "bag": integrity,
        "bag_MiB_per_minute": round(integrity["bag_MiB"] / minutes, 1),
    }


def main(argv: list[str] | None = None) -> None:
    import tempfile

    parser = argparse.ArgumentParser(prog="python -m bench.soak", description=__doc__.split("\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="wall minutes (default: 10; 0.5 for a smoke run)")
    parser.add_argument("--rate", type=float, default=None, help="sample rate [Hz] (default: the file's)")
    parser.add_argument("--config", type=Path, default=ROOT / "config" / "stack" / "computed_torque.yaml")
    parser.add_argument("--real-time", action="store_true", help="against the wall clock instead of in lockstep")
    parser.add_argument("--keep", type=Path, default=None, help="write the run (bag, logs) here")
    args = parser.parse_args(argv)
    if not args.minutes > 0:
        parser.error(f"--minutes {args.minutes} is out of range: must be > 0")
    out = args.keep or Path(tempfile.mkdtemp(prefix="dd2lm-soak-"))
    result = soak(args.minutes, args.config, args.rate, out, not args.real_time)
    print(json.dumps(result, indent=1))
    growth = result["max_growth_pct"]
    if growth is not None:
        print(f"resident memory growth: max {growth:.2f} % over the nodes, target < "
              f"{100 * TARGET_GROWTH:g} % (ratio {growth / (100 * TARGET_GROWTH):.2f})")
    b = result["bag"]
    print(f"workload: {b['ticks']} ticks in {result['wall_s']:g} s ({result['ticks_per_s']:g}/s, {result['mode']}), "
          f"{100 * b['commanded_fraction']:.2f} % of ticks after the first applied a command, modes {b['output_modes']}")
    intact = b["unreadable"] is None and b["missing_states"] == 0 and b["states_without_command"] == 0
    print(f"bag: {'intact' if intact else 'NOT intact'}: {b['splits']} splits, "
          f"{'all read back' if b['unreadable'] is None else 'unreadable: ' + b['unreadable']}, "
          f"{b['missing_states']} states missing of {b['expected_ticks']}, {b['states_without_command']} "
          f"without a command, {b['ticks']} ticks (the hardware node's last /diagnostics: {b['hw_ticks']}); "
          f"{b['bag_MiB']} MiB ({result['bag_MiB_per_minute']} MiB/min) in {out}")
    if not args.keep:
        import shutil
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
