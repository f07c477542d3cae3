"""Bag round trip with rosbags, and the errors a user sees for a wrong bag."""
import numpy as np
import pytest

from dd2lm_control.bag import BagError, BagWriter, array_msg, joint_state_msg, read_topics, reference_msg


def test_round_trip(tmp_path):
    path = tmp_path / "run"
    t = np.arange(5) * 1e-3 + 2.0
    with BagWriter(path) as bag:
        for i, ti in enumerate(t):
            bag.write("joint_states", ti, joint_state_msg(ti, [i, -i], [0.5 * i, 1.0]))
            bag.write("reference", ti, reference_msg(ti, [1, 2], [3, 4], [5, 6]))
            bag.write("applied_voltage", ti, array_msg([0.1 * i, -0.2]))
    data = read_topics(path, ["joint_states", "reference", "applied_voltage"])
    js = data["joint_states"]
    np.testing.assert_allclose(js.t, t - t[0], atol=1e-9)
    np.testing.assert_allclose(js.stamp, t, atol=1e-9)
    np.testing.assert_allclose(js.values["position"][:, 1], -np.arange(5))
    np.testing.assert_allclose(data["reference"].values["acceleration"][0], [5, 6])
    np.testing.assert_allclose(data["applied_voltage"].values["data"][:, 0], 0.1 * np.arange(5))


def test_missing_topic_and_bag_are_named(tmp_path):
    path = tmp_path / "run"
    with BagWriter(path) as bag:
        bag.write("joint_states", 0.0, joint_state_msg(0.0, [0, 0], [0, 0]))
    with pytest.raises(BagError, match=r"no topic /dd2lm/applied_voltage .*it has: /dd2lm/joint_states"):
        read_topics(path, ["joint_states", "applied_voltage"])
    with pytest.raises(BagError, match="does not exist"):
        read_topics(tmp_path / "nothing", ["joint_states"])
    (tmp_path / "junk").mkdir()
    with pytest.raises(BagError, match="cannot read bag"):
        read_topics(tmp_path / "junk", ["joint_states"])
