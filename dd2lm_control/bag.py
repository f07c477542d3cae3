"""Reading and writing the stack's rosbag2 bags (MCAP) with the ``rosbags`` library.

Offline simulations write the same topics and message types as the ROS 2
stack records, so every tool that reads a bag (identification, validation,
replay, report) takes either. Times are sampling times in seconds from the
run's start (:func:`read_topics`), never the recorder's reception times.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from dd2lm_control.interface import (
    APPLIED_VOLTAGE,
    ARRAY_TYPE,
    JOINT_NAMES,
    JOINT_STATE_TYPE,
    JOINT_STATES,
    NAMESPACE,
    STRING_TYPE,
    TOPICS,
    TRAJECTORY_TYPE,
    ns,
    parse_label,
    stamp_field,
    topic_name,
)

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


class BagError(ValueError):
    """A bag is missing, unreadable or lacks a topic a tool needs."""


def _stamp(t: float):
    Time = TYPESTORE.types["builtin_interfaces/msg/Time"]
    sec = int(np.floor(t))
    return Time(sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)


def _header(t: float, frame: str = ""):
    return TYPESTORE.types["std_msgs/msg/Header"](stamp=_stamp(t), frame_id=frame)


def joint_state_msg(t: float, q: Sequence[float], v: Sequence[float]):
    """sensor_msgs/JointState for joints 1-2: positions [rad], velocities [rad/s]."""
    return TYPESTORE.types[JOINT_STATE_TYPE](
        header=_header(t), name=list(JOINT_NAMES), position=np.asarray(q, dtype=np.float64),
        velocity=np.asarray(v, dtype=np.float64), effort=np.zeros(0, dtype=np.float64))


def reference_msg(t: float, q, v, a):
    """trajectory_msgs/JointTrajectory holding one point (θd, θ̇d, θ̈d)."""
    types = TYPESTORE.types
    point = types["trajectory_msgs/msg/JointTrajectoryPoint"](
        positions=np.asarray(q, np.float64), velocities=np.asarray(v, np.float64),
        accelerations=np.asarray(a, np.float64), effort=np.zeros(0, np.float64),
        time_from_start=types["builtin_interfaces/msg/Duration"](sec=0, nanosec=0))
    return types[TRAJECTORY_TYPE](header=_header(t), joint_names=list(JOINT_NAMES), points=[point])


def array_msg(values: Sequence[float]):
    """std_msgs/Float64MultiArray with an empty layout."""
    types = TYPESTORE.types
    layout = types["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
    return types[ARRAY_TYPE](layout=layout, data=np.asarray(values, dtype=np.float64))


def string_msg(text: str):
    return TYPESTORE.types[STRING_TYPE](data=text)


class BagWriter:
    """Write stack topics to a new MCAP bag; use as a context manager."""

    def __init__(self, path: str | Path, namespace: str = NAMESPACE):
        self.path = Path(path)
        self.namespace = namespace
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._connections: dict[str, object] = {}

    def __enter__(self) -> "BagWriter":
        self._writer.open()
        return self

    def __exit__(self, *exc) -> None:
        self._writer.close()

    def _connection(self, name: str, msgtype: str | None):
        topic = topic_name(name, self.namespace)
        conn = self._connections.get(topic)
        if conn is None:
            msgtype = msgtype or TOPICS[name.rsplit("/", 1)[-1]]
            conn = self._writer.add_connection(topic, msgtype, typestore=TYPESTORE)
            self._connections[topic] = conn
        return conn

    def write(self, name: str, t: float, msg, msgtype: str | None = None) -> None:
        """Write ``msg`` on topic ``name`` at time ``t`` [s]."""
        conn = self._connection(name, msgtype)
        self._writer.write(conn, int(round(t * 1e9)), TYPESTORE.serialize_cdr(msg, conn.msgtype))

    def write_raw(self, name: str, t: float, msgtype: str, data: bytes) -> None:
        """Write already CDR-serialised bytes (e.g. from a raw rclpy subscription)."""
        self._writer.write(self._connection(name, msgtype), int(round(t * 1e9)), data)


@dataclass
class Series:
    """One topic as arrays: sampling times ``t`` [s from the run's start] and values (N, k)."""
    t: np.ndarray
    values: dict[str, np.ndarray]


#: applied_voltage modes that are not ticks of the run: the real-time start-up handshake
#: (0 V out before the first command) and the output written when the node stops
NOT_RUN_MODES = ("handshake", "shutdown")


def _label(msg) -> dict[str, str]:
    dims = getattr(getattr(msg, "layout", None), "dim", None)
    return parse_label(dims[0].label) if dims else {}


def _sampled_ns(msg, received_ns: int) -> int:
    """When a message's values were sampled: its header stamp; else the ``tick_ns`` label
    of an ``applied_voltage``; else the ``state_stamp_ns`` label of a ``voltage_command``
    (the state it was computed from); else when the recorder received it. (Receive times
    are not sampling times: references come ahead of their ticks, every sample arrives
    some time after it was taken, and in lockstep the stamps are sim time.)"""
    if hasattr(msg, "header"):
        return ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
    label = _label(msg)
    for key in ("tick_ns", "state_stamp_ns"):
        stamp = stamp_field(label, key)
        if stamp is not None:
            return stamp
    return received_ns


def _values(msgtype: str, msg) -> dict[str, np.ndarray]:
    if msgtype == JOINT_STATE_TYPE:
        return {"position": np.asarray(msg.position, float), "velocity": np.asarray(msg.velocity, float)}
    if msgtype == TRAJECTORY_TYPE:
        p = msg.points[0]
        return {"position": np.asarray(p.positions, float), "velocity": np.asarray(p.velocities, float),
                "acceleration": np.asarray(p.accelerations, float)}
    if msgtype == ARRAY_TYPE:
        return {"data": np.asarray(msg.data, float)}
    raise BagError(f"unsupported message type {msgtype}")


def read_topics(path: str | Path, names: Iterable[str], namespace: str = NAMESPACE) -> dict[str, Series]:
    """Read numeric topics of a bag into :class:`Series`, keyed by the names given.

    A missing bag or topic raises :class:`BagError` naming it and the topics
    the bag does have. Times are sampling times (:func:`_sampled_ns`) in
    seconds from the run's start, in increasing order, one sample per time
    (the last one received: a reference sent again replaces the first). The
    run starts at the first tick of ``applied_voltage`` that is not the
    real-time start-up handshake (else at the first ``joint_states`` stamp,
    else at the earliest sample read); what was sampled before it (the
    handshake's states, and the commands and estimates for them) and the
    hardware node's shutdown output are left out.
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f"bag {path} does not exist")
    names = list(names)
    wanted = {topic_name(n, namespace): n for n in names}
    applied, states = topic_name(APPLIED_VOLTAGE, namespace), topic_name(JOINT_STATES, namespace)
    try:
        reader = AnyReader([path], default_typestore=TYPESTORE)
        reader.open()
    except Exception as exc:  # rosbags raises several types for unreadable bags
        raise BagError(f"cannot read bag {path}: {exc}") from exc
    try:
        present = {c.topic for c in reader.connections}
        for topic, name in wanted.items():
            if topic not in present:
                raise BagError(f"bag {path} has no topic {topic} (needed for '{name}'); "
                               f"it has: {', '.join(sorted(present)) or 'no topics'}")
        rows: dict[str, list] = {n: [] for n in names}
        ticks, first_state = [], None
        conns = [c for c in reader.connections if c.topic in wanted or c.topic in (applied, states)]
        for conn, ts, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            t = _sampled_ns(msg, ts)
            if conn.topic == applied:
                if _label(msg).get("mode") in NOT_RUN_MODES:
                    continue
                if "tick_ns" in _label(msg):
                    ticks.append(t)
            elif conn.topic == states:
                first_state = t if first_state is None else min(first_state, t)
            if conn.topic in wanted:
                rows[wanted[conn.topic]].append((t, _values(conn.msgtype, msg)))
    finally:
        reader.close()
    sampled = [t for items in rows.values() for t, _ in items]
    t0 = min(ticks) if ticks else first_state if first_state is not None else min(sampled, default=0)
    out = {}
    for name, items in rows.items():
        topic = topic_name(name, namespace)
        items = sorted({t: values for t, values in items if t >= t0}.items())  # the last per time
        if not items:
            raise BagError(f"bag {path}: topic {topic} has no messages"
                           + (" after the run's start" if rows[name] else ""))
        keys = items[0][1].keys()
        _check_lengths(path, topic, name, items)
        out[name] = Series(t=np.array([(i[0] - t0) * 1e-9 for i in items]),
                           values={k: np.array([i[1][k] for i in items]) for k in keys})
    return out


def _check_lengths(path: Path, topic: str, name: str, items) -> None:
    """Every message of a topic holds as many values per field as the first one."""
    want = {k: len(v) for k, v in items[0][1].items()}
    for i, (_, values) in enumerate(items, start=1):
        for key, n in want.items():
            if len(values[key]) != n:
                raise BagError(f"bag {path}: topic {topic}: message {i} has {len(values[key])} "
                               f"{key} values, the first had {n}")
