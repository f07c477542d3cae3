"""A bad network on a kernel without sch_netem, and the stack split across it.

:class:`ImpairedLink`: hosts A and B are network namespaces joined through
a third, R, by two veth pairs (A: va 10.231.0.1 - ra in R, B: vb
10.231.0.2 - rb in R); in R :mod:`frame_relay` forwards every frame between
ra and rb after a settable delay (the userspace delay stage). Loss is
Debian's iptables ``-m statistic --mode random --probability P -j DROP`` on
each host's INPUT from the link (so P each way, lost on the wire: a DROP on
OUTPUT would fail the sender's ``sendto`` with EPERM instead), with an ACCEPT
rule after it whose counter gives the packets that passed; ``rate_mbit`` puts a ``tbf``
on both hosts' link ends. :meth:`ImpairedLink.cut` drops everything on A's
side (the link dies); :meth:`ImpairedLink.set` changes the impairment while
the stack runs.

:func:`run_cases` runs the stack once across the link (hardware node,
recorder and the lifecycle manager on A; trajectory, observer and
controller on B, as :class:`fault_harness.PrefixedStack`), one phase per
:class:`Case`, then cuts the link, restores it and lets the run end; it
returns the per-phase figures from the bag (written on A) with
:func:`case_figures`. Addresses are the test's own, inside namespaces it made.
"""
from __future__ import annotations

import math

import re
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
A, B = "10.231.0.1", "10.231.0.2"


def _ip(*args, check=True):
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check)


@dataclass(frozen=True)
class Case:
    """One impairment: loss probability each way, one-way delay [s], tbf rate [Mbit/s] or None."""
    name: str
    loss: float = 0.0
    delay: float = 0.0
    rate_mbit: float | None = None


CASES = (Case("clean"), Case("loss 1 %", loss=0.01), Case("loss 10 %", loss=0.10),
         Case("loss 30 %", loss=0.30), Case("delay 2 ms", delay=0.002), Case("delay 5 ms", delay=0.005),
         Case("delay 5 ms + loss 10 %", loss=0.10, delay=0.005))


class LinkError(RuntimeError):
    """The namespaces or the link could not be made (not permitted, a tool missing)."""


class ImpairedLink:
    """Namespaces A, R, B and the link between A and B; use as a context manager."""

    def __init__(self):
        tag = uuid.uuid4().hex[:6]
        self.ns = {"a": f"dd2lm-a-{tag}", "r": f"dd2lm-r-{tag}", "b": f"dd2lm-b-{tag}"}
        self.dev = {"a": f"va{tag}", "b": f"vb{tag}"}
        self._relay: subprocess.Popen | None = None
        self.case = Case("clean")

    def prefix(self, side: str) -> list[str]:
        """The command prefix that runs a process on host ``side`` ('a' or 'b')."""
        return ["ip", "netns", "exec", self.ns[side]]

    def _on(self, side: str, *cmd: str, check: bool = True):
        return subprocess.run(self.prefix(side) + list(cmd), capture_output=True, text=True, check=check)

    def __enter__(self) -> "ImpairedLink":
        if _ip("netns", "add", self.ns["a"], check=False).returncode != 0:
            raise LinkError("network namespaces are not permitted here (ip netns add failed)")
        try:
            _ip("netns", "add", self.ns["r"])
            _ip("netns", "add", self.ns["b"])
            tag = self.dev["a"][2:]
            for side, addr in (("a", A), ("b", B)):
                dev, mid = self.dev[side], f"r{side}{tag}"
                _ip("link", "add", dev, "netns", self.ns[side], "type", "veth", "peer", "name", mid,
                    "netns", self.ns["r"])
                _ip("-n", self.ns[side], "addr", "add", f"{addr}/24", "dev", dev)
                for n, d in ((self.ns[side], dev), (self.ns[side], "lo"), (self.ns["r"], mid)):
                    _ip("-n", n, "link", "set", d, "up")
                _ip("-n", self.ns[side], "route", "add", "224.0.0.0/4", "dev", dev)
                # the relay forwards frames as they are: the hosts must fill in their checksums
                # (a veth offloads them, and the relayed frame would arrive without one)
                r = self._on(side, "ethtool", "-K", dev, "tx", "off", check=False)
                if r.returncode != 0:
                    raise LinkError(f"ethtool -K {dev} tx off: {r.stderr.strip() or 'failed'}")
                r = self._on(side, "iptables", "-A", "INPUT", "-i", dev, "-j", "ACCEPT", check=False)
                if r.returncode != 0:
                    raise LinkError(f"iptables in a namespace: {r.stderr.strip() or r.stdout.strip()}")
            self._relay = subprocess.Popen(
                ["ip", "netns", "exec", self.ns["r"], sys.executable, str(HERE / "frame_relay.py"),
                 f"ra{tag}", f"rb{tag}"], stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL)
        except Exception:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc) -> None:
        if self._relay is not None:
            self._relay.stdin.close()
            try:
                self._relay.wait(5)
            except subprocess.TimeoutExpired:
                self._relay.kill()
            self._relay = None
        for n in self.ns.values():
            _ip("netns", "del", n, check=False)

    # --- impairment -------------------------------------------------------------------------
    def set(self, case: Case) -> None:
        """Impair the link as ``case`` says (replacing the last case, and a cut): one
        ``iptables-restore`` per host (its counters start again), ``tc`` only for a rate."""
        for side in ("a", "b"):
            dev = self.dev[side]
            rules = ["*filter", ":INPUT ACCEPT [0:0]", ":FORWARD ACCEPT [0:0]", ":OUTPUT ACCEPT [0:0]"]
            if case.loss > 0:
                rules.append(f"-A INPUT -i {dev} -m statistic --mode random --probability {case.loss:.6f} -j DROP")
            rules += [f"-A INPUT -i {dev} -j ACCEPT", "COMMIT", ""]
            subprocess.run(self.prefix(side) + ["iptables-restore"], input="\n".join(rules), text=True,
                           capture_output=True, check=True)
            if case.rate_mbit or self.case.rate_mbit:
                self._on(side, "tc", "qdisc", "del", "dev", dev, "root", check=False)
            if case.rate_mbit:
                self._on(side, "tc", "qdisc", "add", "dev", dev, "root", "tbf", "rate", f"{case.rate_mbit}mbit",
                         "burst", "32kbit", "latency", "50ms")
        self._relay.stdin.write(f"delay {case.delay:.6f}\n".encode())
        self._relay.stdin.flush()
        self.case = case

    def cut(self) -> None:
        """The link dies: every packet that crosses it is dropped, both ways."""
        for side in ("a", "b"):
            self._on(side, "iptables", "-I", "INPUT", "1", "-i", self.dev[side], "-j", "DROP")

    def counters(self) -> dict[str, tuple[int, int]]:
        """Per side: (packets from the link the loss rule dropped, packets it let in) since the
        last :meth:`set`."""
        out = {}
        for side in ("a", "b"):
            text = self._on(side, "iptables", "-L", "INPUT", "-v", "-x", "-n").stdout
            dropped = passed = 0
            for line in text.splitlines():
                m = re.match(r"\s*(\d+)\s+\d+\s+(DROP|ACCEPT)\s", line)
                if m and "statistic" in line:
                    dropped += int(m.group(1))
                elif m and m.group(2) == "ACCEPT":
                    passed += int(m.group(1))
            out[side] = (dropped, passed)
        return out


# --- the stack across the link --------------------------------------------------------------
@dataclass
class Phase:
    """One case's window of the run (wall time [ns]) and its iptables counters."""
    case: Case
    start_ns: int
    end_ns: int
    counters: dict


def run_cases(tmp_path: Path, cases=CASES, seconds: float = 2.5, rate: float = 250.0,
              cut_seconds: float = 1.0, settle: float = 0.3):
    """The stack across an :class:`ImpairedLink`: ``seconds`` per case (the first ``settle``
    [s] after each change left out of its phase), then the link cut for ``cut_seconds`` and
    restored; the stack is stopped after 1 s more. Returns (stack, exit codes, phases,
    (cut time, restore time) [ns])."""
    from fault_harness import PrefixedStack, domain, stack_file

    from dd2lm.stack.launcher import make_plan
    from dd2lm_control import interface

    config = stack_file(tmp_path, "observer_pd")
    plan = make_plan(config, 3600.0, rate, tmp_path / "bag", domain_id=domain())  # (stopped below)
    plan.run_dir = tmp_path / "run"
    with ImpairedLink() as link:
        link.set(Case("clean"))
        on_a, on_b = link.prefix("a"), link.prefix("b")
        prefixes = {interface.HW_NODE: on_a, interface.RECORDER_NODE: on_a, interface.TRAJECTORY_NODE: on_b,
                    interface.OBSERVER_NODE: on_b, interface.CONTROLLER_NODE: on_b}
        env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "ROS_STATIC_PEERS": f"{A};{B}",
               "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
        stack = PrefixedStack(plan, prefixes, env)

        def wait(s: float):
            end = time.monotonic() + s
            while time.monotonic() < end:
                if stack.dead():
                    raise AssertionError("\n".join(stack.failures))
                time.sleep(0.02)

        phases: list[Phase] = []
        try:
            stack.start()
            if not stack.wait_ready():
                raise AssertionError("\n".join(stack.failures))
            for case in cases:
                link.set(case)
                wait(settle)
                phase = Phase(case, time.time_ns(), 0, {})
                wait(seconds - settle)
                phase.end_ns = time.time_ns()
                phase.counters = link.counters()
                phases.append(phase)
            link.set(Case("clean"))
            link.cut()
            cut = time.time_ns()  # (once both ends drop everything)
            wait(cut_seconds)
            restored = time.time_ns()
            link.set(Case("clean"))
            wait(1.0)
        finally:
            codes = stack.stop()
    return stack, codes, phases, (cut, restored)


def case_figures(msgs, phase_start: int, phase_end: int, period_ns: int, controller_commands=None) -> dict:
    """The figures of one phase from the bag's messages (:func:`fault_harness.read_bag`): ticks,
    expected ticks (the phase's span at the nominal period), on-time fraction (ticks applying the
    previous tick's command, over the expected ticks: a skipped tick is a miss), stale-command ticks (an older command held),
    timeout and no-command ticks (0 V), command age p50/max [ms], and the bag's completeness
    (every tick's joint state; the applied commands that reached the recorder)."""
    from fault_harness import applied_ticks

    from dd2lm_control import interface
    from dd2lm_control.interface import ns, parse_label, stamp_field

    ticks = [t for t in applied_ticks(msgs[interface.topic_name(interface.APPLIED_VOLTAGE)])
             if t[2] not in ("shutdown", "handshake", "inactive")]
    prev = {b[0]: a[0] for a, b in zip(ticks, ticks[1:])}
    inside = [t for t in ticks if phase_start <= t[0] < phase_end and t[0] in prev]
    states = {ns(m.header.stamp.sec, m.header.stamp.nanosec) for _, m in msgs[interface.topic_name(interface.JOINT_STATES)]}
    commands = {stamp_field(parse_label(m.layout.dim[0].label))
                for _, m in msgs.get(interface.topic_name(interface.VOLTAGE_COMMAND), [])}
    modes = [m for _, _, m, _ in inside]
    on_time = [m == "command" and s == prev[tick] for tick, s, m, _ in inside]
    stale = [m == "command" and s is not None and s < prev[tick] for tick, s, m, _ in inside]
    ages = [(tick - s) * 1e-6 for tick, s, m, _ in inside if m == "command" and s is not None]
    applied_states = {s for _, s, m, _ in inside if m == "command"}
    # every tick the phase should have had: the clock's grid (from the run's first tick) inside it
    t0 = ticks[0][0] if ticks else phase_start
    expected = max(math.ceil((phase_end - t0) / period_ns) - math.ceil((phase_start - t0) / period_ns), 1)
    return {
        "ticks": len(inside),
        "expected_ticks": expected,
        "on_time_fraction": round(sum(on_time) / expected, 3),
        "stale_command_ticks": int(sum(stale)),
        "timeout_ticks": modes.count("timeout"),
        "no_command_ticks": modes.count("no_command"),
        "command_age_ms_p50": round(float(np.median(ages)), 2) if ages else None,
        "command_age_ms_max": round(float(np.max(ages)), 2) if ages else None,
        "zero_volts_when_not_commanding": all(np.all(v == 0.0) for _, _, m, v in inside if m != "command"),
        "states_missing_from_bag": sum(1 for tick, *_ in inside if tick not in states),
        "applied_commands_missing_from_bag": len(applied_states - commands),
    }


def measured_loss(counters: dict) -> float | None:
    """Dropped / offered packets over both sides' loss rules."""
    dropped = sum(d for d, _ in counters.values())
    offered = dropped + sum(p for _, p in counters.values())
    return dropped / offered if offered else None
