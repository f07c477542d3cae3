"""A stack bag's ticks against the nominal grid: expected, on time, skipped (no ROS).

The hardware node labels each ``applied_voltage`` with its tick, the state
its command answered, the output mode and when the tick was due
(:mod:`dd2lm_control.interface`); :func:`tick_records` reads those labels and
:func:`dd2lm_hw.sample_clock.count_ticks` counts them as the node itself
does for /diagnostics. :func:`bag_tick_count` does both for a bag (the
nominal rate from the hardware node's recorded ``rate_hz``), and
:func:`tick_lines` is the run report's paragraph on them.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Iterable

from dd2lm_control import interface
from dd2lm_control.interface import parse_label, stamp_field, topic_name
from dd2lm_hw.sample_clock import TickCount, TickRecord, count_ticks


def tick_records(labels: Iterable[str]) -> list[TickRecord]:
    """The ticks of ``applied_voltage`` labels: the first copy of each tick, in tick order,
    handshake ticks included, shutdown entries and unlabelled messages left out."""
    records: dict[int, TickRecord] = {}
    for label in labels:
        f = parse_label(label)
        tick, mode = stamp_field(f, "tick_ns"), f.get("mode", "?")
        if tick is None or mode == "shutdown":
            continue
        due = stamp_field(f, "due_ns")
        records.setdefault(tick, TickRecord(tick, tick if due is None else due, stamp_field(f), mode))
    return [records[k] for k in sorted(records)]


def bag_tick_count(path: str | Path) -> TickCount | None:
    """The ticks of the stack bag at ``path`` counted at the hardware node's recorded
    ``rate_hz``; None for a bag without labelled ticks or without that rate (an offline run)."""
    from rosbags.highlevel import AnyReader

    from dd2lm_control.bag import TYPESTORE

    labels, rate = [], None
    wanted = {topic_name(interface.APPLIED_VOLTAGE), topic_name(interface.CONFIG)}
    with AnyReader([Path(path)], default_typestore=TYPESTORE) as reader:
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == topic_name(interface.CONFIG):
                rate = rate or _hw_rate(msg.data)
            elif msg.layout.dim:
                labels.append(msg.layout.dim[0].label)
    records = tick_records(labels)
    if not records or rate is None:
        return None
    return count_ticks(records, int(round(1e9 / rate)))


def _hw_rate(text: str) -> float | None:
    """The hardware node's ``rate_hz`` from one ``config`` record, else None."""
    try:
        record = json.loads(text)
        if record.get("node") == f"{interface.NAMESPACE}/{interface.HW_NODE}":
            return float(record["parameters"]["rate_hz"])
    except (ValueError, TypeError, KeyError, AttributeError):
        pass
    return None


def tick_lines(count: TickCount | None) -> list[str]:
    """The run report's paragraph on the sample clock's ticks (none for an offline run)."""
    if count is None:
        return []
    fraction = count.fraction
    share = f"{fraction:.2%}" if fraction is not None else "none"
    return [f"Sample clock: {count.expected} ticks expected at {1e9 / count.period_ns:g} Hz from the "
            f"first counted tick to the last, {count.present} ran, {count.skipped} skipped; "
            f"{count.on_time} on time (applying the command for the previous tick's state): "
            f"on-time fraction {share} of the expected ticks.", ""]
