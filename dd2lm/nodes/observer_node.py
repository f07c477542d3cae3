"""``dd2lm_observer_node``: the nonlinear observer on the measured state and applied volts.

Decode -> core -> publish: :class:`dd2lm_control.cores.observer_steps.ObserverSteps`
runs :class:`dd2lm_control.observer.Observer` exactly as the offline loop
does — the estimate used at sample k+1 is the observer advanced over one
period T from sample k with the measurement at k and the armature voltage
the amplifiers apply from tick k on (``applied_voltage``, the monitors read
after tick k's output) — as soon as ``joint_states`` and ``applied_voltage``
of tick k have both arrived, and the node publishes it on
``observed_joint_states`` stamped t_k + T: it is waiting for the controller
when sample k+1 comes, off the loop's critical path. (The first sample's
start estimate, missed ticks bridged with held inputs and repeated samples
are the core's job.)

States that come at another period than the node's ``rate_hz`` are reported
in its log and on /diagnostics (:mod:`dd2lm_control.cores.input_period`).

Only ``applied_voltage``, which the hardware node publishes right after
``joint_states``, wakes the node; the state is taken from its inbox then
(:mod:`dd2lm.ros.inbox`), and in lockstep, while a voltage waits for its
state, every ``inbox.RETRY`` s.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass

from dd2lm.ros.matched import MatchedPublisher
from dd2lm.ros.parameters import (InputTimeout, Lockstep, ModelFile, SampleRate, WaitForReaders, arm_group,
                                  declare, declare_in_force, not_given, on_set)
from dd2lm.ros.runtime import NodeExit, run, stack_node_base
from dd2lm.ros.scheduling import Scheduling
from dd2lm.ros.trace import StageTrace
from dd2lm.ros.wire import JointWire
from dd2lm_control import interface
from dd2lm_control.cores import REPEAT
from dd2lm_control.cores.input_period import PeriodWatch
from dd2lm_control.cores.observer_steps import ObserverSteps
from dd2lm_control.interface import parse_label, stamp_field
from dd2lm_control.observer import FORMS, FRICTIONS, INTEGRATORS
from dd2lm_control.observer.form import SMOOTH_WIDTH
from dd2lm_sim.params import Params
from dd2lm_sim.schema import choice, number, numbers, text

NAME = interface.OBSERVER_NODE


@dataclass(frozen=True, kw_only=True)
class ObserverParameters(Scheduling, InputTimeout, SampleRate, Lockstep, ModelFile, WaitForReaders):
    form: str = choice("observer model: the generated bond-graph form or the thesis's appendix B "
                       "transcription", FORMS, default="bondgraph")
    poles: tuple = numbers("observer error poles (eq 5.26), one per state (2 per joint) or one for "
                           "every state (not given: -10 for every state)", "1/s", -1e4, -1e-6, default=(-10.0, -10.0, -10.0, -10.0))
    outputs: str = text("fed-back outputs, comma separated (thj, wj, waj of joint j; not given: "
                        "the DD2lm's th1,th2,w1, on another arm every joint angle)", default="th1,th2,w1")
    integrator: str = choice("integration per sample", INTEGRATORS, default="euler")
    model_friction: str = choice("friction law in the observer model (smooth: the stiction law's "
                                 "levels with a tanh zero crossing)", FRICTIONS, default="viscous")
    friction_width: float = number("zero-crossing width of the smooth friction law", "rad/s", 1e-6, 100.0,
                                   default=SMOOTH_WIDTH)
    arm: Params = arm_group()


#: sized by the arm: not given, they are the observer's own defaults for it (:func:`build_observer`)
ARM_SIZED = ("poles", "outputs")


def build_observer(p: ObserverParameters, defaulted: frozenset[str] = frozenset()):
    """The observer of the node's parameters; those of :data:`ARM_SIZED` named in ``defaulted``
    (not given) are the observer's defaults for the arm (the DD2lm's: the schema's; another
    arm: −10 /s for every state, every joint angle fed back)."""
    from dd2lm_control.observer import Observer, observer_form

    form = observer_form(p.arm, p.form, p.model_friction, model_file=p.model_path,
                         width=p.friction_width)
    poles = None if "poles" in defaulted else p.poles
    outputs = None if "outputs" in defaulted else p.outputs
    return Observer(form, poles=poles, outputs=outputs, integrator=p.integrator)


def in_force(observer, names) -> dict:
    """The values ``observer`` runs with of the parameters ``names`` (of :data:`ARM_SIZED`)."""
    values = {"poles": tuple(float(x) for x in observer.gain.requested),  # (the defaults are real)
              "outputs": ",".join(observer.gain.outputs)}
    return {name: values[name] for name in names}


class ObserverNode(stack_node_base()):
    PARAMETERS = ObserverParameters

    def __init__(self, argv):
        super().__init__(NAME, namespace=interface.NAMESPACE)
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from dd2lm.ros import qos
        from dd2lm.ros.inbox import retry_timer
        from dd2lm.ros.watchdog import attach

        defaulted = not_given(self, ARM_SIZED)
        self.params = p = declare(self, self.PARAMETERS, argv, later=defaulted)
        self.trace = StageTrace(NAME)  # (off unless DD2LM_TRACE_DIR is set)
        try:
            observer = build_observer(p, defaulted)
        except ValueError as exc:
            raise NodeExit(f"{self.get_fully_qualified_name()}: observer: {exc}") from exc
        self.params = p = declare_in_force(self, in_force(observer, defaulted))
        on_set(self)
        self.publish_config()
        self.lockstep = p.lockstep
        self.wire = JointWire(p.joint_names())
        self.steps = ObserverSteps(observer, int(round(1e9 / p.rate_hz)))
        self.periods = PeriodWatch(self.steps.period_ns, (interface.JOINT_STATES,))
        self._last_msgs: list = []
        sub_qos = qos.profile(interface.control_qos(p.lockstep))
        self.pub = MatchedPublisher(self.create_publisher(JointState, interface.OBSERVED_JOINT_STATES,
                                                          qos.profile(interface.publisher_qos())),
                                    p.wait_for_subscribers)
        self.create_subscription(Float64MultiArray, interface.APPLIED_VOLTAGE, self._on_applied, sub_qos,
                                 raw=True)
        self.states = self.inbox().subscribe(JointState, interface.JOINT_STATES, sub_qos)
        self._retry = retry_timer(self, self._look_again)  # lockstep: a voltage waits for it
        self.watch = attach(self, (interface.JOINT_STATES, interface.APPLIED_VOLTAGE), p.input_timeout,
                            periods=self.periods)

    def _collect(self):
        for data, _ in self.states.take():
            self._on_state(data)

    def _look_again(self):
        self._collect()
        self._publish(self.steps.step())
        if not self.steps.waiting:
            self._retry.cancel()

    def _on_applied(self, data: bytes):
        woke = time.time_ns() if self.trace.enabled else None
        self._collect()
        self.watch.seen(interface.APPLIED_VOLTAGE)
        parsed = self.wire.read_volts(data)
        if parsed is None:
            return
        tick = stamp_field(parse_label(parsed[0]), "tick_ns")
        self.trace.mark("obs_wake", tick, woke)
        estimates = self.steps.applied(tick, parsed[1])
        if estimates is None:
            return
        self._publish(estimates)
        self.trace.mark("obs_out", tick)
        if self.lockstep and self.steps.waiting:
            self._retry.reset()  # its state has not come yet

    def _on_state(self, data: bytes):
        self.watch.seen(interface.JOINT_STATES)
        sample = self.wire.read_joint_state(data)
        if sample is None:
            return
        self.check_period(interface.JOINT_STATES, sample[0])
        if self.steps.state(*sample) is REPEAT:
            for out in self._last_msgs:  # a repeated sample (lockstep start-up): answer again
                self.pub.publish(out)

    def _publish(self, estimates):
        if not estimates:
            return
        self.republish_config_once()
        self._last_msgs = [self.wire.joint_state_bytes(stamp, e.q, e.v) for stamp, e in estimates]
        for out in self._last_msgs:
            self.pub.publish(out)


def main() -> int:
    return run(ObserverNode, "dd2lm_observer_node")


if __name__ == "__main__":
    sys.exit(main())
