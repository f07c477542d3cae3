"""``dd2lm_trajectory_node``: the reference profile, one sample per tick.

On every ``joint_states`` sample it publishes ``reference`` stamped with that
sample's stamp, holding θd, θ̇d, θ̈d of the profile (named by ``profile``,
:func:`dd2lm_control.trajectories.make_profile`) at the time since the first
sample. The controller pairs state and reference by stamp.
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
        Spec("lockstep", False, "reliable subscriptions for a lockstep run", read_only=True),
    ]


def profile_options(p: dict) -> dict:
    """The non-default profile options among amplitude, ramp and hold."""
    return {k: p[k] for k in ("amplitude", "ramp", "hold") if p[k]}


class TrajectoryNode(stack_node_base()):
    def __init__(self, argv):
        super().__init__(NAME, namespace="/dd2lm")
        from sensor_msgs.msg import JointState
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
                                 qos.control_subscriber(p["lockstep"]))
        self._t0: int | None = None
        self._last: int | None = None

    def _on_state(self, msg):
        from .messages import reference_msg, stamp_ns

        stamp = stamp_ns(msg)
        if self._last is not None and stamp <= self._last:
            if stamp == self._last:  # a repeated sample (lockstep start-up): answer again
                self.pub.publish(self._last_msg)
            return
        if self._t0 is None:
            self._t0 = stamp
        t = (stamp - self._t0) * 1e-9 + self.p["time_offset"]
        self._last_msg = reference_msg(stamp, self.profile.sample(t))
        self._last = stamp
        self.pub.publish(self._last_msg)


def main() -> int:
    return run(TrajectoryNode, "dd2lm_trajectory_node")


if __name__ == "__main__":
    sys.exit(main())
