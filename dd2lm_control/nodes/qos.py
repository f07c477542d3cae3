"""QoS profiles of the stack's topics, chosen for a 1 kHz sample-and-command loop.

- Publishers (joint_states, observed_joint_states, reference, voltage_command,
  applied_voltage): RELIABLE, KEEP_LAST depth 1000, VOLATILE. A reliable
  writer serves both reliable readers (the recorder) and best-effort ones;
  KEEP_LAST never blocks the writer; a history of one second at 1 kHz lets a
  recorder that fell behind on a loaded machine still get every sample
  repaired (with depth 10 it lost samples older than 10 ms).
- Control-path subscribers in real time: BEST_EFFORT. A sample that has to
  be retransmitted arrives after the next one has made it stale, so the loop
  never waits for repair; a lost command is covered by the hardware node's
  command timeout. Where only the newest sample matters — the controller's
  joint_states, the hardware node's voltage_command —
  KEEP_LAST depth 1: a reader that fell behind acts on the newest sample,
  not on a queue of stale ones (depth 10 added up to 10 periods of command
  age under load). Elsewhere depth 10: the observer integrates every sample,
  and the estimates, published one tick ahead, must survive until their
  state comes; the controller's ``reference`` reader holds 4 bursts, as
  references come ``REFERENCE_BURST`` at a time, ahead of their ticks.
- The same subscribers in lockstep: RELIABLE, depth 100, because the
  simulated plant only steps when the command for the last state has
  arrived, so a lost sample would stall the run (and a burst from another
  publisher must not push out the one that matters).
- The recorder: RELIABLE, KEEP_LAST depth 1000.
- /clock: RELIABLE, depth 10 (rclpy's own clock subscription is reliable).
- /diagnostics: RELIABLE, depth 10, at 1 Hz.
- config (each node's parameters as JSON): RELIABLE, TRANSIENT_LOCAL, depth 1,
  so a recorder that joins late still gets every node's set (its reader has
  depth RECORDER_DEPTH: it polls, and every node's set shares the topic).
"""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

CONTROL_DEPTH = 10
#: References are published this many at a time, ahead of their ticks (trajectory node).
REFERENCE_BURST = 20
LOCKSTEP_DEPTH = 100
RECORDER_DEPTH = 1000


def publisher() -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECORDER_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def control_subscriber(lockstep: bool, newest_only: bool = False, depth: int = CONTROL_DEPTH) -> QoSProfile:
    depth = LOCKSTEP_DEPTH if lockstep else 1 if newest_only else depth
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if lockstep else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


def recorder() -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECORDER_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def diagnostics() -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def config(depth: int = 1) -> QoSProfile:
    """The ``config`` topic: each node's parameter set, latched for late joiners. A
    writer keeps its last set; the recorder reads with ``depth`` = RECORDER_DEPTH,
    as the sets of all nodes share the topic and wait for its next poll."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
