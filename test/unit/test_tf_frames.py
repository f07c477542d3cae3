"""The arm's frames for /tf: the URDF's kinematics (against Pinocchio's own forward kinematics
and the planar arm's geometry) and the CDR bytes (against rosbags' typestore)."""
import numpy as np
import pinocchio as pin
import pytest

from dd2lm_control.bag import TYPESTORE
from dd2lm_control.interface import TF_TYPE
from dd2lm_control.tf_frames import ArmFrames, Transform, tf_message_bytes
from dd2lm_sim.rigid_body import urdf


@pytest.fixture
def frames(params):
    return ArmFrames(urdf(params))


def test_each_link_has_a_frame_moving_on_tf_or_fixed_on_tf_static(frames):
    assert frames.moving == (("base", "link1"), ("link1", "link2"))
    assert [(t.parent, t.child) for t in frames.static] == [("link1", "motor2")]
    children = {c for _, c in frames.moving} | {t.child for t in frames.static}
    assert children | {"base"} == set(frames.links)


SKEW = """<?xml version="1.0"?>
<robot name="skew">
  <link name="a"/>
  <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="c"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.4 -0.5 0.6"/><axis xyz="1 2 -2"/>
    <limit lower="-9" upper="9" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="-0.7 0.05 0.2" rpy="-1.0 0.2 2.5"/><axis xyz="0 1 0"/>
    <limit lower="-9" upper="9" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.mark.parametrize("urdf_of", [lambda p: urdf(p), lambda p: SKEW], ids=["dd2lm", "skewed_axes"])
def test_transforms_equal_pinocchio_forward_kinematics(urdf_of, params, rng):
    frames = ArmFrames(urdf_of(params))
    model, data = frames.model, frames.model.createData()
    for q in rng.uniform(-4, 4, size=(50, 2)):
        pin.framesForwardKinematics(model, data, q)
        for tr in frames.transforms(q):
            want = data.oMf[model.getFrameId(tr.parent)].actInv(data.oMf[model.getFrameId(tr.child)])
            got = pin.XYZQUATToSE3(np.array([*tr.translation, *tr.rotation]))
            assert np.allclose(got.homogeneous, want.homogeneous, atol=1e-12), (q, tr)


def test_link2_sits_at_the_end_of_link1_turned_by_both_angles(frames, params):
    q = (0.7, -1.2)
    t1, t2 = frames.transforms(q)
    assert t1.translation == pytest.approx((0, 0, 0), abs=1e-15)
    assert t2.translation == pytest.approx((params.arm.l1, 0, 0), abs=1e-15)  # in link1's frame
    for tr, angle in ((t1, q[0]), (t2, q[1])):  # about z by the joint angle
        assert tr.rotation == pytest.approx((0, 0, np.sin(angle / 2), np.cos(angle / 2)), abs=1e-15)


def test_tf_message_bytes_are_what_the_typestore_serialises(frames):
    types = TYPESTORE.types
    for stamp, trs in ((1_234_567_891_011, frames.transforms((0.3, -2.0))), (0, list(frames.static)),
                       (5, [Transform("a", "abcdefg", (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0))]), (7, [])):
        sec, nanosec = divmod(stamp, 10**9)
        msg = types[TF_TYPE](transforms=[types["geometry_msgs/msg/TransformStamped"](
            header=types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                               frame_id=t.parent),
            child_frame_id=t.child,
            transform=types["geometry_msgs/msg/Transform"](
                translation=types["geometry_msgs/msg/Vector3"](x=t.translation[0], y=t.translation[1], z=t.translation[2]),
                rotation=types["geometry_msgs/msg/Quaternion"](x=t.rotation[0], y=t.rotation[1], z=t.rotation[2],
                                                               w=t.rotation[3])))
            for t in trs])
        assert tf_message_bytes(stamp, trs) == bytes(TYPESTORE.serialize_cdr(msg, TF_TYPE))


def test_the_packed_tf_bytes_equal_the_general_writer(frames, rng):
    for stamp, q in zip((0, 999_999_999, 10**9, 1_700_000_000_123_456_789), rng.uniform(-3, 3, (4, 2))):
        assert frames.tf_bytes(stamp, q) == tf_message_bytes(stamp, frames.transforms(q))
