"""The recorder's /tf from robot_description and joint_states (FrameRecorder): one frame per
window of 1/tf_frequency of sample time, the sample that opens it; every sample for 0."""
import numpy as np
import pytest

from dd2lm.nodes.recorder_node import FrameRecorder
from dd2lm.ros.wire import JointWire
from dd2lm_control import interface
from dd2lm_control.bag import TYPESTORE
from dd2lm_sim.rigid_body import urdf


class _Writer:
    def __init__(self):
        self.messages = []

    def write_raw(self, name, t, msgtype, data):
        self.messages.append((name, t, data))


def _recorded(params, frequency, stamps):
    string = TYPESTORE.types["std_msgs/msg/String"]
    description = bytes(TYPESTORE.serialize_cdr(string(data=urdf(params)), "std_msgs/msg/String"))
    writer, wire = _Writer(), JointWire(("joint1", "joint2"))
    frames = FrameRecorder(writer, frequency)
    frames.description(0, description)
    for k, stamp in enumerate(stamps):
        frames.state(stamp, wire.joint_state_bytes(stamp, (0.001 * k, -0.002 * k), (0.0, 0.0)))
    tf = [TYPESTORE.deserialize_cdr(data, interface.TF_TYPE) for name, _, data in writer.messages
          if name == interface.TF]
    return [m.transforms[0].header.stamp.sec * 10**9 + m.transforms[0].header.stamp.nanosec for m in tf]


def test_100_hz_of_lockstep_samples_is_every_tenth_one_from_zero(params):
    stamps = [k * 1_000_000 for k in range(1001)]           # 1 s at 1 kHz
    assert _recorded(params, 100.0, [0] + stamps) == stamps[::10]   # (sample 0 repeated at the start)


def test_real_time_stamps_give_the_first_sample_of_each_window(params):
    rng = np.random.default_rng(2)
    start = 1_766_000_000_123_456_789
    stamps = [start + k * 1_000_000 + int(rng.integers(-200_000, 200_000)) for k in range(2000)]
    written = _recorded(params, 50.0, stamps)
    windows = [s // 20_000_000 for s in stamps]
    assert written == [s for i, s in enumerate(stamps) if i == 0 or windows[i] != windows[i - 1]]
    assert len(written) == pytest.approx(2.0 * 50.0, abs=1)


def test_zero_writes_a_frame_at_every_sample_but_a_repeated_one(params):
    stamps = [k * 1_000_000 for k in range(50)]
    assert _recorded(params, 0.0, [0] + stamps) == stamps
