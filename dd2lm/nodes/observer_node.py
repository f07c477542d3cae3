"""``dd2lm_observer_node``: the nonlinear observer on the measured state and applied volts.

It wraps :class:`dd2lm_control.observer.Observer` exactly as the offline loop
does: the estimate used at sample k+1 is the observer advanced over one
period T from sample k with the measurement at k and the voltage the DAQ
applies from tick k on. Both are known at tick k, so the node computes that
estimate as soon as ``joint_states`` and ``applied_voltage`` of tick k have
arrived and publishes it on ``observed_joint_states`` stamped t_k + T: it is
waiting for the controller when sample k+1 comes, off the loop's critical
path. Only ``applied_voltage``, which the hardware node publishes right after
``joint_states``, wakes the node; the state is taken from its inbox then
(:mod:`dd2lm.ros.inbox`), and in lockstep, while a voltage waits
for its state, every ``inbox.RETRY`` s. The estimate starts at the first measured
angles, at rest, and is also published for the first sample itself. Ticks whose data never arrived (a
loaded machine, best-effort delivery) are bridged with the last inputs held.
"""
from __future__ import annotations

import sys

import numpy as np

from dd2lm.ros import scheduling
from dd2lm.ros.parameters import Spec, arm_params, arm_specs, declare, on_set_validator
from dd2lm.ros.runtime import NodeExit, run, stack_node_base
from dd2lm_control import interface

NAME = interface.OBSERVER_NODE
MAX_BRIDGE = 100  # most missed ticks bridged at once
KEEP = 64  # states kept waiting for their voltage


def specs() -> list[Spec]:
    from dd2lm_control.observer import FORMS, INTEGRATORS
    return [
        Spec("form", "bondgraph", "observer model: the generated bond-graph form or the "
             "thesis's appendix B transcription", choices=FORMS, read_only=True),
        Spec("poles", [-10.0, -10.0, -10.0, -10.0], "observer error poles (eq 5.26)", "1/s",
             -1e4, -1e-6, length=4, read_only=True),
        Spec("outputs", "th1,th2,w1", "fed-back outputs, comma separated (th1, th2, w1, w2, "
             "wa1, wa2)", read_only=True),
        Spec("integrator", "euler", "integration per sample", choices=INTEGRATORS, read_only=True),
        Spec("model_friction", "viscous", "friction law in the observer model",
             choices=("none", "viscous", "stiction"), read_only=True),
        Spec("rate_hz", 1000.0, "sample rate of the hardware node's clock", "Hz", 1.0, 10000.0,
             read_only=True),
        Spec("input_timeout", 0.1, "report an input stale on /diagnostics after this long "
             "without a message", "s", 0.001, 60.0, read_only=True),
        Spec("lockstep", False, "reliable subscriptions for a lockstep run", read_only=True),
    ]


class ObserverNode(stack_node_base()):
    def __init__(self, argv):
        super().__init__(NAME, namespace=interface.NAMESPACE)
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from dd2lm.ros import qos
        from dd2lm.ros.inbox import retry_timer
        from dd2lm_control.observer import Observer, observer_form

        own = specs()
        self.p = p = declare(self, own + arm_specs() + scheduling.specs(), argv)
        on_set_validator(self, own)
        params = arm_params(p, self.get_fully_qualified_name())
        try:
            self.observer = Observer(observer_form(params, p["form"], p["model_friction"]),
                                     poles=p["poles"], outputs=p["outputs"],
                                     integrator=p["integrator"])
        except ValueError as exc:
            raise NodeExit(f"{self.get_fully_qualified_name()}: observer: {exc}") from exc
        self.publish_config(p)
        self.period_ns = int(round(1e9 / p["rate_hz"]))
        sub_qos = qos.profile(interface.control_qos(p["lockstep"]))
        self.pub = self.create_publisher(JointState, interface.OBSERVED_JOINT_STATES, qos.profile(interface.publisher_qos()))
        self.create_subscription(Float64MultiArray, interface.APPLIED_VOLTAGE, self._on_applied, sub_qos,
                                 raw=True)
        self.states = self.inbox().subscribe(JointState, interface.JOINT_STATES, sub_qos)
        self._retry = retry_timer(self, self._look_again)  # lockstep: a voltage waits for it
        from dd2lm.ros.watchdog import attach
        self.watch = attach(self, (interface.JOINT_STATES, interface.APPLIED_VOLTAGE), p["input_timeout"])
        self._states: dict = {}  # stamp -> measured, waiting for their applied voltage
        self._applied = None   # (tick, volts) waiting for its state
        self._done = -1        # stamp of the last tick processed
        self._last_msgs: list = []
        self._inputs = None    # (measured, volts) of the last tick processed
        self.bridged = 0       # ticks advanced over with held inputs

    def _collect(self):
        for data, _ in self.states.take():
            self._on_state(data)

    def _look_again(self):
        self._collect()
        self._try()
        if self._applied is None:
            self._retry.cancel()

    def _on_applied(self, data: bytes):
        from dd2lm.ros.wire import read_volts
        from dd2lm_control.interface import parse_label, stamp_field

        self._collect()
        self.watch.seen(interface.APPLIED_VOLTAGE)
        parsed = read_volts(data)
        if parsed is None:
            return
        tick = stamp_field(parse_label(parsed[0]), "tick_ns")
        volts = np.array(parsed[1], float)
        if tick is None or volts.shape != (2,) or not np.all(np.isfinite(volts)) or tick <= self._done:
            return
        self._applied = (tick, volts)  # (a voltage still waiting for its state is passed over)
        self._try()
        if self.p["lockstep"] and self._applied is not None:
            self._retry.reset()  # its state has not come yet

    def _on_state(self, data: bytes):
        from dd2lm.ros.wire import read_joint_state

        self.watch.seen(interface.JOINT_STATES)
        sample = read_joint_state(data)
        if sample is None:
            return
        stamp, measured = sample
        if stamp <= self._done:
            if stamp == self._done:  # a repeated sample (lockstep start-up): answer again
                for out in self._last_msgs:
                    self.pub.publish(out)
            return
        self._states[stamp] = measured
        while len(self._states) > KEEP:
            del self._states[next(iter(self._states))]

    def _try(self):
        """Advance once the state and the applied voltage of the same tick are both in."""
        from dd2lm.ros.wire import joint_state_bytes

        if self._applied is None or self._applied[0] not in self._states:
            return
        stamp, volts = self._applied
        measured = self._states.pop(stamp)
        for older in [k for k in self._states if k < stamp]:
            del self._states[older]  # their voltage never came: bridged below
        self._applied = None
        self._last_msgs = []
        if self._done < 0:
            self.republish_config_once()
            self.observer.reset(measured.q, np.zeros(2))
            first = self.observer.estimate()
            self._last_msgs.append(joint_state_bytes(stamp, first.q, first.v))
        else:
            # Ticks whose sample or voltage never arrived: advance over them with the
            # last inputs held, so the estimate keeps pace with the arm.
            missed = min(round((stamp - self._done) / self.period_ns) - 1, MAX_BRIDGE)
            for _ in range(max(0, missed)):
                self.observer.update(self.period_ns * 1e-9, *self._inputs)
            self.bridged += max(0, missed)
        estimate = self.observer.update(self.period_ns * 1e-9, measured, volts)
        self._inputs = (measured, volts)
        self._last_msgs.append(joint_state_bytes(stamp + self.period_ns, estimate.q, estimate.v))
        self._done = stamp
        for out in self._last_msgs:
            self.pub.publish(out)


def main() -> int:
    return run(ObserverNode, "dd2lm_observer_node")


if __name__ == "__main__":
    sys.exit(main())
