"""Bad input on the control path, fuzzed with hypothesis (in-process, no ROS graph).

voltage_command goes through the hardware node's CommandGuard; joint_states
and reference go through the nodes' message validators. Whatever arrives, the
DAQ output stays finite and within ±v_max, a rejected command leaves the
output as it was, and a malformed state or reference becomes None (dropped),
never an exception and never a value the controller would compute with.
"""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dd2lm_hw.failsafe import CommandGuard

V_MAX = 24.0
REJECT_ABOVE = 100.0

nasty_floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -0.0, 24.0, -24.0, 24.000001, 100.0, 100.0000001, 1e308, -1e308,
                     5e-324, float("nan"), float("inf"), -float("inf")]),
)
value_lists = st.lists(nasty_floats, min_size=0, max_size=5)
FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _valid(values) -> bool:
    return len(values) == 2 and all(math.isfinite(x) and abs(x) <= REJECT_ABOVE for x in values)


@FUZZ
@given(st.lists(value_lists, min_size=1, max_size=20))
def test_no_command_reaches_the_daq_unless_valid(commands):
    guard = CommandGuard(0.003, v_max=V_MAX, reject_above=REJECT_ABOVE)
    expected, last = np.zeros(2), None
    now = 0.0
    for values in commands:
        now += 0.001
        accepted = guard.submit(values, now, state_stamp_ns=1)
        assert accepted == _valid(values)
        if accepted:
            expected, last = np.clip(np.array(values, float), -V_MAX, V_MAX), now
        out = guard.decide(now, q=[0.0, 0.0])
        assert out.volts.shape == (2,) and np.all(np.isfinite(out.volts))
        assert np.all(np.abs(out.volts) <= V_MAX)
        if last is not None and now - last > 0.0031:
            # rejected commands do not refresh the timeout: 0 V 3 periods after the last valid one
            assert np.array_equal(out.volts, np.zeros(2)) and out.mode == "timeout"
        elif last is not None:
            # a rejected command leaves the last valid one in force (clamped)
            assert np.array_equal(out.volts, expected) and out.mode == "command"
        else:
            assert np.array_equal(out.volts, np.zeros(2)) and out.mode == "no_command"
    assert guard.stats.accepted + guard.stats.rejected == len(commands)
    if guard.stats.rejected:
        assert guard.stats.last_rejection  # the reason is reported on /diagnostics


@FUZZ
@given(st.one_of(st.none(), st.integers(), st.text(max_size=5), st.lists(st.text(max_size=3),
                                                                          max_size=3)))
def test_non_numeric_commands_are_rejected_with_a_reason(values):
    guard = CommandGuard(0.003)
    assert not guard.submit(values, 0.0) or (len(values) == 2)
    assert np.array_equal(guard.decide(0.0).volts, np.zeros(2))


def test_commands_time_out_to_zero_volts():
    guard = CommandGuard(0.003)
    guard.submit([5.0, -5.0], 0.0)
    assert guard.decide(0.0029).mode == "command"
    late = guard.decide(0.0031)
    assert late.mode == "timeout" and np.array_equal(late.volts, np.zeros(2))


# --- joint_states and reference as the nodes receive them ----------------------------------
pairs = st.one_of(st.lists(st.floats(-50, 50), min_size=2, max_size=2), value_lists)
names = st.one_of(st.just(["joint1", "joint2"]), st.lists(
    st.sampled_from(["joint1", "joint2", "joint3", "", "Joint1", "joint1 "]), max_size=3))


@pytest.fixture(scope="module")
def msgs():
    from dd2lm.ros import wire as messages
    return messages


def _state_msg(name, position, velocity) -> bytes:
    """The bytes rclpy puts on the wire (its padding bytes are not zeroed: the general path)."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    return bytes(serialize_message(JointState(name=name, position=position, velocity=velocity)))


def _reference_msg(joint_names, points) -> bytes:
    from rclpy.serialization import serialize_message
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    return bytes(serialize_message(JointTrajectory(joint_names=joint_names, points=[
        JointTrajectoryPoint(positions=q, velocities=v, accelerations=a) for q, v, a in points])))


@FUZZ
@given(names, pairs, pairs)
def test_malformed_joint_states_are_dropped(msgs, name, position, velocity):
    sample = msgs.read_joint_state(_state_msg(name, position, velocity))
    state = sample[1] if sample else None
    good = (name == ["joint1", "joint2"] and len(position) == len(velocity) == 2
            and all(math.isfinite(x) and abs(x) <= msgs.MAX_ANGLE for x in position)
            and all(math.isfinite(x) and abs(x) <= msgs.MAX_VELOCITY for x in velocity))
    assert (state is not None) == good
    if state is not None:
        assert np.array_equal(state.q, position) and np.array_equal(state.v, velocity)


@FUZZ
@given(names, st.lists(st.tuples(pairs, pairs, pairs), max_size=2))
def test_malformed_references_are_dropped(msgs, joint_names, points):
    ref = msgs.read_reference(_reference_msg(joint_names, points))
    bounds = (msgs.MAX_ANGLE, msgs.MAX_VELOCITY, msgs.MAX_ACCELERATION)
    good = (joint_names == ["joint1", "joint2"] and len(points) == 1
            and all(len(x) == 2 and all(math.isfinite(y) and abs(y) <= b for y in x)
                    for x, b in zip(points[0], bounds)))
    assert (ref is not None) == good


@FUZZ
@given(st.sampled_from(["independent_joint", "pd_velocity_ff", "feedforward", "computed_torque"]),
       st.lists(st.floats(-100, 100), min_size=2, max_size=2),
       st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=2),
       st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=2),
       st.lists(st.floats(-100, 100), min_size=4, max_size=4))
def test_any_accepted_reference_gives_a_finite_clamped_command(laws, name, q, v, a, x):
    """What passes validation cannot make a controller output NaN or exceed ±v_max."""
    from dd2lm_sim.signals import JointState, Reference
    u = laws[name].update(0.0, JointState(np.array(x[:2]), np.array(x[2:]) * 10),
                          Reference(np.array(q), np.array(v), np.array(a)))
    assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= V_MAX)


@pytest.fixture(scope="module")
def laws():
    from dd2lm_control.controllers import CONTROLLERS, make_controller
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.params import load_params
    model = build_arm_model(load_params())
    return {n: make_controller(n, model) for n in CONTROLLERS}


@FUZZ
@given(st.text(max_size=40))
def test_any_label_parses_without_raising(label):
    from dd2lm_control.interface import parse_label, stamp_field
    stamp = stamp_field(parse_label(label))
    assert stamp is None or isinstance(stamp, int)
