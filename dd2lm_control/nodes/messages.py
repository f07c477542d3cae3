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
    """The state in ``msg``, or None if it lacks two positions and two velocities."""
    if len(msg.position) != 2 or len(msg.velocity) != 2:
        return None
    q, v = np.array(msg.position, float), np.array(msg.velocity, float)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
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
    """The one-point reference in ``msg``, or None if malformed."""
    if len(msg.points) != 1:
        return None
    p = msg.points[0]
    if not (len(p.positions) == len(p.velocities) == len(p.accelerations) == 2):
        return None
    ref = Reference(np.array(p.positions, float), np.array(p.velocities, float),
                    np.array(p.accelerations, float))
    if not all(np.all(np.isfinite(x)) for x in (ref.q, ref.v, ref.a)):
        return None
    return ref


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
