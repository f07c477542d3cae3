"""QoS profiles of the stack's topics, chosen for a 1 kHz sample-and-command loop.

- Publishers on the control path (joint_states, observed_joint_states,
  reference, voltage_command, applied_voltage): RELIABLE, KEEP_LAST depth 10,
  VOLATILE. A reliable writer serves both reliable readers (the recorder) and
  best-effort readers; KEEP_LAST means a slow reader never blocks the writer —
  it loses the oldest samples instead.
- Control-path subscribers in real time: BEST_EFFORT, KEEP_LAST depth 10. A
  sample that has to be retransmitted arrives after the next one has made it
  stale, so the loop never waits for repair; a lost command is covered by the
  hardware node's command timeout. Depth 10 (not 1) keeps the references,
  which are published one tick ahead, while the state they belong to is in
  flight.
- The same subscribers in lockstep: RELIABLE, depth 10, because the simulated
  plant only steps when the command for the last state has arrived, so a
  lost sample would stall the run.
- The recorder: RELIABLE, KEEP_LAST depth 1000 (one second at 1 kHz of
  slack), so a bag has every sample the writers still held.
- /clock: RELIABLE, depth 10 (rclpy's own clock subscription is reliable).
- /diagnostics: RELIABLE, depth 10, at 1 Hz.
- config (each node's parameters as JSON): RELIABLE, TRANSIENT_LOCAL, depth 1,
  so a recorder that joins late still gets every node's set.
"""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

CONTROL_DEPTH = 10
RECORDER_DEPTH = 1000


def publisher() -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=CONTROL_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def control_subscriber(lockstep: bool) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=CONTROL_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE if lockstep else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


def recorder() -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECORDER_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def diagnostics() -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def config() -> QoSProfile:
    """The ``config`` topic: each node's parameter set, latched for late joiners."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
