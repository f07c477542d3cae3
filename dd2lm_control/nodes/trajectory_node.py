"""``dd2lm_trajectory_node``: the reference profile, one sample per tick, a tick ahead.

On every ``joint_states`` sample at t_k it publishes ``reference`` for the
next tick, stamped t_k + T (T = 1/``rate_hz``), holding θd, θ̇d, θ̈d of the
profile (``profile``, :func:`dd2lm_control.trajectories.make_profile`) at
that time since the first sample; on the first sample it also publishes the
reference for that sample itself. The controller pairs state and reference
by sample slot, so the reference is never on the loop's critical path.

Profile time 0 is the first sample in lockstep; in real time it is the
first tick the hardware node counts (the first ``applied_voltage`` whose
mode is not ``handshake``), so a long start-up handshake does not eat into
the profile: until then the reference holds the profile's start.
"""
from __future__ import annotations

import sys

from .parameters import Spec, declare, on_set_validator
from .runtime import NodeExit, run, stack_node_base

NAME = "dd2lm_trajectory"


def specs() -> list[Spec]:
    from ..trajectories import PROFILES
    return [
        Spec("profile", "smooth", "reference profile", choices=tuple(PROFILES), read_only=True),
        Spec("amplitude", 0.0, "profile amplitude; 0 keeps the profile's own default", "rad",
             0.0, 10.0, read_only=True),
        Spec("ramp", 0.0, "duration of one ramp; 0 keeps the profile's default", "s", 0.0, 100.0,
             read_only=True),
        Spec("hold", 0.0, "hold between ramps; 0 keeps the profile's default", "s", 0.0, 100.0,
             read_only=True),
        Spec("time_offset", 0.0, "profile time at the first sample", "s", -1e6, 1e6, read_only=True),
        Spec("rate_hz", 1000.0, "sample rate of the hardware node's clock", "Hz", 1.0, 10000.0,
             read_only=True),
        Spec("input_timeout", 0.1, "report an input stale on /diagnostics after this long "
             "without a message", "s", 0.001, 60.0, read_only=True),
        Spec("lockstep", False, "reliable subscriptions for a lockstep run", read_only=True),
    ]


def profile_options(p: dict) -> dict:
    """The non-default profile options among amplitude, ramp and hold."""
    return {k: p[k] for k in ("amplitude", "ramp", "hold") if p[k]}


class TrajectoryNode(stack_node_base()):
    def __init__(self, argv):
        super().__init__(NAME, namespace="/dd2lm")
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        from ..trajectories import make_profile
        from . import qos

        self.p = p = declare(self, specs(), argv)
        on_set_validator(self, specs())
        try:
            self.profile = make_profile(p["profile"], **profile_options(p))
        except (TypeError, ValueError) as exc:
            raise NodeExit(f"profile {p['profile']}: {exc}") from exc
        self.publish_config(p)
        self.pub = self.create_publisher(JointTrajectory, "reference", qos.publisher())
        self.create_subscription(JointState, "joint_states", self._on_state,
                                 qos.control_subscriber(p["lockstep"], newest_only=True))
        if not p["lockstep"]:
            self.create_subscription(Float64MultiArray, "applied_voltage", self._on_applied,
                                     qos.control_subscriber(False))
        self.period_ns = int(round(1e9 / p["rate_hz"]))
        self._t0: int | None = None
        self._last: int | None = None
        self._last_msgs: list = []
        from .watchdog import attach
        self.watch = attach(self, ("joint_states",), p["input_timeout"])

    def _on_state(self, msg):
        from .messages import stamp_ns

        self.watch.seen("joint_states")
        stamp = stamp_ns(msg)
        if self._last is not None and stamp <= self._last:
            if stamp == self._last:  # a repeated sample (lockstep start-up): answer again
                for out in self._last_msgs:
                    self.pub.publish(out)
            return
        if self._last is None:
            self.republish_config_once()
            if self.p["lockstep"]:
                self._t0 = stamp
            self._last_msgs = [self._reference(stamp)]
        else:
            self._last_msgs = []
        self._last_msgs.append(self._reference(stamp + self.period_ns))
        self._last = stamp
        for out in self._last_msgs:
            self.pub.publish(out)

    def _on_applied(self, msg):
        from ..stack.provenance import parse_label, stamp_field
        from .messages import label_of

        if self._t0 is None:
            fields = parse_label(label_of(msg))
            if fields.get("mode") not in (None, "handshake"):
                self._t0 = stamp_field(fields, "tick_ns")

    def _reference(self, stamp: int):
        from .messages import reference_msg

        since = 0.0 if self._t0 is None else max(0.0, (stamp - self._t0) * 1e-9)
        t = since + self.p["time_offset"]
        return reference_msg(stamp, self.profile.sample(t))


def main() -> int:
    return run(TrajectoryNode, "dd2lm_trajectory_node")


if __name__ == "__main__":
    sys.exit(main())
