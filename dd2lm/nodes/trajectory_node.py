"""``dd2lm_trajectory_node``: the reference profile, one sample per tick, ahead of time.

Each ``reference`` is stamped with the tick it is for and holds θd, θ̇d, θ̈d
of the profile (``profile``, :func:`dd2lm_control.trajectories.make_profile`)
at that tick. References go out ahead of their ticks, B = ``interface.REFERENCE_BURST``
at a time: a burst wakes the controller and the recorder once, not once per
reference, and the controller, which pairs state and reference by sample
slot, finds the reference waiting: it is never on the loop's critical path.

- Real time: the node learns the hardware node's tick grid and the run's
  start (``start_ns``) from ``applied_voltage`` and then stops listening;
  a timer on its own clock keeps references sent for the next B/2 … B ticks.
  Profile time 0 is the first counted tick, so a long start-up handshake does
  not eat into the profile (until then the reference holds the start, and
  the references already sent are sent again with the right times), and a
  restarted node picks the profile up where the run is.
- Lockstep: sim time only moves when the loop does, so the node follows
  ``joint_states``, taken from its inbox every ``LOOK`` s (:mod:`.inbox`;
  waking for each sample cost more than the rest of its work): from a
  sample at t_k it keeps references sent for at least the next B ticks.
  Profile time 0 is the first sample, whose own reference is sent too.
"""
from __future__ import annotations

import sys

from dd2lm.ros import scheduling
from dd2lm.ros.parameters import Spec, declare, on_set_validator
from dd2lm.ros.runtime import NodeExit, run, stack_node_base
from dd2lm_control import interface

NAME = interface.TRAJECTORY_NODE
#: lockstep: how often the node takes the samples that came [s] (wall time; the
#: references sent stay B … 2B ticks ahead, so below B / LOOK steps per second
#: the controller never waits for one)
LOOK = 2e-3


def specs() -> list[Spec]:
    from dd2lm_control.trajectories import PROFILES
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
        super().__init__(NAME, namespace=interface.NAMESPACE)
        from rclpy.clock import Clock, ClockType
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        from dd2lm.ros import qos
        from dd2lm.ros.watchdog import attach
        from dd2lm_control.trajectories import make_profile

        self.p = p = declare(self, specs() + scheduling.specs(), argv)
        on_set_validator(self, specs())
        try:
            self.profile = make_profile(p["profile"], **profile_options(p))
        except (TypeError, ValueError) as exc:
            raise NodeExit(f"profile {p['profile']}: {exc}") from exc
        self.publish_config(p)
        self.period_ns = int(round(1e9 / p["rate_hz"]))
        self.burst = interface.REFERENCE_BURST
        self.pub = self.create_publisher(JointTrajectory, interface.REFERENCE, qos.profile(interface.publisher_qos()))
        self._t0: int | None = None       # profile time 0 [ns]
        self._grid: int | None = None     # a tick stamp of the hardware node's clock [ns]
        self._horizon: int | None = None  # stamp of the last reference sent [ns]
        self._last: int | None = None     # lockstep: stamp of the last sample [ns]
        self._last_msgs: list = []
        if p["lockstep"]:
            self.states = self.inbox().subscribe(JointState, interface.JOINT_STATES,
                                                 qos.profile(interface.control_qos(True)))
            self.create_timer(LOOK, self._look, clock=Clock(clock_type=ClockType.STEADY_TIME))
            self.watch = attach(self, (interface.JOINT_STATES,), p["input_timeout"])
        else:
            self._sub_applied = self.create_subscription(
                Float64MultiArray, interface.APPLIED_VOLTAGE, self._on_applied,
                qos.profile(interface.control_qos(False)), raw=True)
            self.watch = attach(self, (interface.APPLIED_VOLTAGE,), p["input_timeout"])
            self.create_timer(self.burst / 2 * self.period_ns * 1e-9, self._top_up,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    # --- real time ----------------------------------------------------------------------------
    def _on_applied(self, data: bytes):
        """Learn the tick grid and the run's start, then stop listening (one message a tick)."""
        from dd2lm.ros.wire import read_volts
        from dd2lm_control.interface import parse_label, stamp_field

        if self._sub_applied is None:
            return  # queued before the subscription went
        self.watch.seen(interface.APPLIED_VOLTAGE)
        parsed = read_volts(data)
        fields = parse_label(parsed[0]) if parsed else {}
        tick = stamp_field(fields, "tick_ns")
        if tick is None:
            return
        learned = self._grid is None
        if learned:
            self.republish_config_once()
            self._grid = tick
        start = stamp_field(fields, "start_ns")
        if start is not None:
            self._t0, self._grid, self._horizon = start, start, None  # resend, timed from t0
            self.destroy_subscription(self._sub_applied)
            self._sub_applied = None
            self.watch.forget(interface.APPLIED_VOLTAGE)
            learned = True
        if learned:
            self._top_up()

    def _top_up(self):
        """Real time: references sent for every tick up to B ahead of now."""
        if self._grid is None:
            return
        T = self.period_ns
        now = self.get_clock().now().nanoseconds
        slot_now = (now - self._grid) // T
        first = slot_now + 1 if self._horizon is None else max((self._horizon - self._grid) // T + 1,
                                                               slot_now + 1)
        self._send([self._grid + k * T for k in range(first, slot_now + self.burst + 1)])

    # --- lockstep -----------------------------------------------------------------------------
    def _look(self):
        for data, _ in self.states.take():
            self._on_state(data)

    def _on_state(self, data: bytes):
        from dd2lm.ros.wire import read_joint_state

        self.watch.seen(interface.JOINT_STATES)
        sample = read_joint_state(data)
        if sample is None:
            return
        stamp = sample[0]
        if self._last is not None and stamp <= self._last:
            if stamp == self._last:  # a repeated sample (lockstep start-up): answer again
                for out in self._last_msgs:
                    self.pub.publish(out)
            return
        stamps = []
        if self._last is None:
            self.republish_config_once()
            self._t0 = stamp
            stamps.append(stamp)
        self._last = stamp
        T = self.period_ns
        if self._horizon is None or self._horizon < stamp + self.burst * T:
            first = stamp + T if self._horizon is None else max(self._horizon + T, stamp + T)
            stamps += [first + j * T for j in range(self.burst)]
        self._send(stamps)

    # --- both ---------------------------------------------------------------------------------
    def _send(self, stamps: list[int]):
        if not stamps:
            return
        self._last_msgs = [self._reference(stamp) for stamp in stamps]
        for out in self._last_msgs:
            self.pub.publish(out)
        self._horizon = stamps[-1]

    def _reference(self, stamp: int):
        from dd2lm.ros.wire import reference_bytes

        since = 0.0 if self._t0 is None else max(0.0, (stamp - self._t0) * 1e-9)
        return reference_bytes(stamp, self.profile.sample(since + self.p["time_offset"]))


def main() -> int:
    return run(TrajectoryNode, "dd2lm_trajectory_node")


if __name__ == "__main__":
    sys.exit(main())
