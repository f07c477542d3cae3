"""``dd2lm_controller_node``: the control law, one command per state.

Without states (the hardware node died) it sends nothing, and it reports
its stale inputs on /diagnostics (:mod:`dd2lm.ros.watchdog`).

It pairs the measured ``joint_states`` sample with the ``reference`` and
(``velocity_source: observed``) the observer's estimate for the same sample
slot — those two are published a tick ahead, stamped t_k + T, so they are
usually waiting when the sample comes — and publishes ``voltage_command`` at
once, labelled with the state's stamp (:mod:`dd2lm_control.interface`).
Only ``joint_states`` wakes the node; the references and estimates are taken
from its inbox (:mod:`dd2lm.ros.inbox`) when a state comes, and in
lockstep, while a state waits for a reference, every ``inbox.RETRY`` s. In
lockstep the estimate wakes the node too: it is often the last input of a
step to come, and a state that looked for it every RETRY waited up to RETRY
longer than needed, waking the node for nothing meanwhile.
Slots are stamps rounded to the sample period from the first stamp seen.
Feedback state:

- ``measured``: potentiometer angles and tachometer velocities;
- ``observed``: measured angles, observed velocities (§5.4.1, as the offline loop);
- ``differentiated``: measured angles, their backward difference.

``velocity_filter_hz`` > 0 runs the velocities through a second-order
Butterworth low-pass (§3.3). All four laws run inside one
:class:`dd2lm_control.controllers.BumplessSwitch`; setting ``controller`` on
the running node changes law without a voltage step, and an unknown name is
rejected by the parameter callback. In lockstep every sample waits for its
own reference and estimate. In real time a sample whose reference or
estimate is late uses the newest earlier one if it is at most
``STALE_SLOTS`` ticks old (a command on a slightly old estimate beats 0 V);
otherwise it gets no command, and the hardware node's timeout then outputs
0 V (so a dead observer or trajectory node stops the arm within
STALE_SLOTS + 3 ticks). A state that a newer one has overtaken is never
commanded.
"""
from __future__ import annotations

import sys
from collections import OrderedDict

import numpy as np

from dd2lm.ros import scheduling
from dd2lm.ros.parameters import Spec, arm_params, arm_specs, declare, on_set_validator
from dd2lm.ros.runtime import NodeExit, run, stack_node_base
from dd2lm_control import interface

NAME = interface.CONTROLLER_NODE
KEEP = 128  # samples of each stream kept while waiting for the others (references come ahead)
STALE_SLOTS = 10  # real time: how old a stand-in reference or estimate may be [ticks]
VELOCITY_SOURCES = ("observed", "measured", "differentiated")
TOPIC = {"state": interface.JOINT_STATES, "ref": interface.REFERENCE, "observed": interface.OBSERVED_JOINT_STATES}


def specs() -> list[Spec]:
    from dd2lm_control.controllers import CONTROLLERS
    out = [
        Spec("controller", "independent_joint", "control law; may be changed while running "
             "(bumpless)", choices=tuple(CONTROLLERS)),
        Spec("model_backend", "bondgraph", "inverse model of the model-based laws",
             choices=("bondgraph", "pinocchio"), read_only=True),
        Spec("velocity_source", "measured", "where the feedback velocity comes from",
             choices=VELOCITY_SOURCES, read_only=True),
        Spec("velocity_filter_hz", 0.0, "Butterworth low-pass cut-off on the feedback "
             "velocity; 0 is no filter", "Hz", 0.0, 5000.0, read_only=True),
        Spec("rate_hz", 1000.0, "sample rate of the hardware node's clock (slots, filter)", "Hz",
             1.0, 10000.0, read_only=True),
        Spec("model_friction", "viscous", "friction law in the inverse model",
             choices=("none", "viscous", "stiction"), read_only=True),
        Spec("blend", 0.2, "time constant of the bumpless switch's decaying offset", "s",
             1e-4, 100.0, read_only=True),
        Spec("v_max", 24.0, "controller output clamp", "V", 0.1, 1000.0, read_only=True),
        Spec("input_timeout", 0.1, "report an input stale on /diagnostics after this long "
             "without a message", "s", 0.001, 60.0, read_only=True),
        Spec("lockstep", False, "reliable subscriptions for a lockstep run", read_only=True),
    ]
    for name, (doc, cls) in CONTROLLERS.items():
        unit = ("1/s^2", "1/s") if name == "computed_torque" else ("V/rad", "V*s/rad")
        out.append(Spec(f"{name}.kp", [float(x) for x in cls.defaults["kp"]],
                        f"{name}: position gains (joint1, joint2)", unit[0], 0.0, 1e6, length=2,
                        read_only=True))
        out.append(Spec(f"{name}.kv", [float(x) for x in cls.defaults["kv"]],
                        f"{name}: velocity gains (joint1, joint2)", unit[1], 0.0, 1e6, length=2,
                        read_only=True))
    return out


def build_switch(p: dict, params):
    """All four laws on one arm model behind a BumplessSwitch, the active one named by ``controller``."""
    from dd2lm_control.controllers import CONTROLLERS, BumplessSwitch, make_controller
    from dd2lm_sim.arm_model import build_arm_model

    model = build_arm_model(params, backend=p["model_backend"])
    laws = {}
    for name in CONTROLLERS:
        extra = {"friction": p["model_friction"]} if name in ("feedforward", "computed_torque") else {}
        laws[name] = make_controller(name, model, kp=p[f"{name}.kp"], kv=p[f"{name}.kv"],
                                     v_max=p["v_max"], **extra)
    return BumplessSwitch(laws, p["controller"], blend=p["blend"])


class ControllerNode(stack_node_base()):
    def __init__(self, argv):
        super().__init__(NAME, namespace=interface.NAMESPACE)
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        from dd2lm.ros import qos
        from dd2lm.ros.inbox import retry_timer
        from dd2lm_control.filters import ButterworthLowPass

        own = specs()
        self.p = p = declare(self, own + arm_specs() + scheduling.specs(), argv)
        params = arm_params(p, self.get_fully_qualified_name())
        try:
            self.switch = build_switch(p, params)
            self.filter = (ButterworthLowPass(p["velocity_filter_hz"], p["rate_hz"])
                           if p["velocity_filter_hz"] > 0 else None)
        except ValueError as exc:
            raise NodeExit(f"{self.get_fully_qualified_name()}: {exc}") from exc
        on_set_validator(self, own, self._set)
        self.publish_config(p)
        self.source = p["velocity_source"]
        self.streams = ("state", "ref") + (("observed",) if self.source == "observed" else ())
        self.pending: dict[str, OrderedDict] = {s: OrderedDict() for s in self.streams}
        self.previous: dict[str, tuple] = {}  # stream -> (slot, sample) last used or passed over
        self._newest_state = -(2**62)
        # sample slots of the states received; commands; those computed with a stand-in
        # reference or estimate; states that had none young enough; states received again
        # after their command (answered again); samples that came after their slot had
        # been commanded. On /diagnostics, with the states left without a command.
        self.counts = dict(states=0, commands=0, stand_in_commands=0, without_stand_in=0,
                           repeated_states=0, late_samples=0)
        self.pub = self.create_publisher(Float64MultiArray, interface.VOLTAGE_COMMAND, qos.profile(interface.publisher_qos()))
        # Woken by joint_states only; the reference and the estimate, published ahead,
        # are taken from the inbox when a state comes (:mod:`.inbox`).
        self.create_subscription(JointState, interface.JOINT_STATES, self._on_state,
                                 qos.profile(interface.control_qos(p["lockstep"], newest_only=True)), raw=True)
        inbox = self.inbox()
        self.boxes = {"ref": inbox.subscribe(
            JointTrajectory, interface.REFERENCE,
            qos.profile(interface.control_qos(p["lockstep"], depth=4 * interface.REFERENCE_BURST)))}
        if self.source == "observed" and p["lockstep"]:
            # Lockstep: the estimate is often the last input of a step to come, and
            # a state waiting for it would otherwise be looked at again every RETRY.
            self.create_subscription(JointState, interface.OBSERVED_JOINT_STATES, self._on_estimate,
                                     qos.profile(interface.control_qos(True)), raw=True)
        elif self.source == "observed":
            self.boxes["observed"] = inbox.subscribe(JointState, interface.OBSERVED_JOINT_STATES,
                                                     qos.profile(interface.control_qos(False)))
        self._retry = retry_timer(self, self._look_again)  # lockstep: a state waits for them
        from dd2lm.ros.watchdog import attach
        self.watch = attach(self, (TOPIC[s] for s in self.streams), p["input_timeout"],
                            counters=self._counters)
        self.period_ns = int(round(1e9 / p["rate_hz"]))
        self._origin: int | None = None
        self._t0: int | None = None
        self._last_slot = -(2**62)
        self._last_msg = None
        self._prev_q = None  # (stamp, q) for the differentiated velocity

    def _counters(self) -> dict:
        return dict(self.counts, uncommanded_states=self.counts["states"] - self.counts["commands"])

    def _set(self, name, value):
        if name == "controller":
            self.switch.switch(value)
            self.p[name] = value
            self.publish_config(self.p)
            self.get_logger().info(f"controller switched to {value}")

    def _slot(self, stamp: int) -> int:
        if self._origin is None:
            self._origin = stamp
        return round((stamp - self._origin) / self.period_ns)

    def _on_state(self, data: bytes):
        self._collect()
        self._arrive("state", data)
        if self.p["lockstep"] and self._lacks_polled():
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
        if not self._lacks_polled():
            self._retry.cancel()

    def _lacks_polled(self) -> bool:
        """A state waits for an input that only a look at the inbox brings."""
        return any(slot not in self.pending[s] for slot in self.pending["state"] for s in self.boxes)

    def _arrive(self, stream: str, data: bytes):
        from dd2lm.ros.wire import read_joint_state, read_reference

        self.watch.seen(TOPIC[stream])
        sample = read_reference(data) if stream == "ref" else read_joint_state(data)
        if sample is None:
            return  # malformed: dropped before it can set the slot origin
        stamp, value = sample
        slot = self._slot(stamp)
        if slot <= self._last_slot:
            if slot == self._last_slot and stream == "state" and self._last_msg is not None:
                self.pub.publish(self._last_msg)  # a repeated sample: answer again
                self.counts["repeated_states"] += 1
            else:
                self.counts["late_samples"] += 1
            return
        queue = self.pending[stream]
        if stream == "state" and slot not in queue:
            self.counts["states"] += 1
        queue[slot] = (stamp, value)
        while len(queue) > KEEP:
            queue.popitem(last=False)
        if stream == "state":
            self._newest_state = max(self._newest_state, slot)
        if all(slot in self.pending[s] for s in self.streams):
            if self.p["lockstep"] or slot == self._newest_state:
                # (real time: a state that a newer one has overtaken is never commanded)
                self._command(slot, *(self.pending[s].pop(slot) for s in self.streams))
        elif stream == "state" and not self.p["lockstep"]:
            # Real time: a reference or estimate lost or late by up to STALE_SLOTS
            # ticks is replaced by the newest earlier one; waiting would cost the sample.
            others = [self._stand_in(name, slot) for name in self.streams[1:]]
            if any(o is None for o in others):
                self.counts["without_stand_in"] += 1
                return
            self.counts["stand_in_commands"] += 1
            self._command(slot, self.pending["state"].pop(slot), *others)

    def _stand_in(self, stream: str, slot: int):
        """The sample of ``stream`` for ``slot``, else the newest one at most STALE_SLOTS
        slots before it, else None (references wait in the queue for later slots too)."""
        best = self.previous.get(stream)
        for k, entry in self.pending[stream].items():
            if k > slot:
                break
            best = (k, entry)
        return best[1] if best is not None and best[0] >= slot - STALE_SLOTS else None

    def _command(self, slot: int, state, ref, observed=None):
        from dd2lm.ros.wire import volts_bytes
        from dd2lm_control.interface import format_label
        from dd2lm_sim.signals import JointState

        for name, queue in self.pending.items():  # older samples will never be commanded now
            while queue and next(iter(queue)) < slot:
                self.previous[name] = queue.popitem(last=False)
        for name, entry in (("ref", ref), ("observed", observed)):
            if entry is not None:  # kept under its own slot: a stand-in does not get younger
                self.previous[name] = (self._slot(entry[0]), entry)
        stamp, state = state
        if self._t0 is None:
            self._t0 = stamp
            self.republish_config_once()
        v = self._velocity(stamp, state, observed[1] if observed else None)
        u = self.switch.update((stamp - self._t0) * 1e-9, JointState(state.q, v), ref[1])
        self._last_slot = slot
        self._last_msg = volts_bytes(u, format_label(state_stamp_ns=stamp))
        self.pub.publish(self._last_msg)
        self.counts["commands"] += 1

    def _velocity(self, stamp: int, state, observed) -> np.ndarray:
        if self.source == "observed":
            v = observed.v
        elif self.source == "measured":
            v = state.v
        else:
            prev = self._prev_q
            v = np.zeros(2) if prev is None else (state.q - prev[1]) / ((stamp - prev[0]) * 1e-9)
            self._prev_q = (stamp, state.q)
        return self.filter.step(v) if self.filter is not None else v


def main() -> int:
    return run(ControllerNode, "dd2lm_controller_node")


if __name__ == "__main__":
    sys.exit(main())
