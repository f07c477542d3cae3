"""Conversions between rclpy messages and the stack's signal types.

Stamps are integer nanoseconds on the node's clock (sim time in lockstep).
The ``*_msg`` builders fill ``out`` when given: a node reuses one message per
topic, which costs a third of building a new one (publishing serialises the
message at once, so reuse is safe).
"""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState as JointStateMsg
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from dd2lm_control.bag import JOINT_NAMES
from dd2lm_control.signals import JointState, Reference

from ..stack.provenance import ns


# Incoming states and references are validated here, at the edge: a message
# with other joint names than ``joint1, joint2`` (in that order), the wrong
# number of values, a NaN or inf, or a value beyond these sanity bounds is
# turned into None and dropped by the node (never an exception).
#: Sanity bounds on incoming values: angle [rad], velocity [rad/s], acceleration [rad/s²].
MAX_ANGLE = 100.0
MAX_VELOCITY = 1.0e3
MAX_ACCELERATION = 1.0e6


def _bounded(values, bound: float) -> np.ndarray | None:
    """``values`` as a float array of length 2 when all are finite and within ±bound."""
    if len(values) != 2:
        return None
    x = np.asarray(values, float)
    return x if bool(np.all(np.abs(x) <= bound)) else None  # NaN fails the comparison


def time_msg(stamp_ns: int) -> Time:
    return Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)


def stamp_ns(msg) -> int:
    return ns(msg.header.stamp.sec, msg.header.stamp.nanosec)


def joint_state_msg(stamp: int, q, v, out: JointStateMsg | None = None) -> JointStateMsg:
    msg = out if out is not None else JointStateMsg(name=list(JOINT_NAMES))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
    msg.position = [float(q[0]), float(q[1])]
    msg.velocity = [float(v[0]), float(v[1])]
    return msg


def joint_state_from(msg: JointStateMsg) -> JointState | None:
    """The state in ``msg``, or None if its names, lengths or values are not valid."""
    if tuple(msg.name) != JOINT_NAMES:
        return None
    q, v = _bounded(msg.position, MAX_ANGLE), _bounded(msg.velocity, MAX_VELOCITY)
    if q is None or v is None:
        return None
    return JointState(q, v)


def reference_msg(stamp: int, ref: Reference) -> JointTrajectory:
    msg = JointTrajectory()
    msg.header.stamp = time_msg(stamp)
    msg.joint_names = list(JOINT_NAMES)
    point = JointTrajectoryPoint()
    point.positions = [float(x) for x in ref.q]
    point.velocities = [float(x) for x in ref.v]
    point.accelerations = [float(x) for x in ref.a]
    msg.points = [point]
    return msg


def reference_from(msg: JointTrajectory) -> Reference | None:
    """The one-point reference in ``msg``, or None if names, lengths or values are not valid."""
    if len(msg.points) != 1 or tuple(msg.joint_names) != JOINT_NAMES:
        return None
    p = msg.points[0]
    q = _bounded(p.positions, MAX_ANGLE)
    v = _bounded(p.velocities, MAX_VELOCITY)
    a = _bounded(p.accelerations, MAX_ACCELERATION)
    if q is None or v is None or a is None:
        return None
    return Reference(q, v, a)


def volts_msg(volts, label: str, out: Float64MultiArray | None = None) -> Float64MultiArray:
    """Two volts with one labelled layout dimension (see :mod:`dd2lm_control.stack.provenance`)."""
    msg = out
    if msg is None:
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(label=label, size=2, stride=2)]
    else:
        msg.layout.dim[0].label = label
    msg.data = [float(volts[0]), float(volts[1])]
    return msg


def label_of(msg: Float64MultiArray) -> str:
    return msg.layout.dim[0].label if msg.layout.dim else ""
