"""The run summary, computed from the bag alone.

Per tick the hardware node records ``joint_states`` (stamped at sampling) and
``applied_voltage`` (labelled with the tick, the state its command answered,
and the output mode; see :mod:`dd2lm_control.interface`), so:

- achieved rate: ticks over the span of the sampling stamps [Hz] (the
  real-time start-up handshake's samples, mode ``handshake``, and an inactive
  node's, mode ``inactive``, are left out);
- tick jitter: |Δt − T| between consecutive sampling stamps [µs];
- command age: tick − stamp of the state the applied command was computed
  from [ms];
- ticks against the nominal grid, counted as the hardware node counts them
  (:func:`dd2lm_hw.sample_clock.count_ticks`, from the labels' ``due_ns``):
  ``expected_ticks``, every tick the run should have had from its first
  counted tick to its last at the nominal period; ``on_time_ticks``, those
  that ran and applied a command computed from the state of the tick one
  period before; ``skipped_ticks``, expected ticks that never ran;
  ``on_time_fraction`` = on_time_ticks / expected_ticks;
- deadline misses: expected_ticks − on_time_ticks (a skipped tick is a miss, and
  so is the tick after it, whose command answers a state two periods old);
- gaps: consecutive sampling stamps more than 1.5 T apart;
- received span: wall time from the first sample's reception to the last's [s] (the
  bag time; in lockstep the steps per second are ticks over it);
- RMS and max tracking error per joint: measured angle − reference for the same sample [rad];
- the hardware node's counters from its last /diagnostics (rejected commands, saturation,
  its own tick counts ``hw_*``) and, from its ``final`` one, ``recorder_missed_ticks``:
  ticks it ran that the bag lacks. The bag's counts cover the ticks the bag holds; on a
  host that does not hold the rate the real-time nodes take the CPU and the recorder
  (nice 10) falls behind its readers' history, so there the hardware node's count is
  the run's and the bag's a lower bound.
"""
from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from dd2lm_control import interface
from dd2lm_control.bag import TYPESTORE, BagError
from dd2lm_control.interface import NAMESPACE, RECORDED, ns, parse_label, stamp_field, topic_name
from dd2lm_control.tick_counts import tick_records
from dd2lm_hw.sample_clock import count_ticks


#: Output modes of ticks outside the run proper: the real-time start-up handshake and an
#: inactive (lifecycle) hardware node's 0 V ticks.
NOT_RUN = ("handshake", "inactive")
#: a real-time run with fewer of its expected ticks on time than this did not hold its rate
#: (the per-process stack's target at 1 kHz, docs/benchmarks.md)
ON_TIME_WARNING = 0.99


def run_warnings(summary: dict) -> list[str]:
    """What the user should hear of a summary: a real-time run that did not hold its rate
    (by the hardware node's final count when the bag has it, else the bag's), and a bag
    that lacks ticks the hardware node ran."""
    out = []
    missed = summary.get("recorder_missed_ticks")
    own = missed is not None   # the final /diagnostics is in the bag
    expected = summary["hw_expected_ticks"] if own else summary.get("expected_ticks")
    on_time = summary["hw_on_time_ticks"] if own else summary.get("on_time_ticks")
    if summary.get("mode") == "real_time" and expected and on_time / expected < ON_TIME_WARNING:
        skipped = expected - summary["hw_ticks"] if own else summary["skipped_ticks"]
        counter = "the hardware node's count" if own else "the bag's count"
        out.append(f"on time {on_time} of {expected} expected ticks ({on_time / expected:.1%}; "
                   f"{skipped} skipped by the hardware clock; {counter}): this host did not hold "
                   f"{summary['nominal_rate_hz']:g} Hz; a lower --rate, or --lockstep, gives a run "
                   "it can hold")
    if missed:
        out.append(f"the bag lacks {missed} of the {summary['hw_ticks']} ticks the hardware node "
                   "ran: the recorder did not keep up (the bag's expected_ticks, on_time_ticks and "
                   "skipped_ticks count the ticks it holds; hw_* are the run's)")
    return out


def _percentiles(x, scale: float) -> dict:
    if len(x) == 0:
        return {"p50": None, "p99": None, "max": None}
    x = np.asarray(x, float) * scale
    return {"p50": round(float(np.percentile(x, 50)), 3), "p99": round(float(np.percentile(x, 99)), 3),
            "max": round(float(x.max()), 3)}


def read_bag(path: Path, namespace: str = NAMESPACE) -> dict:
    """The messages the summary needs, deserialised, in bag order."""
    if not Path(path).exists():
        raise BagError(f"bag {path} does not exist")
    out: dict[str, list] = {name: [] for name in RECORDED}
    wanted = {topic_name(n, namespace): n for n in out}
    with AnyReader([Path(path)], default_typestore=TYPESTORE) as reader:
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, t, raw in reader.messages(connections=conns):
            out[wanted[conn.topic]].append((t, reader.deserialize(raw, conn.msgtype)))
    return out


def summarize(path: Path, rate_hz: float, namespace: str = NAMESPACE) -> dict:
    """The summary fields of the module docstring for the bag at ``path``."""
    msgs = read_bag(path, namespace)
    period = 1e9 / rate_hz
    ticks, seen, handshake = [], set(), set()
    for _, m in msgs[interface.APPLIED_VOLTAGE]:
        f = parse_label(m.layout.dim[0].label if m.layout.dim else "")
        tick, mode = stamp_field(f, "tick_ns"), f.get("mode", "?")
        if mode in NOT_RUN:
            handshake.add(tick)
        elif mode != "shutdown" and tick not in seen:
            seen.add(tick)
            ticks.append((tick, stamp_field(f), mode, np.array(m.data, float)))
    counted = count_ticks(tick_records(m.layout.dim[0].label for _, m in msgs[interface.APPLIED_VOLTAGE]
                                       if m.layout.dim), int(round(period)))
    states = [s for s in _unique(msgs[interface.JOINT_STATES], _stamp) if _stamp(s[1]) not in handshake]
    if not states:
        raise BagError(f"bag {path}: no joint_states: the stack never ran")
    stamps = np.array([_stamp(m) for _, m in states])
    q = np.array([m.position for _, m in states])
    dt = np.diff(stamps)
    ages = [tick - state for tick, state, mode, _ in ticks
            if mode == "command" and tick is not None and state is not None]

    def slot(stamp):  # references are stamped t_k + T ahead of the sample they are for
        return round((stamp - stamps[0]) / period)

    refs = {slot(ns(m.header.stamp.sec, m.header.stamp.nanosec)): np.array(m.points[0].positions)
            for _, m in msgs[interface.REFERENCE] if m.points}
    pairs = [(q[i], refs[slot(s)]) for i, s in enumerate(stamps) if slot(s) in refs]
    err = np.array([a - b for a, b in pairs]) if pairs else np.zeros((0, 2))
    applied = np.array([t[3] for t in ticks]) if ticks else np.zeros((0, 2))
    span = (stamps[-1] - stamps[0]) * 1e-9
    received = [t for t, _ in states]
    diag = _last_diagnostics(msgs[interface.DIAGNOSTICS])
    final = diag.get("final") == "True"
    return {
        "ticks": int(len(stamps)),
        "sim_time_s": round(span, 6),
        "achieved_rate_hz": round((len(stamps) - 1) / span, 2) if span > 0 else None,
        "tick_jitter_us": _percentiles(np.abs(dt - period), 1e-3),
        "command_age_ms": _percentiles(ages, 1e-6),
        **counted.fields(),
        "deadline_misses": counted.misses,
        "output_modes": dict(Counter(t[2] for t in ticks)),
        "gaps": int(np.sum(dt > 1.5 * period)),
        "received_span_s": round((max(received) - min(received)) * 1e-9, 6),
        "rms_tracking_error_rad": np.sqrt(np.mean(err ** 2, axis=0)).round(6).tolist() if len(err) else None,
        "max_tracking_error_rad": np.abs(err).max(axis=0).round(6).tolist() if len(err) else None,
        "peak_applied_voltage_V": np.abs(applied).max(axis=0).round(3).tolist() if len(applied) else None,
        "rejected_commands": _int(diag.get("rejected_commands")),
        "saturated_ticks": _int(diag.get("saturated_ticks")),
        "hw_ticks": _int(diag.get("ticks")),
        "hw_expected_ticks": _int(diag.get("expected_ticks")),
        "hw_on_time_ticks": _int(diag.get("on_time_ticks")),
        "recorder_missed_ticks": int(diag["ticks"]) - counted.present if final else None,
        "messages": {name: len(v) for name, v in msgs.items()},
        "configs": [json.loads(m.data)["node"] for _, m in msgs[interface.CONFIG]],
    }


def _stamp(msg) -> int:
    return ns(msg.header.stamp.sec, msg.header.stamp.nanosec)


def _unique(items, key):
    """Items with the first occurrence of each key (a lockstep start repeats its first sample)."""
    seen, out = set(), []
    for item in items:
        k = key(item[1])
        if k not in seen:
            seen.add(k)
            out.append(item)
    return out


def _last_diagnostics(items) -> dict:
    for _, arr in reversed(items):
        for status in arr.status:
            if status.name.startswith(interface.HW_NODE):
                return {kv.key: kv.value for kv in status.values}
    return {}


def _int(value):
    return int(value) if value is not None else None
