"""``dd2lm_controller_node``: the control law, one command per state.

Decode -> core -> publish. The measured ``joint_states`` sample is paired
with the ``reference`` and (``velocity_source: observed``) the observer's
estimate of the same sample slot by :class:`dd2lm_control.cores.slots.SlotMatcher`
(the lockstep and real-time policies, stand-ins, late and repeated samples
are its job); the feedback velocity comes from
:class:`dd2lm_control.cores.feedback.FeedbackVelocity`; the four laws run
inside one :class:`dd2lm_control.controllers.BumplessSwitch`, so setting
``controller`` on the running node changes law without a voltage step (an
unknown name is refused by the parameter callback). The command goes out on
``voltage_command`` at once, labelled with the state's stamp
(:mod:`dd2lm_control.interface`). Without states (the hardware node died)
it sends nothing, and it reports its stale inputs and the matcher's
counters on /diagnostics (:mod:`dd2lm.ros.watchdog`), and when the states or
references come at another period than its own ``rate_hz``, it says so there
and in its log (:mod:`dd2lm_control.cores.input_period`).

Only ``joint_states`` wakes the node; the references and estimates,
published a tick ahead, are taken from its inbox (:mod:`dd2lm.ros.inbox`)
when a state comes, and in lockstep, while a state waits for a reference,
every ``inbox.RETRY`` s. In lockstep the estimate wakes the node too: it is
often the last input of a step to come, and a state that looked for it
every RETRY waited up to RETRY longer than needed, waking the node for
nothing meanwhile.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, fields, make_dataclass

from dd2lm.ros.matched import MatchedPublisher
from dd2lm.ros.parameters import (InputTimeout, Lockstep, ModelFile, SampleRate, WaitForReaders, arm_group,
                                  declare, declare_in_force, not_given, on_set)
from dd2lm.ros.runtime import NodeExit, run, stack_node_base
from dd2lm.ros.scheduling import Scheduling
from dd2lm.ros.trace import StageTrace
from dd2lm.ros.wire import JointWire
from dd2lm_control import interface
from dd2lm_control.controllers import CONTROLLERS
from dd2lm_control.cores import REPEAT
from dd2lm_control.cores.feedback import VELOCITY_SOURCES, FeedbackVelocity
from dd2lm_control.cores.input_period import PeriodWatch
from dd2lm_control.cores.slots import SlotMatcher
from dd2lm_control.interface import format_label
from dd2lm_sim.arm_model import BACKENDS
from dd2lm_sim.friction import FRICTION_MODELS
from dd2lm_sim.params import Params
from dd2lm_sim.schema import choice, flag, group, integer, number, numbers
from dd2lm_sim.signals import JointState

NAME = interface.CONTROLLER_NODE
#: default of cross_check_every: one evaluation (both inverse models) is ~18 µs of CPU
#: (bench.model_check_cost), so one per 10 samples is ~0.2 % of a 1 kHz tick (target < 5 %);
#: it runs after the command is published, off the command's path
CROSS_CHECK_EVERY = 10
TOPIC = {"state": interface.JOINT_STATES, "ref": interface.REFERENCE, "observed": interface.OBSERVED_JOINT_STATES}


def _gains(name: str, law) -> type:
    """The schema of one law's gains ``<law>.kp``, ``<law>.kv``, defaults and units from its class."""
    kp_unit, kv_unit = law.gain_units
    gains = [
        ("kp", tuple, numbers(f"{name}: position gains, one per joint or one for all (not given: "
                              "the law's default for the arm, the DD2lm's table on the DD2lm)", kp_unit, 0.0, 1e6, default=law.defaults["kp"])),
        ("kv", tuple, numbers(f"{name}: velocity gains, one per joint or one for all", kv_unit,
                              0.0, 1e6, default=law.defaults["kv"])),
    ]
    if hasattr(law, "integral_units"):  # the model-based laws: integral action with anti-windup
        ki_unit, i_unit = law.integral_units
        gains += [
            ("ki", tuple, numbers(f"{name}: integral gains on the position error, one per joint or "
                                  "one for all; 0 is none", ki_unit, 0.0, 1e6, default=(0.0, 0.0))),
            ("i_max", tuple, numbers(f"{name}: bound of the integral term (anti-windup clamp), one "
                                     "per joint or one for all", i_unit, 0.0, 1e6,
                                     default=(law.default_i_max,) * 2)),
        ]
    return make_dataclass(f"{law.__name__}Gains", gains, frozen=True)


#: Every law of :data:`dd2lm_control.controllers.CONTROLLERS` with its gains.
LawGains = make_dataclass("LawGains", [(name, g, group(g)) for name, g in
                                       ((n, _gains(n, law)) for n, (_, law) in CONTROLLERS.items())],
                          frozen=True)


@dataclass(frozen=True, kw_only=True)
class ControllerParameters(Scheduling, InputTimeout, SampleRate, Lockstep, ModelFile, WaitForReaders):
    controller: str = choice("control law; may be changed while running (bumpless)", CONTROLLERS,
                             default="independent_joint", read_only=False)
    model_backend: str = choice("inverse model of the model-based laws", BACKENDS, default="bondgraph")
    velocity_source: str = choice("where the feedback velocity comes from", VELOCITY_SOURCES,
                                  default="measured")
    velocity_filter_hz: float = number("Butterworth low-pass cut-off on the feedback velocity; "
                                       "0 is no filter", "Hz", 0.0, 5000.0, default=0.0)
    model_friction: str = choice("friction law in the inverse model", FRICTION_MODELS, default="viscous")
    coulomb_compensation: bool = flag("model-based laws add the Coulomb levels f1/f2 on the desired "
                                      "velocity's sign (and B for b)", default=False)
    coulomb_width: float = number("zero-crossing width of the Coulomb compensation", "rad/s", 1e-6, 100.0,
                                  default=0.05)
    cross_check_every: int = integer("evaluate the other backend's inverse model every N samples and "
                                     "report the largest torque discrepancy on /diagnostics; 0 is off",
                                     "samples", 0, 1000000, default=CROSS_CHECK_EVERY)
    cross_check_threshold: float = number("torque discrepancy between the two inverse models above which "
                                          "/diagnostics says ERROR", "N*m", 1e-12, 1e3, default=1e-6,
                                          lo_open=True)
    blend: float = number("time constant of the bumpless switch's decaying offset", "s", 1e-4, 100.0,
                          default=0.2)
    v_max: float = number("controller output clamp", "V", 0.1, 1000.0, default=24.0)
    gains: LawGains = group(LawGains, flatten=True)
    arm: Params = arm_group()


#: every law's gains (``<law>.kp``, ``<law>.kv``, ``<law>.ki``, ``<law>.i_max``): sized by the
#: arm, so a gain not given is the law's own default for the arm (:func:`build_switch`)
GAINS = tuple(f"{law.name}.{gain.name}" for law in fields(LawGains) for gain in fields(law.type))


def build_switch(p: ControllerParameters, log=None, defaulted: frozenset[str] = frozenset()):
    """The laws on one arm model behind a BumplessSwitch, the active one named by ``controller``.

    A gain is one number or one per joint of the model (else a ValueError names it). A gain
    named in ``defaulted`` (of :data:`GAINS`: not given) is the law's own default for the arm,
    the DD2lm's tables on the DD2lm; a law that has none for another arm and was given none is
    left out of the switch (said to ``log``) unless it is the active one, which then fails
    naming the gains to give.
    """
    from dd2lm_control.controllers import BumplessSwitch, make_controller
    from dd2lm_sim.arm_model import build_arm_model

    model = build_arm_model(p.arm, backend=p.model_backend, model_file=p.model_path)
    laws = {}
    for name in CONTROLLERS:
        gains = getattr(p.gains, name)
        given = {k: getattr(gains, k) for k in ("kp", "kv", "ki", "i_max")
                 if hasattr(gains, k) and f"{name}.{k}" not in defaulted}
        for key, value in given.items():
            if len(value) not in (1, model.n_joints):
                raise ValueError(f"parameter '{name}.{key}' = {list(value)} is invalid (length "
                                 f"{len(value)}): must be one number or a list of "
                                 f"{model.n_joints}, one per joint of the model")
        extra = {k: v for k, v in given.items() if k in ("ki", "i_max")}
        if hasattr(gains, "ki"):
            extra.update(friction=p.model_friction, coulomb=p.coulomb_compensation,
                         coulomb_width=p.coulomb_width)
        try:
            laws[name] = make_controller(name, model, kp=given.get("kp"), kv=given.get("kv"),
                                         v_max=p.v_max, **extra)
        except ValueError as exc:
            if name == p.controller or any(k in given for k in ("kp", "kv")):
                raise
            if log is not None:  # no gains for this arm, none given: not switchable to
                log(f"{name} left out: {exc}")
    return BumplessSwitch(laws, p.controller, blend=p.blend)


def gains_in_force(switch, names) -> dict[str, tuple[float, ...]]:
    """The values the switch's laws run with of the gain parameters ``names`` (``<law>.kp``,
    ...; none for a law left out of the switch)."""
    out = {}
    for name in names:
        law, key = name.split(".")
        if law in switch.controllers:
            out[name] = tuple(float(x) for x in getattr(switch.controllers[law], key))
    return out


def build_cross_check(p: ControllerParameters, model, log=None):
    """The run-time cross-check of ``model`` (the laws' ArmModel) against the other backend
    (off for another model file than the DD2lm's: Pinocchio's model is built from the DD2lm's
    parameters; said to ``log``)."""
    from dd2lm_control.cores.model_check import OTHER, ModelCrossCheck
    from dd2lm_sim.arm_model import build_arm_model

    every = p.cross_check_every
    if every and p.model_path is not None:
        if log is not None:
            log(f"cross_check_every = {every}: off for model_file {p.model_file} (the pinocchio "
                "backend builds the DD2lm)")
        every = 0
    other = build_arm_model(p.arm, backend=OTHER[p.model_backend]) if every else None
    return ModelCrossCheck(model, other, every, p.cross_check_threshold, p.model_friction
                           if p.model_friction != "stiction" else "viscous")


class ControllerNode(stack_node_base()):
    PARAMETERS = ControllerParameters

    def __init__(self, argv):
        super().__init__(NAME, namespace=interface.NAMESPACE)
        from sensor_msgs.msg import JointState as JointStateMsg
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        from dd2lm.ros import qos
        from dd2lm.ros.inbox import retry_timer
        from dd2lm.ros.watchdog import attach

        defaulted = not_given(self, GAINS)
        self.params = p = declare(self, self.PARAMETERS, argv, later=defaulted)
        self.trace = StageTrace(NAME)  # (off unless DD2LM_TRACE_DIR is set)
        try:
            self.switch = build_switch(p, self.get_logger().info, defaulted)
            self.params = p = declare_in_force(self, gains_in_force(self.switch, defaulted))
            model = next(iter(self.switch.controllers.values())).model
            self.cross_check = build_cross_check(p, model, self.get_logger().warning)
            self.wire = JointWire(model.joint_names)
            self.velocity = FeedbackVelocity(p.velocity_source, p.velocity_filter_hz, p.rate_hz)
        except ValueError as exc:
            raise NodeExit(f"{self.get_fully_qualified_name()}: {exc}") from exc
        on_set(self, self._set)
        self.publish_config()
        self.lockstep = p.lockstep
        self.matcher = SlotMatcher(int(round(1e9 / p.rate_hz)), p.lockstep,
                                   observed=p.velocity_source == "observed")
        self.periods = PeriodWatch(self.matcher.period_ns, (interface.JOINT_STATES, interface.REFERENCE))
        self._last_msg = None
        self.pub = MatchedPublisher(self.create_publisher(Float64MultiArray, interface.VOLTAGE_COMMAND,
                                                          qos.profile(interface.publisher_qos())),
                                    p.wait_for_subscribers)
        # Woken by joint_states only; the reference and the estimate, published ahead,
        # are taken from the inbox when a state comes (:mod:`.inbox`).
        self.create_subscription(JointStateMsg, interface.JOINT_STATES, self._on_state,
                                 qos.profile(interface.control_qos(p.lockstep, newest_only=True)), raw=True)
        inbox = self.inbox()
        self.boxes = {"ref": inbox.subscribe(
            JointTrajectory, interface.REFERENCE,
            qos.profile(interface.control_qos(p.lockstep, depth=4 * interface.REFERENCE_BURST)))}
        if "observed" in self.matcher.streams and p.lockstep:
            # Lockstep: the estimate is often the last input of a step to come, and
            # a state waiting for it would otherwise be looked at again every RETRY.
            self.create_subscription(JointStateMsg, interface.OBSERVED_JOINT_STATES, self._on_estimate,
                                     qos.profile(interface.control_qos(True)), raw=True)
        elif "observed" in self.matcher.streams:
            self.boxes["observed"] = inbox.subscribe(JointStateMsg, interface.OBSERVED_JOINT_STATES,
                                                     qos.profile(interface.control_qos(False)))
        self._retry = retry_timer(self, self._look_again)  # lockstep: a state waits for them
        self.watch = attach(self, (TOPIC[s] for s in self.matcher.streams), p.input_timeout,
                            counters=self.matcher.counters, periods=self.periods)
        self._check_level = None
        if self.cross_check.every:
            from diagnostic_msgs.msg import DiagnosticArray
            from rclpy.clock import Clock, ClockType
            self.pub_diag = self.create_publisher(DiagnosticArray, interface.DIAGNOSTICS,
                                                  qos.profile(interface.diagnostics_qos()))
            self.create_timer(1.0, self._report_check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _report_check(self):
        """The cross-check's status ``<node>: model cross-check`` on /diagnostics."""
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        r = self.cross_check.report()
        self._check_level = r.level
        level = DiagnosticStatus.ERROR if r.level == "ERROR" else DiagnosticStatus.OK
        status = DiagnosticStatus(level=level, name=f"{self.get_name()}: model cross-check", message=r.message,
                                  values=[KeyValue(key=k, value=v) for k, v in r.values.items()])
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(msg)
        if level == DiagnosticStatus.ERROR:
            self.get_logger().error(r.message, throttle_duration_sec=10.0)

    def _set(self, new: ControllerParameters, changed: set[str]) -> None:
        if "controller" in changed:
            self.switch.switch(new.controller)
            self.get_logger().info(f"controller switched to {new.controller}")

    def _on_state(self, data: bytes):
        woke = time.time_ns() if self.trace.enabled else None
        self._collect()
        self._arrive("state", data, woke)
        if self.lockstep and self.matcher.lacks(self.boxes):
            self._retry.reset()

    def _on_estimate(self, data: bytes):
        self._collect()
        self._arrive("observed", data)

    def _collect(self):
        """Take the references and estimates that came since the last look."""
        for stream, box in self.boxes.items():
            for data, _ in box.take():
                self._arrive(stream, data)

    def _look_again(self):
        self._collect()
        if not self.matcher.lacks(self.boxes):
            self._retry.cancel()

    def _arrive(self, stream: str, data: bytes, woke: int | None = None):
        self.watch.seen(TOPIC[stream])
        sample = (self.wire.read_reference if stream == "ref" else self.wire.read_joint_state)(data)
        if sample is None:
            return  # malformed: dropped before it can set the slot origin
        if woke is not None:
            self.trace.mark("ctl_wake", sample[0], woke)
        if stream != "observed":  # (the estimates follow the states' ticks)
            self.check_period(TOPIC[stream], sample[0])
        match = self.matcher.arrive(stream, *sample)
        if match is None:
            return
        if match is REPEAT:
            self.pub.publish(self._last_msg)  # a repeated sample: answer again
            return
        self.republish_config_once()
        v = self.velocity(match.stamp, match.state, match.observed)
        u = self.switch.update(match.t, JointState(match.state.q, v), match.ref)
        self._last_msg = self.wire.volts_bytes(u, format_label(state_stamp_ns=match.stamp))
        self.trace.mark("ctl_out", match.stamp)  # (the publish is the hop's)
        self.pub.publish(self._last_msg)
        # after the command is out: the other model's torque at this sample, every N samples
        if self.cross_check.sample(match.state.q, v, match.ref.a) is not None \
                and self.cross_check.level != self._check_level:
            self._report_check()   # a new level is said at once


def main() -> int:
    return run(ControllerNode, "dd2lm_controller_node")


if __name__ == "__main__":
    sys.exit(main())
