"""rclpy QoS profiles of the stack's topics, from :mod:`dd2lm_control.interface`'s :class:`Qos`.

The choices (chosen for a 1 kHz sample-and-command loop) and their reasons
are documented with the ROS-free descriptions in the interface module:
publishers reliable with one second of history; control-path readers best
effort in real time (depth 1 where only the newest sample matters) and
reliable in lockstep; the recorder reliable, depth 1000; ``config`` latched.
"""
from __future__ import annotations

from functools import lru_cache

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from dd2lm_control.interface import Qos


@lru_cache(maxsize=None)
def profile(qos: Qos) -> QoSProfile:
    """The rclpy profile of ``qos`` (KEEP_LAST)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=qos.depth,
        reliability=ReliabilityPolicy.RELIABLE if qos.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if qos.latched else DurabilityPolicy.VOLATILE)
