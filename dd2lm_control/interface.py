"""The stack's interface, in one place: node and topic names, message types, joint names,
QoS and the provenance labels of the voltage topics.

Nodes, the launcher, the recorder, the bag readers, the run summary and the
tests all take their names from here; no other module spells a topic. It
imports no ROS: QoS is described by :class:`Qos`, which the ROS layer turns
into an rclpy profile (:func:`dd2lm.ros.qos.profile`).

Provenance. ``voltage_command`` and ``applied_voltage`` are
std_msgs/Float64MultiArray (two volts, no header). Their single layout
dimension (size 2, stride 2) has a label of ``key=value`` fields separated
by ``;``:

- ``voltage_command``: ``state_stamp_ns=<ns>``, the sampling stamp of the
  joint state the command was computed from;
- ``applied_voltage``: ``tick_ns=<ns>;state_stamp_ns=<ns or none>;mode=<mode>;start_ns=<ns or none>;due_ns=<ns>``,
  the tick at which the DAQ output it, the state its command answered, why
  the output holds that value (``dd2lm_hw.failsafe.MODES``, or ``handshake``
  during the real-time start-up), the run's first counted tick (none
  during the handshake), from which a node that joins late times the profile,
  and when the tick was due on the clock's grid (tick_ns is that plus the
  tick's lateness; lockstep: the same), from which the run's expected ticks
  are counted (``dd2lm_hw.sample_clock.count_ticks``).

A command without a label is still applied (any tool may publish one); its
age is then unknown. Command age = tick_ns − state_stamp_ns.
"""
from __future__ import annotations

from dataclasses import dataclass

NAMESPACE = "/dd2lm"

# --- nodes ------------------------------------------------------------------------------------
HW_NODE = "dd2lm_hw"
CONTROLLER_NODE = "dd2lm_controller"
OBSERVER_NODE = "dd2lm_observer"
TRAJECTORY_NODE = "dd2lm_trajectory"
RECORDER_NODE = "dd2lm_recorder"
NODES = (RECORDER_NODE, TRAJECTORY_NODE, OBSERVER_NODE, CONTROLLER_NODE, HW_NODE)

# --- topics (relative ones resolve in the node's namespace) -----------------------------------
JOINT_STATES = "joint_states"
OBSERVED_JOINT_STATES = "observed_joint_states"
REFERENCE = "reference"
VOLTAGE_COMMAND = "voltage_command"
APPLIED_VOLTAGE = "applied_voltage"
CONFIG = "config"
ROBOT_DESCRIPTION = "robot_description"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"
TF = "/tf"
TF_STATIC = "/tf_static"

JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
TRAJECTORY_TYPE = "trajectory_msgs/msg/JointTrajectory"
ARRAY_TYPE = "std_msgs/msg/Float64MultiArray"
STRING_TYPE = "std_msgs/msg/String"
DIAGNOSTICS_TYPE = "diagnostic_msgs/msg/DiagnosticArray"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
TF_TYPE = "tf2_msgs/msg/TFMessage"

#: The stack's recorded topics (relative to the namespace) and their message types.
TOPICS = {
    JOINT_STATES: JOINT_STATE_TYPE,
    OBSERVED_JOINT_STATES: JOINT_STATE_TYPE,
    REFERENCE: TRAJECTORY_TYPE,
    VOLTAGE_COMMAND: ARRAY_TYPE,
    APPLIED_VOLTAGE: ARRAY_TYPE,
    CONFIG: STRING_TYPE,
}
#: What the recorder takes from the graph: the stack's topics, the URDF and /diagnostics
#: (it adds /tf and /tf_static, computed from the URDF and joint_states).
RECORDED = {**TOPICS, ROBOT_DESCRIPTION: STRING_TYPE, DIAGNOSTICS: DIAGNOSTICS_TYPE}

JOINT_NAMES = ("joint1", "joint2")


def topic_name(name: str, namespace: str = NAMESPACE) -> str:
    """The absolute name of topic ``name`` in ``namespace``."""
    return name if name.startswith("/") else f"{namespace}/{name}"


# --- QoS --------------------------------------------------------------------------------------
#: Control-path readers' history in real time (where more than the newest sample matters).
CONTROL_DEPTH = 10
#: References are published this many at a time, ahead of their ticks (trajectory node).
REFERENCE_BURST = 20
LOCKSTEP_DEPTH = 100
RECORDER_DEPTH = 1000


@dataclass(frozen=True)
class Qos:
    """A QoS profile, ROS-free: KEEP_LAST ``depth``, reliable or best effort, volatile or
    transient local (latched)."""
    depth: int
    reliable: bool = True
    latched: bool = False


def publisher_qos() -> Qos:
    """Every stack publisher: reliable, one second of history at 1 kHz, volatile.

    A reliable writer serves both reliable readers (the recorder) and
    best-effort ones; KEEP_LAST never blocks the writer; a recorder that fell
    behind on a loaded machine still gets every sample repaired."""
    return Qos(RECORDER_DEPTH)


def control_qos(lockstep: bool, newest_only: bool = False, depth: int = CONTROL_DEPTH) -> Qos:
    """A control-path reader.

    Real time: best effort (a retransmitted sample arrives after the next one
    has made it stale; a lost command is covered by the hardware node's
    command timeout), depth 1 where only the newest sample matters (a reader
    that fell behind acts on the newest, not on a queue of stale ones), else
    ``depth``. Lockstep: reliable, depth LOCKSTEP_DEPTH (the plant steps only
    when the command for the last state has come, so a lost sample would stall
    the run)."""
    if lockstep:
        return Qos(LOCKSTEP_DEPTH)
    return Qos(1 if newest_only else depth, reliable=False)


def recorder_qos() -> Qos:
    """The recorder's readers: reliable, depth RECORDER_DEPTH (it polls)."""
    return Qos(RECORDER_DEPTH)


def description_qos() -> Qos:
    """``robot_description`` (the URDF): reliable, transient local, depth 1, as
    robot_state_publisher offers it, so a late reader (the recorder, RViz) gets it."""
    return Qos(1, latched=True)


def diagnostics_qos() -> Qos:
    """/diagnostics: reliable, depth 10, at about 1 Hz."""
    return Qos(10)


def config_qos(depth: int = 1) -> Qos:
    """``config``: each node's parameter set, latched for late joiners. A writer keeps its
    last set; the recorder reads with depth RECORDER_DEPTH, as the sets of all nodes
    share the topic and wait for its next poll."""
    return Qos(depth, latched=True)


# --- provenance labels ------------------------------------------------------------------------
def format_label(**fields) -> str:
    """``format_label(a=1, b=None)`` → ``'a=1;b=none'``."""
    return ";".join(f"{k}={'none' if v is None else v}" for k, v in fields.items())


def parse_label(label: str) -> dict[str, str]:
    """``'a=1;b=x'`` → ``{'a': '1', 'b': 'x'}``; malformed parts are ignored."""
    out = {}
    for part in label.split(";"):
        key, sep, value = part.partition("=")
        if sep:
            out[key.strip()] = value.strip()
    return out


def stamp_field(fields: dict[str, str], key: str = "state_stamp_ns") -> int | None:
    """An integer nanosecond field, or None when absent or not an integer."""
    try:
        return int(fields[key])
    except (KeyError, ValueError):
        return None


def ns(sec: int, nanosec: int) -> int:
    """builtin_interfaces/Time fields as nanoseconds."""
    return int(sec) * 1_000_000_000 + int(nanosec)
