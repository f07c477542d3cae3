"""A short bag as the stack's recorder writes one, without starting the stack.

What matters to the tools that read it: the recorder's bag time is when DDS
received a message (wall clock, ~1.8e9 s), while the samples carry their own
stamps — sim time from 0 in lockstep, the wall clock in real time; every node
publishes its parameter set on ``config`` as ``{"node", "parameters"}``; the
hardware node labels ``applied_voltage`` with tick, answered state and mode;
``reference`` and ``observed_joint_states`` are stamped one tick ahead; a
real-time run starts with a handshake (mode ``handshake``, 0 V out) and the
hardware node writes a ``shutdown`` output when it stops.
"""
from __future__ import annotations

import json

import numpy as np

from dd2lm_control import interface
from dd2lm_control.bag import TYPESTORE, BagWriter, joint_state_msg, reference_msg, string_msg

WALL = 1_797_557_700.0      # [s] the recorder's clock at the start
PERIOD = 1e-3               # [s]


def labelled(values, label: str):
    """A Float64MultiArray with the stack's one labelled layout dimension."""
    types = TYPESTORE.types
    dim = types["std_msgs/msg/MultiArrayDimension"](label=label, size=2, stride=2)
    layout = types["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0)
    return types[interface.ARRAY_TYPE](layout=layout, data=np.asarray(values, dtype=np.float64))


def _stamped(msg, stamp_ns: int):
    """``msg`` with its header stamp set to ``stamp_ns`` exactly (as the nodes stamp: integers)."""
    Time = TYPESTORE.types["builtin_interfaces/msg/Time"]
    msg.header.stamp = Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
    return msg


def _state(stamp_ns, q, v):
    return _stamped(joint_state_msg(0.0, q, v), stamp_ns)


def _reference(stamp_ns, q):
    return _stamped(reference_msg(0.0, q, [0, 0], [0, 0]), stamp_ns)


def node_records(lockstep: bool, rate_hz: float = 1000.0, l1: float = 0.34, l2: float = 0.355) -> list[dict]:
    """The parameter sets of the five nodes, as they publish them on ``config``."""
    arm = {"arm.l1": l1, "arm.l2": l2, "motor.k2_1": 0.23, "motor.ra_1": 3.4}
    ns = interface.NAMESPACE
    return [
        {"node": f"{ns}/{interface.RECORDER_NODE}", "parameters": {"bag": "x", "lockstep": lockstep}},
        {"node": f"{ns}/{interface.TRAJECTORY_NODE}", "parameters": {
            "profile": "demanding", "amplitude": 0.6, "ramp": 1.2, "hold": 0.0, "rate_hz": rate_hz,
            "lockstep": lockstep}},
        {"node": f"{ns}/{interface.OBSERVER_NODE}", "parameters": {
            "form": "bondgraph", "poles": [-40.0] * 4, "outputs": "th1,th2,w1", "integrator": "rk4",
            "model_friction": "viscous", "rate_hz": rate_hz, "lockstep": lockstep, **arm}},
        {"node": f"{ns}/{interface.CONTROLLER_NODE}", "parameters": {
            "controller": "computed_torque", "model_backend": "bondgraph", "velocity_source": "observed",
            "model_friction": "viscous", "v_max": 24.0, "rate_hz": rate_hz, "lockstep": lockstep,
            "computed_torque.kp": [25.0, 25.0], "computed_torque.kv": [10.0, 10.0],
            "independent_joint.kp": [100.0, 132.0], "independent_joint.kv": [30.0, 28.0], **arm}},
        {"node": f"{ns}/{interface.HW_NODE}", "parameters": {
            "backend": "sim", "rate_hz": rate_hz, "lockstep": lockstep, "sim_friction": "stiction", **arm}},
    ]


def write_stack_bag(path, ticks: int = 300, lockstep: bool = True, handshake: int = 0,
                    records: list[dict] | None = None) -> dict:
    """A bag of ``ticks`` counted ticks at 1 kHz (plus ``handshake`` ticks before them in real
    time, where stamps are wall time). Returns what it wrote: ``t`` [s from the run's
    start], ``q``, ``q_ref`` (ticks, 2) per tick and ``start_ns`` [ns on the stamps' clock]."""
    T = round(PERIOD * 1e9)
    t0 = 0 if lockstep else round((WALL + 5.0) * 1e9)           # [ns] the stamps' clock
    start = t0 + handshake * T
    t = np.arange(ticks) * PERIOD
    q = np.column_stack([0.5 * np.sin(2 * t), -0.3 * t])
    q_ref = q + [0.01, -0.02]
    received = WALL + 5.0                                          # [s] reception: the wall clock
    with BagWriter(path) as bag:
        for r in records if records is not None else node_records(lockstep):
            bag.write(interface.CONFIG, WALL, string_msg(json.dumps(r)))
        for k in range(handshake):
            tk, wall = t0 + k * T, received + k * PERIOD
            bag.write(interface.JOINT_STATES, wall, _state(tk, [0, 0], [0, 0]))
            bag.write(interface.APPLIED_VOLTAGE, wall, labelled(
                [0.0, 0.0], f"tick_ns={tk};state_stamp_ns=none;mode=handshake;start_ns=none"))
            bag.write(interface.REFERENCE, wall, _reference(tk, [0, 0]))
            bag.write(interface.OBSERVED_JOINT_STATES, wall, _state(tk + T, [0, 0], [0, 0]))
            bag.write(interface.VOLTAGE_COMMAND, wall, labelled([9.0, 9.0], f"state_stamp_ns={tk}"))
        for k in range(ticks):
            tk, wall = start + k * T, received + (handshake + k) * PERIOD + 2e-4
            bag.write(interface.JOINT_STATES, wall, _state(tk, q[k], [np.cos(t[k]), -0.3]))
            prev = "none" if k == 0 and not handshake else str(tk - T)
            mode = "no_command" if k == 0 and not handshake else "command"
            u = [3.0 * np.sin(5 * t[k]), -2.0]
            bag.write(interface.APPLIED_VOLTAGE, wall + 1e-5, labelled(
                u, f"tick_ns={tk};state_stamp_ns={prev};mode={mode};start_ns={start}"))
            # the reference for tick k, sent 20 ticks ahead; the estimate for the next tick
            bag.write(interface.REFERENCE, wall - 20 * PERIOD, _reference(tk, q_ref[k]))
            bag.write(interface.OBSERVED_JOINT_STATES, wall + 3e-4, _state(tk + T, q[k], [np.cos(t[k]), -0.3]))
            bag.write(interface.VOLTAGE_COMMAND, wall + 4e-4, labelled(
                [3.0 * np.sin(5 * (t[k] + PERIOD)), -2.0], f"state_stamp_ns={tk}"))
        last = start + (ticks - 1) * T if lockstep else start + ticks * T
        bag.write(interface.APPLIED_VOLTAGE, received + (handshake + ticks) * PERIOD + 0.3, labelled(
            [0.0, 0.0], f"tick_ns={last};state_stamp_ns=none;mode=shutdown"))
    return {"t": t, "q": q, "q_ref": q_ref, "start_ns": start}
