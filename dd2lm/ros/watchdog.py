"""Input watchdogs: a node says on /diagnostics when the streams it consumes have gone quiet.

:class:`InputWatch` (no ROS) keeps the arrival time of each input stream and
calls one *stale* when nothing arrived for ``timeout`` seconds (or never
since the node started). :func:`attach` gives a stack node a watch and a
``/diagnostics`` status ``<node>: inputs``: level OK while every input flows,
STALE when one has stopped — e.g. the hardware node died, so no
``joint_states`` come and the controller, which answers each state with one
command, has stopped commanding. The status is published on every change of
the stale set (checked every ``CHECK`` s) and once per ``period`` s; its
values are ``stale_inputs`` (comma separated, empty when none),
``<input>_age_s`` (time since the last message, ``inf`` before the first)
and ``<input>_count``, then the node's own ``counters()`` if it gives one
(the controller's commands, stand-ins and passed-over states), and with a
``periods`` watch (:class:`dd2lm_control.cores.input_period.PeriodWatch`)
``<input>_period_ms`` and ``rate_mismatch``: an input that comes at another
period than the node's own makes the status WARN (when none is stale), with
the watch's message.
"""
from __future__ import annotations

import math
import time
from typing import Callable, Iterable

from dd2lm_control import interface

CHECK = 0.02  # s between checks of the stale set


class InputWatch:
    """Arrival bookkeeping of named inputs; times in seconds from ``clock`` (monotonic)."""

    def __init__(self, inputs: Iterable[str], timeout: float, clock: Callable[[], float] = time.monotonic):
        if not timeout > 0:
            raise ValueError(f"timeout = {timeout} must be > 0 s")
        self.timeout = float(timeout)
        self.clock = clock
        self.last = {name: None for name in inputs}
        self.count = {name: 0 for name in self.last}

    def seen(self, name: str) -> None:
        self.last[name] = self.clock()
        self.count[name] += 1

    def forget(self, name: str) -> None:
        """Stop watching ``name`` (a node that has what it needed from it)."""
        self.last.pop(name, None)
        self.count.pop(name, None)

    def ages(self) -> dict[str, float]:
        now = self.clock()
        return {n: math.inf if t is None else now - t for n, t in self.last.items()}

    def stale(self) -> tuple[str, ...]:
        return tuple(n for n, age in self.ages().items() if age > self.timeout)


def attach(node, inputs: Iterable[str], timeout: float, period: float = 1.0,
           counters: Callable[[], dict] | None = None, periods=None) -> InputWatch:
    """Give ``node`` an :class:`InputWatch` reported on /diagnostics (see the module docstring)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.clock import Clock, ClockType

    from dd2lm.ros import qos

    watch = InputWatch(inputs, timeout)
    pub = node.create_publisher(DiagnosticArray, interface.DIAGNOSTICS, qos.profile(interface.diagnostics_qos()))
    name = f"{node.get_name()}: inputs"
    state = {"stale": None, "sent": -math.inf}

    def check():
        stale = watch.stale()
        mismatch = tuple(sorted(periods.mismatched)) if periods is not None else ()
        now = time.monotonic()
        if (stale, mismatch) == state["stale"] and now - state["sent"] < period:
            return
        state["stale"], state["sent"] = (stale, mismatch), now
        values = [KeyValue(key="stale_inputs", value=",".join(stale))]
        for n, age in watch.ages().items():
            values += [KeyValue(key=f"{n}_age_s", value=f"{age:.4f}"),
                       KeyValue(key=f"{n}_count", value=str(watch.count[n]))]
        if counters is not None:
            values += [KeyValue(key=k, value=str(v)) for k, v in counters().items()]
        if periods is not None:
            values += [KeyValue(key=k, value=v) for k, v in periods.values().items()]
        if stale:
            level, message = DiagnosticStatus.STALE, f"no {', '.join(stale)} for > {timeout:g} s"
        elif mismatch:
            level, message = DiagnosticStatus.WARN, "; ".join(periods.message(n) for n in mismatch)
        else:
            level, message = DiagnosticStatus.OK, "inputs flowing"
        status = DiagnosticStatus(level=level, name=name, message=message, values=values)
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = node.get_clock().now().to_msg()
        pub.publish(msg)

    node.create_timer(CHECK, check, clock=Clock(clock_type=ClockType.STEADY_TIME))
    return watch
