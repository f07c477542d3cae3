"""``dd2lm_observer_node``: the nonlinear observer on the measured state and applied volts.

It wraps :class:`dd2lm_control.observer.Observer` exactly as the offline loop
does: the estimate published for the sample at t_k comes from the data up to
t_{k-1} (the observer advanced over [t_{k-1}, t_k] with the measurement at
t_{k-1} and the voltage the DAQ applied over that interval), so the estimate
is ready as soon as the sample arrives. Published on
``observed_joint_states`` with the sample's stamp. The estimate starts at the
first measured angles, at rest.
"""
from __future__ import annotations

import sys
from collections import OrderedDict

import numpy as np

from .parameters import Spec, arm_params, arm_specs, declare, on_set_validator
from .runtime import NodeExit, run, stack_node_base

NAME = "dd2lm_observer"
KEEP = 64  # applied voltages remembered, by tick


def specs() -> list[Spec]:
    from ..observer import FORMS, INTEGRATORS
    return [
        Spec("form", "appendix-b", "observer model: the generated bond-graph form or the "
             "thesis's appendix B transcription", choices=FORMS, read_only=True),
        Spec("poles", [-10.0, -10.0, -10.0, -10.0], "observer error poles (eq 5.26)", "1/s",
             -1e4, -1e-6, length=4, read_only=True),
        Spec("outputs", "th1,th2,w1", "fed-back outputs, comma separated (th1, th2, w1, w2, "
             "wa1, wa2)", read_only=True),
        Spec("integrator", "euler", "integration per sample", choices=INTEGRATORS, read_only=True),
        Spec("model_friction", "viscous", "friction law in the observer model",
             choices=("none", "viscous", "stiction"), read_only=True),
        Spec("lockstep", False, "reliable subscriptions for a lockstep run", read_only=True),
    ]


class ObserverNode(stack_node_base()):
    def __init__(self, argv):
        super().__init__(NAME, namespace="/dd2lm")
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from ..observer import Observer
        from . import qos

        own = specs()
        self.p = p = declare(self, own + arm_specs(), argv)
        on_set_validator(self, own)
        params = arm_params(p, self.get_fully_qualified_name())
        try:
            self.observer = Observer(params, poles=p["poles"], outputs=p["outputs"],
                                     integrator=p["integrator"], form=p["form"],
                                     friction=p["model_friction"])
        except ValueError as exc:
            raise NodeExit(f"{self.get_fully_qualified_name()}: observer: {exc}") from exc
        self.publish_config(p)
        sub_qos = qos.control_subscriber(p["lockstep"])
        self.pub = self.create_publisher(JointState, "observed_joint_states", qos.publisher())
        self.create_subscription(Float64MultiArray, "applied_voltage", self._on_applied, sub_qos)
        self.create_subscription(JointState, "joint_states", self._on_state, sub_qos)
        self.applied: OrderedDict[int, np.ndarray] = OrderedDict()
        self.missing_applied = 0
        self._prev = None  # (stamp, measured JointState)
        self._last_msg = None

    def _on_applied(self, msg):
        from ..stack.provenance import parse_label, stamp_field
        from .messages import label_of

        tick = stamp_field(parse_label(label_of(msg)), "tick_ns")
        if tick is None or len(msg.data) != 2:
            return
        self.applied[tick] = np.array(msg.data, float)
        while len(self.applied) > KEEP:
            self.applied.popitem(last=False)

    def _voltage_over(self, start: int) -> np.ndarray:
        """The voltage applied from tick ``start`` on (the latest one not after it if it is missing)."""
        u = self.applied.get(start)
        if u is not None:
            return u
        self.missing_applied += 1
        earlier = [t for t in self.applied if t <= start]
        return self.applied[max(earlier)] if earlier else np.zeros(2)

    def _on_state(self, msg):
        from .messages import joint_state_from, joint_state_msg, stamp_ns

        stamp = stamp_ns(msg)
        measured = joint_state_from(msg)
        if measured is None:
            return
        if self._prev is not None and stamp <= self._prev[0]:
            if stamp == self._prev[0] and self._last_msg is not None:
                self.pub.publish(self._last_msg)  # a repeated sample: answer again
            return
        if self._prev is None:
            self.observer.reset(measured.q, np.zeros(2))
            estimate = self.observer.estimate()
        else:
            t_prev, y_prev = self._prev
            estimate = self.observer.update((stamp - t_prev) * 1e-9, y_prev,
                                            self._voltage_over(t_prev))
        self._prev = (stamp, measured)
        self._last_msg = joint_state_msg(stamp, estimate.q, estimate.v)
        self.pub.publish(self._last_msg)


def main() -> int:
    return run(ObserverNode, "dd2lm_observer_node")


if __name__ == "__main__":
    sys.exit(main())
