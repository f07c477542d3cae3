"""Which state a voltage was computed from, carried in Float64MultiArray layouts.

``voltage_command`` and ``applied_voltage`` are std_msgs/Float64MultiArray
(two volts, no header). Their single layout dimension (size 2, stride 2) has
a label of ``key=value`` fields separated by ``;``:

- ``voltage_command``: ``state_stamp_ns=<ns>`` — the sampling stamp of the
  joint state the command was computed from;
- ``applied_voltage``: ``tick_ns=<ns>;state_stamp_ns=<ns or none>;mode=<mode>;start_ns=<ns or none>``
  — the tick at which the DAQ output it, the state its command answered,
  why the output holds that value (``dd2lm_hw.failsafe.MODES``), and the
  run's first counted tick (none during the start-up handshake), from which
  a node that joins late times the profile.

A command without a label is still applied (any tool may publish one); its
age is then unknown. Command age = tick_ns − state_stamp_ns.
"""
from __future__ import annotations


def format_label(**fields) -> str:
    return ";".join(f"{k}={'none' if v is None else v}" for k, v in fields.items())


def parse_label(label: str) -> dict[str, str]:
    """``'a=1;b=x'`` → ``{'a': '1', 'b': 'x'}``; malformed parts are ignored."""
    out = {}
    for part in label.split(";"):
        key, sep, value = part.partition("=")
        if sep:
            out[key.strip()] = value.strip()
    return out


def stamp_field(fields: dict[str, str], key: str = "state_stamp_ns") -> int | None:
    """An integer nanosecond field, or None when absent or not an integer."""
    try:
        return int(fields[key])
    except (KeyError, ValueError):
        return None


def ns(sec: int, nanosec: int) -> int:
    return int(sec) * 1_000_000_000 + int(nanosec)
