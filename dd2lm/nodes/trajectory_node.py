"""``dd2lm_trajectory_node``: the reference profile, one sample per tick, ahead of time.

Decode -> core -> publish. Each ``reference`` is stamped with the tick it is
for and holds θd, θ̇d, θ̈d of the profile (``profile``,
:func:`dd2lm_control.trajectories.make_profile`) at that tick; which ticks,
when, and at which profile time is
:class:`dd2lm_control.cores.reference_schedule.ReferenceSchedule`'s job.
References go out ahead of their ticks, B = ``interface.REFERENCE_BURST``
at a time: a burst wakes the controller and the recorder once, not once per
reference, and the controller, which pairs state and reference by sample
slot, finds the reference waiting: it is never on the loop's critical path.

- Real time: the node reads ``applied_voltage`` until it has learned the
  tick grid and the run's start (``start_ns``) and checked the ticks' period
  against its own ``rate_hz`` (:mod:`dd2lm_control.cores.input_period`: a
  mismatch goes to its log and /diagnostics), then unsubscribes; a timer
  on its own clock keeps references sent for the next B/2 … B ticks.
- Lockstep: the node follows ``joint_states``, taken from its inbox every
  ``LOOK`` s (:mod:`dd2lm.ros.inbox`; waking for each sample cost more than
  the rest of its work).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass

from dd2lm.ros.parameters import InputTimeout, Lockstep, ModelFile, SampleRate, declare, on_set
from dd2lm.ros.runtime import NodeExit, run, stack_node_base
from dd2lm.ros.scheduling import Scheduling
from dd2lm.ros.wire import JointWire
from dd2lm_control import interface
from dd2lm_control.cores import REPEAT
from dd2lm_control.cores.input_period import PeriodWatch
from dd2lm_control.cores.reference_schedule import ReferenceSchedule
from dd2lm_control.interface import parse_label, stamp_field
from dd2lm_control.trajectories import PROFILES
from dd2lm_sim.schema import choice, number

NAME = interface.TRAJECTORY_NODE
#: lockstep: how often the node takes the samples that came [s] (wall time; the
#: references sent stay B … 2B ticks ahead, so below B / LOOK steps per second
#: the controller never waits for one)
LOOK = 2e-3


@dataclass(frozen=True, kw_only=True)
class TrajectoryParameters(Scheduling, InputTimeout, SampleRate, Lockstep, ModelFile):
    profile: str = choice("reference profile", PROFILES, default="smooth")
    amplitude: float = number("profile amplitude; 0 keeps the profile's own default", "rad", 0.0, 10.0,
                              default=0.0)
    ramp: float = number("duration of one ramp; 0 keeps the profile's default", "s", 0.0, 100.0,
                         default=0.0)
    hold: float = number("hold between ramps; 0 keeps the profile's default", "s", 0.0, 100.0,
                         default=0.0)
    time_offset: float = number("profile time at the first sample", "s", -1e6, 1e6, default=0.0)

    def profile_options(self) -> dict:
        """The non-default profile options among amplitude, ramp and hold."""
        return {k: getattr(self, k) for k in ("amplitude", "ramp", "hold") if getattr(self, k)}


def build_profile(p: TrajectoryParameters, n_joints: int = 2):
    """The profile of the node's parameters for an arm of ``n_joints``."""
    from dd2lm_control.trajectories import make_profile

    return make_profile(p.profile, n_joints=n_joints, **p.profile_options())


class TrajectoryNode(stack_node_base()):
    PARAMETERS = TrajectoryParameters

    def __init__(self, argv):
        super().__init__(NAME, namespace=interface.NAMESPACE)
        from rclpy.clock import Clock, ClockType
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        from dd2lm.ros import qos
        from dd2lm.ros.watchdog import attach

        self.params = p = declare(self, self.PARAMETERS, argv)
        on_set(self)
        try:
            self.wire = JointWire(p.joint_names())
        except ValueError as exc:
            raise NodeExit(f"model_file {p.model_file}: {exc}") from exc
        try:
            profile = build_profile(p, self.wire.n)
        except (TypeError, ValueError) as exc:
            raise NodeExit(f"profile {p.profile}: {exc}") from exc
        self.publish_config()
        period_ns = int(round(1e9 / p.rate_hz))
        self.schedule = ReferenceSchedule(profile, period_ns, p.time_offset, interface.REFERENCE_BURST,
                                          clock=lambda: self.get_clock().now().nanoseconds)
        self._last_msgs: list = []
        self.pub = self.create_publisher(JointTrajectory, interface.REFERENCE, qos.profile(interface.publisher_qos()))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if p.lockstep:
            self.periods = PeriodWatch(period_ns, (interface.JOINT_STATES,))
            self.states = self.inbox().subscribe(JointState, interface.JOINT_STATES,
                                                 qos.profile(interface.control_qos(True)))
            self.create_timer(LOOK, self._look, clock=steady)
            self.watch = attach(self, (interface.JOINT_STATES,), p.input_timeout, periods=self.periods)
        else:
            self.periods = PeriodWatch(period_ns, (interface.APPLIED_VOLTAGE,))
            self._sub_applied = self.create_subscription(
                Float64MultiArray, interface.APPLIED_VOLTAGE, self._on_applied,
                qos.profile(interface.control_qos(False)), raw=True)
            self.watch = attach(self, (interface.APPLIED_VOLTAGE,), p.input_timeout, periods=self.periods)
            self.create_timer(interface.REFERENCE_BURST / 2 * period_ns * 1e-9,
                              lambda: self._send(self.schedule.top_up()), clock=steady)

    # --- real time ----------------------------------------------------------------------------
    def _on_applied(self, data: bytes):
        """Learn the tick grid and the run's start and check the ticks' period, then stop
        listening (one message a tick)."""
        if self._sub_applied is None:
            return  # queued before the subscription went
        self.watch.seen(interface.APPLIED_VOLTAGE)
        parsed = self.wire.read_volts(data)
        fields = parse_label(parsed[0]) if parsed else {}
        tick = stamp_field(fields, "tick_ns")
        self.check_period(interface.APPLIED_VOLTAGE, tick)
        self._send(self.schedule.applied(tick, stamp_field(fields, "start_ns")))
        if self.schedule.started and self.periods.decided(interface.APPLIED_VOLTAGE):
            self.destroy_subscription(self._sub_applied)
            self._sub_applied = None
            self.watch.forget(interface.APPLIED_VOLTAGE)

    # --- lockstep -----------------------------------------------------------------------------
    def _look(self):
        for data, _ in self.states.take():
            self.watch.seen(interface.JOINT_STATES)
            sample = self.wire.read_joint_state(data)
            if sample is None:
                continue
            self.check_period(interface.JOINT_STATES, sample[0])
            batch = self.schedule.state(sample[0])
            if batch is REPEAT:  # a repeated sample (lockstep start-up): answer again
                for out in self._last_msgs:
                    self.pub.publish(out)
            else:
                self._send(batch)

    # --- both ---------------------------------------------------------------------------------
    def _send(self, batch):
        if not batch:
            return
        self.republish_config_once()
        self._last_msgs = [self.wire.reference_bytes(stamp, ref) for stamp, ref in batch]
        for out in self._last_msgs:
            self.pub.publish(out)


def main() -> int:
    return run(TrajectoryNode, "dd2lm_trajectory_node")


if __name__ == "__main__":
    sys.exit(main())
