"""The hardware interface's fail-safes, free of ROS (thesis §3.3 "default voltage").

:class:`CommandGuard` decides, once per sample tick, the armature voltages [V]
the DAQ outputs:

- a command is *valid* when it has exactly two finite values, each within
  ``±reject_above`` volts; anything else is rejected, counted and never applied;
- a valid command is clamped to ``±v_max`` (the amplifier's limit, 24 V) and
  the clamp is counted as saturation;
- 0 V is output when no valid command arrived for ``command_timeout`` seconds,
  before the first command, after :meth:`shutdown`, and (if a joint range is
  given) on every tick at which a measured angle is outside that range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

#: Why the output holds the value it does (published with applied_voltage).
MODES = ("command", "no_command", "timeout", "joint_limit", "shutdown")


@dataclass
class GuardStats:
    """Counters since start; reported on /diagnostics."""
    accepted: int = 0
    rejected: int = 0
    saturated_ticks: int = 0
    timeout_ticks: int = 0
    limit_ticks: int = 0
    last_rejection: str = ""


@dataclass
class Decision:
    """The voltages to output this tick, and why."""
    volts: np.ndarray
    mode: str
    state_stamp_ns: int | None
    saturated: bool = False


@dataclass
class CommandGuard:
    """Validate, time out, clamp and range-stop the voltage commands.

    Times are in seconds on the hardware node's clock. ``joint_min``/``joint_max``
    [rad] disable the range stop when ``None``. ``n_joints``: volts per command (the
    model's joints; ``v_max`` [V] one limit for all or one per joint).
    """
    command_timeout: float
    v_max: float = 24.0
    reject_above: float = 1000.0
    joint_min: Sequence[float] | None = None
    joint_max: Sequence[float] | None = None
    stats: GuardStats = field(default_factory=GuardStats)
    n_joints: int = 2

    def __post_init__(self):
        if not self.command_timeout > 0:
            raise ValueError(f"command_timeout = {self.command_timeout} must be > 0 s")
        if not isinstance(self.n_joints, int) or self.n_joints < 1:
            raise ValueError(f"n_joints = {self.n_joints!r} must be an integer >= 1")
        self._volts = (0.0,) * self.n_joints
        self._v_max = np.broadcast_to(np.asarray(self.v_max, float), (self.n_joints,)).copy()
        self._stamp: int | None = None
        self._received_at: float | None = None
        self._shutdown = False

    def submit(self, values: Sequence[float], now: float, state_stamp_ns: int | None = None) -> bool:
        """Offer a command received at ``now``; returns whether it was accepted."""
        reason = self._invalid(values)
        if reason:
            self.reject(reason)
            return False
        self.stats.accepted += 1
        self._volts = tuple(float(x) for x in values)
        self._stamp = state_stamp_ns
        self._received_at = now
        return True

    def reject(self, reason: str) -> None:
        """Count a command refused for ``reason`` (also one whose bytes do not parse)."""
        self.stats.rejected += 1
        self.stats.last_rejection = reason

    def _invalid(self, values) -> str:
        try:
            n = len(values)
        except TypeError:
            return "not a sequence"
        if n != self.n_joints:
            return f"wrong length {n} (expected {self.n_joints} volts)"
        for i, x in enumerate(values):
            try:
                x = float(x)
            except (TypeError, ValueError):
                return f"joint{i + 1}: not a number"
            if not math.isfinite(x):
                return f"joint{i + 1}: {x} is not finite"
            if abs(x) > self.reject_above:
                return f"joint{i + 1}: {x:g} V is outside ±{self.reject_above:g} V"
        return ""

    def decide(self, now: float, q: Sequence[float] | None = None) -> Decision:
        """The output for the tick at ``now`` given the measured angles ``q`` [rad]."""
        n = self.n_joints
        if self._shutdown:
            return Decision(np.zeros(n), "shutdown", None)
        if q is not None and self._outside_range(q):
            self.stats.limit_ticks += 1
            return Decision(np.zeros(n), "joint_limit", None)
        if self._received_at is None:
            return Decision(np.zeros(n), "no_command", None)
        # A tiny tolerance keeps "3 periods" from flipping on float round-off.
        if now - self._received_at > self.command_timeout * (1 + 1e-9):
            self.stats.timeout_ticks += 1
            return Decision(np.zeros(n), "timeout", None)
        if n == 2 and isinstance(self.v_max, (int, float)):
            a, b = self._volts  # (two floats: scalar arithmetic is the cheap path at 1 kHz)
            vm = self.v_max
            ca, cb = min(max(a, -vm), vm), min(max(b, -vm), vm)
            saturated = ca != a or cb != b
            self.stats.saturated_ticks += saturated
            return Decision(np.array((ca, cb)), "command", self._stamp, saturated)
        volts = np.array(self._volts)
        clamped = np.clip(volts, -self._v_max, self._v_max)
        saturated = bool(np.any(clamped != volts))
        self.stats.saturated_ticks += saturated
        return Decision(clamped, "command", self._stamp, saturated)

    def _outside_range(self, q) -> bool:
        if self.joint_min is None or self.joint_max is None:
            return False
        q = np.asarray(q, float)
        return bool(np.any(q < np.asarray(self.joint_min)) or np.any(q > np.asarray(self.joint_max)))

    def shutdown(self) -> None:
        """From now on output 0 V whatever arrives."""
        self._shutdown = True
