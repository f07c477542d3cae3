"""The nodes' wire codec (dd2lm.ros.wire) against rclpy's own (de)serialiser.

rclpy is the independent formulation: what our writers put on the wire must
deserialise with rclpy to the same values, and what rclpy serialises (with
its unzeroed padding, so through the general reader) must read back the
same. The fast fixed-layout path and the general path must agree, and no
byte string, however cut or corrupted, may raise.
"""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dd2lm_control import interface

FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
finite = st.floats(-50.0, 50.0, allow_nan=False)
pairs = st.lists(finite, min_size=2, max_size=2)
stamps = st.integers(0, 2**31 * 10**9 - 1)
texts = st.text(st.characters(blacklist_characters="\x00"), max_size=60)  # CDR strings end at NUL


@pytest.fixture(scope="module")
def wire():
    from dd2lm.ros import wire as messages
    return messages


def _rclpy_bytes(msg) -> bytes:
    from rclpy.serialization import serialize_message
    return bytes(serialize_message(msg))


def _rclpy_msg(data: bytes, cls):
    from rclpy.serialization import deserialize_message
    return deserialize_message(data, cls)


@FUZZ
@given(stamps, pairs, pairs)
def test_joint_state_bytes_deserialise_with_rclpy(wire, stamp, q, v):
    from sensor_msgs.msg import JointState
    msg = _rclpy_msg(wire.joint_state_bytes(stamp, np.array(q), np.array(v)), JointState)
    assert (msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec) == stamp
    assert list(msg.name) == ["joint1", "joint2"] and msg.header.frame_id == ""
    assert list(msg.position) == q and list(msg.velocity) == v and len(msg.effort) == 0


@FUZZ
@given(stamps, pairs, pairs, texts, st.lists(finite, max_size=3))
def test_rclpy_joint_states_read_back(wire, stamp, q, v, frame, effort):
    from sensor_msgs.msg import JointState
    msg = JointState(name=["joint1", "joint2"], position=q, velocity=v, effort=effort)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 10**9)
    msg.header.frame_id = frame
    got_stamp, state = wire.read_joint_state(_rclpy_bytes(msg))
    assert got_stamp == stamp and state.q.tolist() == q and state.v.tolist() == v


@FUZZ
@given(stamps, pairs, pairs, st.lists(st.floats(-1e5, 1e5), min_size=2, max_size=2))
def test_reference_round_trip(wire, stamp, q, v, a):
    from trajectory_msgs.msg import JointTrajectory

    from dd2lm_sim.signals import Reference
    data = wire.reference_bytes(stamp, Reference(np.array(q), np.array(v), np.array(a)))
    msg = _rclpy_msg(data, JointTrajectory)
    assert list(msg.joint_names) == ["joint1", "joint2"] and len(msg.points) == 1
    p = msg.points[0]
    assert (list(p.positions), list(p.velocities), list(p.accelerations)) == (q, v, a)
    for raw in (data, _rclpy_bytes(msg)):  # fast path, then rclpy's bytes (general path)
        got_stamp, ref = wire.read_reference(raw)
        assert got_stamp == stamp and (ref.q.tolist(), ref.v.tolist(), ref.a.tolist()) == (q, v, a)


@FUZZ
@given(texts, pairs)
def test_volts_round_trip_for_any_label(wire, label, volts):
    from std_msgs.msg import Float64MultiArray
    data = wire.volts_bytes(volts, label)
    msg = _rclpy_msg(data, Float64MultiArray)
    assert msg.layout.dim[0].label == label and list(msg.data) == volts
    assert (msg.layout.dim[0].size, msg.layout.dim[0].stride, msg.layout.data_offset) == (2, 2, 0)
    assert wire.read_volts(data) == (label, tuple(volts))
    assert wire.read_volts(_rclpy_bytes(msg)) == (label, tuple(volts))


@FUZZ
@given(st.lists(st.tuples(texts, st.integers(0, 9)), max_size=3),
       st.lists(st.floats(allow_nan=False), max_size=5))
def test_any_rclpy_float64_multi_array_reads_back(wire, dims, data):
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension
    msg = Float64MultiArray(data=data)
    msg.layout.dim = [MultiArrayDimension(label=t, size=n, stride=n) for t, n in dims]
    label, values = wire.read_volts(_rclpy_bytes(msg))
    assert label == (dims[0][0] if dims else "") and list(values) == data


def test_fast_and_general_paths_agree(wire):
    data = wire.joint_state_bytes(1_234_567_890_123, np.array([0.25, -1.5]), np.array([3.0, -4.0]))
    fast = wire.read_joint_state(data)
    general = wire.read_joint_state(data + b"\0")  # not the exact length: the general reader
    assert fast[0] == general[0] == 1_234_567_890_123
    assert fast[1].q.tolist() == general[1].q.tolist() == [0.25, -1.5]
    assert fast[1].v.tolist() == general[1].v.tolist() == [3.0, -4.0]


@pytest.mark.parametrize("bad", [[math.nan, 0.0], [0.0, math.inf], [101.0, 0.0]])
def test_bad_values_are_dropped_on_the_fast_path(wire, bad):
    assert wire.read_joint_state(wire.joint_state_bytes(5, np.array(bad), np.zeros(2))) is None


def test_big_endian_and_junk_are_dropped(wire):
    data = wire.joint_state_bytes(5, np.zeros(2), np.zeros(2))
    assert wire.read_joint_state(b"\x00\x00" + data[2:]) is None  # CDR_BE encapsulation
    assert wire.read_joint_state(b"") is None and wire.read_volts(b"\x00") is None


@FUZZ
@given(st.sampled_from(["state", interface.REFERENCE, "volts"]), st.data())
def test_cut_or_corrupted_bytes_never_raise(wire, kind, data):
    from dd2lm_sim.signals import Reference
    z = np.zeros(2)
    good, read = {
        "state": (wire.joint_state_bytes(7, z, z), wire.read_joint_state),
        interface.REFERENCE: (wire.reference_bytes(7, Reference(z, z, z)), wire.read_reference),
        "volts": (wire.volts_bytes(z, "state_stamp_ns=7"), wire.read_volts),
    }[kind]
    cut = data.draw(st.integers(0, len(good)))
    flips = data.draw(st.lists(st.tuples(st.integers(0, len(good) - 1), st.integers(0, 255)),
                               max_size=4))
    raw = bytearray(good)
    for i, b in flips:
        raw[i] = b
    read(bytes(raw[:cut]))  # None or a value: never an exception
    read(bytes(raw))


ARMS = [("shoulder",), ("joint1", "joint2", "joint3"), ("base_yaw", "j2", "elbow_pitch", "w")]


@pytest.mark.parametrize("names", ARMS)
def test_an_arm_of_n_joints_round_trips_through_rclpy(names):
    """A wire sized from the model's joint names: what it writes rclpy reads, and what rclpy
    writes (its own padding, the general path) it reads back; other names are dropped."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory

    from dd2lm.ros.wire import JointWire
    from dd2lm_sim.signals import Reference
    arm, n = JointWire(names), len(names)
    q, v, a = np.linspace(-1.0, 1.0, n), np.linspace(2.0, -3.0, n), np.linspace(50.0, -7.0, n)
    msg = _rclpy_msg(arm.joint_state_bytes(42_000_000_017, q, v), JointState)
    assert tuple(msg.name) == names and list(msg.position) == q.tolist() and list(msg.velocity) == v.tolist()
    for raw in (arm.joint_state_bytes(42_000_000_017, q, v), _rclpy_bytes(msg)):
        stamp, state = arm.read_joint_state(raw)
        assert stamp == 42_000_000_017 and state.q.tolist() == q.tolist() and state.v.tolist() == v.tolist()
        assert arm.joint_state_angles(raw) == (stamp, tuple(q.tolist()))
    assert JointWire(names[::-1] + ("extra",)).read_joint_state(_rclpy_bytes(msg)) is None
    data = arm.reference_bytes(9, Reference(q, v, a))
    traj = _rclpy_msg(data, JointTrajectory)
    assert tuple(traj.joint_names) == names and list(traj.points[0].accelerations) == a.tolist()
    for raw in (data, _rclpy_bytes(traj)):
        stamp, ref = arm.read_reference(raw)
        assert stamp == 9 and (ref.q.tolist(), ref.v.tolist(), ref.a.tolist()) == (q.tolist(), v.tolist(), a.tolist())
    volts = arm.volts_bytes(v, "state_stamp_ns=9")
    assert list(_rclpy_msg(volts, Float64MultiArray).data) == v.tolist()
    assert arm.read_volts(volts) == ("state_stamp_ns=9", tuple(v.tolist()))


def test_the_dd2lm_wire_writes_the_bytes_it_always_wrote(wire):
    """The n-joint layout at n = 2 writes the DD2lm's messages byte for byte as the fixed
    2-joint layout did (its bytes, recorded before the generalisation)."""
    from dd2lm_sim.signals import Reference
    z = np.array([0.1, -0.2])
    assert wire.joint_state_bytes(123456789012, z, z * 3).hex() == (
        "000100007b000000140c3a1b010000000000000002000000070000006a6f696e74310000070000006a6f696e74320000020000009a9999999999b93f9a9999999999c9bf0200000000000000343333333333d33f343333333333e3bf00000000")
    assert wire.reference_bytes(123456789012, Reference(z, z * 2, z * 3)).hex() == (
        "000100007b000000140c3a1b010000000000000002000000070000006a6f696e74310000070000006a6f696e743200000100000002000000000000009a9999999999b93f9a9999999999c9bf02000000000000009a9999999999c93f9a9999999999d9bf0200000000000000343333333333d33f343333333333e3bf000000000000000000000000")
    assert wire.volts_bytes(z, "abc").hex() == "0001000001000000040000006162630002000000020000000000000002000000000000009a9999999999b93f9a9999999999c9bf"


@FUZZ
@given(stamps)
def test_clock_bytes_deserialise_with_rclpy(wire, stamp):
    from rosgraph_msgs.msg import Clock
    msg = _rclpy_msg(wire.clock_bytes(stamp), Clock)
    assert msg.clock.sec * 10**9 + msg.clock.nanosec == stamp
    assert wire.clock_bytes(stamp) == _rclpy_bytes(msg)[:len(wire.clock_bytes(stamp))]
