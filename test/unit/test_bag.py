"""Bag round trip with rosbags, and the errors a user sees for a wrong bag."""
import numpy as np
import pytest

from dd2lm_control import interface
from dd2lm_control.bag import (
    BagError,
    BagWriter,
    array_msg,
    joint_state_msg,
    read_topics,
    reference_msg,
)


def test_round_trip(tmp_path):
    path = tmp_path / "run"
    t = np.arange(5) * 1e-3 + 2.0
    with BagWriter(path) as bag:
        for i, ti in enumerate(t):
            bag.write(interface.JOINT_STATES, ti, joint_state_msg(ti, [i, -i], [0.5 * i, 1.0]))
            bag.write(interface.REFERENCE, ti, reference_msg(ti, [1, 2], [3, 4], [5, 6]))
            bag.write(interface.APPLIED_VOLTAGE, ti, array_msg([0.1 * i, -0.2]))
    data = read_topics(path, [interface.JOINT_STATES, interface.REFERENCE, interface.APPLIED_VOLTAGE])
    js = data[interface.JOINT_STATES]
    np.testing.assert_allclose(js.t, t - t[0], atol=1e-9)
    np.testing.assert_allclose(js.values["position"][:, 1], -np.arange(5))
    np.testing.assert_allclose(data[interface.REFERENCE].values["acceleration"][0], [5, 6])
    np.testing.assert_allclose(data[interface.APPLIED_VOLTAGE].values["data"][:, 0], 0.1 * np.arange(5))


def test_times_are_sampling_times_not_receive_times(tmp_path):
    """States at their stamps though received late, references received ahead (and one
    sent again, whose last copy counts), applied voltages at the tick of their label."""
    path = tmp_path / "run"
    ticks = 1.0 + np.arange(4) * 1e-3
    with BagWriter(path) as bag:
        for k, tk in enumerate(ticks):
            bag.write(interface.REFERENCE, 1.0, reference_msg(tk, [k, 0], [0, 0], [0, 0]))  # all ahead
        bag.write(interface.REFERENCE, 1.0005, reference_msg(ticks[2], [9, 9], [0, 0], [0, 0]))  # again
        for k, tk in enumerate(ticks):
            bag.write(interface.JOINT_STATES, tk + 0.0007 * (k % 2), joint_state_msg(tk, [k, 0], [0, 0]))
            bag.write(interface.APPLIED_VOLTAGE, tk + 0.0009, _labelled([k, 0], f"tick_ns={round(tk * 1e9)}"))
    data = read_topics(path, [interface.JOINT_STATES, interface.REFERENCE, interface.APPLIED_VOLTAGE])
    for name in (interface.JOINT_STATES, interface.REFERENCE, interface.APPLIED_VOLTAGE):
        np.testing.assert_allclose(data[name].t, ticks - 1.0, atol=1e-9, err_msg=name)
    assert data[interface.REFERENCE].values["position"][:, 0].tolist() == [0, 1, 9, 3]


def _labelled(values, label):
    """An applied_voltage as the hardware node labels it."""
    from dd2lm_control.bag import TYPESTORE
    types = TYPESTORE.types
    dim = types["std_msgs/msg/MultiArrayDimension"](label=label, size=2, stride=2)
    layout = types["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0)
    return types["std_msgs/msg/Float64MultiArray"](layout=layout,
                                                   data=np.asarray(values, dtype=np.float64))


def test_missing_topic_and_bag_are_named(tmp_path):
    path = tmp_path / "run"
    with BagWriter(path) as bag:
        bag.write(interface.JOINT_STATES, 0.0, joint_state_msg(0.0, [0, 0], [0, 0]))
    with pytest.raises(BagError, match=r"no topic /dd2lm/applied_voltage .*it has: /dd2lm/joint_states"):
        read_topics(path, [interface.JOINT_STATES, interface.APPLIED_VOLTAGE])
    with pytest.raises(BagError, match="does not exist"):
        read_topics(tmp_path / "nothing", [interface.JOINT_STATES])
    (tmp_path / "junk").mkdir()
    with pytest.raises(BagError, match="cannot read bag"):
        read_topics(tmp_path / "junk", [interface.JOINT_STATES])
