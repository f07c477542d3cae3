"""Helpers for the reliability tests: a stack run whose nodes can be killed and restarted,
a live probe on its domain, and bag readers.
"""
from __future__ import annotations

import os
import random
import signal
import threading
import time
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from dd2lm.stack.launcher import Stack, make_plan
from dd2lm_control import interface
from dd2lm_control.bag import TYPESTORE
from dd2lm_control.interface import parse_label, stamp_field

ROOT = Path(__file__).resolve().parents[2]
STACK = ROOT / "config" / "stack"


def domain() -> int:
    """A domain id for one run, outside the 100-230 the launcher and the stack tests draw from,
    so concurrent runs on a shared machine do not meet."""
    return random.SystemRandom().randint(20, 99)


def stack_file(tmp_path: Path, base: str, extra: str = "") -> Path:
    """A stack config: config/stack/<base>.yaml plus ``extra`` YAML blocks."""
    path = tmp_path / f"{base}.yaml"
    path.write_text((STACK / f"{base}.yaml").read_text() + "\n" + extra)
    return path


class FaultRun:
    """The stack of a plan, started by the launcher's own code, with kill/restart per node."""

    def __init__(self, config: Path, tmp_path: Path, duration: float = 60.0, rate: float = 250.0,
                 env: dict | None = None):
        self.plan = make_plan(config, duration, rate, tmp_path / "bag", domain_id=domain())
        self.plan.run_dir = tmp_path / "run"
        self.stack = Stack(self.plan)
        if env:
            self.stack.env.update(env)
        self.restarts: dict[str, int] = {}

    def __enter__(self) -> "FaultRun":
        self.stack.start()
        if not self.stack.wait_ready():
            self.stack.stop()
            raise AssertionError("\n".join(self.stack.failures))
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    @property
    def domain_id(self) -> int:
        return int(self.stack.env["ROS_DOMAIN_ID"])

    def kill(self, name: str) -> int:
        """SIGKILL node ``name``; returns the wall time of the kill [ns]."""
        proc = self.stack.procs[name]
        t = time.time_ns()
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        self.stack.stopping.add(name)
        return t

    def restart(self, name: str, prefix: list[str] | None = None) -> None:
        """Start node ``name`` again with the same parameter files."""
        n = self.restarts[name] = self.restarts.get(name, 0) + 1
        if prefix is not None:
            self.stack.prefixes[name] = prefix
        self.stack.launch(name, f"{name}.{n}")

    def alive(self, name: str) -> bool:
        return self.stack.procs[name].poll() is None

    def stop(self) -> dict:
        if not getattr(self, "_stopped", False):
            self._stopped = True
            self.codes = self.stack.stop()
        return self.codes

    def tracebacks(self) -> list[str]:
        return [name for name, log in self.stack.logs.items()
                if log.exists() and "Traceback" in log.read_text(errors="replace")]


class LiveProbe:
    """Subscribes to applied_voltage and /diagnostics in a spinning thread; records arrivals."""

    def __init__(self, domain_id: int):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from std_msgs.msg import Float64MultiArray

        from dd2lm.ros import qos

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node("dd2lm_fault_probe", namespace="/dd2lm", context=self.context)
        self.modes: list[tuple[int, str]] = []  # (arrival ns, mode)
        self.diagnostics: list[tuple[int, object]] = []
        self.node.create_subscription(Float64MultiArray, interface.APPLIED_VOLTAGE, self._applied,
                                      qos.profile(interface.control_qos(False)))
        self.node.create_subscription(DiagnosticArray, interface.DIAGNOSTICS, self._diag, qos.profile(interface.diagnostics_qos()))
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = False
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while not self._stop:
            self.executor.spin_once(timeout_sec=0.05)

    def _applied(self, msg):
        self.modes.append((time.time_ns(), parse_label(msg.layout.dim[0].label).get("mode", "")
                           if msg.layout.dim else ""))

    def _diag(self, msg):
        for status in msg.status:
            self.diagnostics.append((time.time_ns(), status))

    def wait_commands(self, since_ns: int, n: int = 50, timeout: float = 90.0) -> bool:
        """Wait until ``n`` ticks in mode 'command' arrived after ``since_ns``."""
        return self.wait_modes(since_ns, "command", n, timeout)

    def wait_modes(self, since_ns: int, mode: str, n: int, timeout: float = 90.0) -> bool:
        """Wait until ``n`` ticks in ``mode`` arrived after ``since_ns`` (wall time [ns])."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if sum(1 for t, m in list(self.modes) if t > since_ns and m == mode) >= n:
                return True
            time.sleep(0.05)
        return False

    def mode_counts(self, since_ns: int) -> dict[str, int]:
        """Ticks per mode that arrived after ``since_ns`` (for a failure's message)."""
        from collections import Counter
        return dict(Counter(m for t, m in list(self.modes) if t > since_ns))

    def wait_stale(self, node: str, topic: str, since_ns: int, timeout: float = 60.0) -> bool:
        """Wait until ``node``'s input watchdog reported ``topic`` stale after ``since_ns``."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if any(t > since_ns and s.name == f"{node}: inputs"
                   and topic in values(s)["stale_inputs"].split(",") for t, s in list(self.diagnostics)):
                return True
            time.sleep(0.05)
        return False

    def publisher(self, msgtype, topic: str, matched: int = 1, timeout: float = 20.0):
        from dd2lm.ros import qos
        pub = self.node.create_publisher(msgtype, topic, qos.profile(interface.publisher_qos()))
        end = time.monotonic() + timeout
        while pub.get_subscription_count() < matched and time.monotonic() < end:
            time.sleep(0.05)
        return pub

    def close(self):
        self._stop = True
        self._thread.join(5)
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def read_bag(bag: Path) -> dict[str, list]:
    """Every message by topic: (bag time [ns], deserialised message)."""
    out: dict[str, list] = {}
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return out


def wait_for_bag(bag: Path, topic: str, found, since: int | None = None, timeout: float = 120.0) -> bool:
    """Poll the closed splits of the bag a recorder is writing until a message on ``topic``
    (absolute name) received at or after ``since`` [ns] satisfies ``found(bag time [ns],
    message)``. (Only those are read and decoded: reading a whole bag of 1 kHz topics each
    time took the CPU the recorder, at nice 10, needed to keep closing splits.)"""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            with AnyReader([bag], default_typestore=TYPESTORE) as reader:
                conns = [c for c in reader.connections if c.topic == topic]
                for conn, t, raw in reader.messages(connections=conns, start=since):
                    if found(t, reader.deserialize(raw, conn.msgtype)):
                        return True
        except Exception:  # (a split being closed or the metadata being rewritten: look again)
            pass
        time.sleep(0.5)
    return False


def applied_ticks(items) -> list[tuple[int, int | None, str, np.ndarray]]:
    """(tick ns, state stamp ns, mode, volts) per applied_voltage message, first copy of each tick."""
    seen, out = set(), []
    for _, m in items:
        f = parse_label(m.layout.dim[0].label)
        tick = stamp_field(f, "tick_ns")
        if tick not in seen:
            seen.add(tick)
            out.append((tick, stamp_field(f), f.get("mode", ""), np.array(m.data)))
    return sorted(out, key=lambda x: x[0])


def statuses(items, name_prefix: str) -> list[tuple[int, object]]:
    """(bag time ns, DiagnosticStatus) of /diagnostics entries whose name starts with the prefix."""
    return [(t, s) for t, m in items for s in m.status if s.name.startswith(name_prefix)]


def values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


class PrefixedStack(Stack):
    """The launcher's Stack with a command prefix per node (e.g. ``ip netns exec NS``)."""

    def __init__(self, plan, prefixes: dict[str, list[str]], env: dict[str, str]):
        super().__init__(plan)
        self.env.update(env)
        self.prefixes = prefixes