"""The recorder's split bag: readable by rosbags at every instant, complete when closed."""
import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from dd2lm_control import interface
from dd2lm_control.bag import TYPESTORE, array_msg, joint_state_msg, read_topics
from dd2lm_control.split_bag import SplitBagWriter


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def _write(writer, clock, n, start=0):
    for k in range(start, start + n):
        t = 1.0 + 1e-3 * k
        writer.write(interface.JOINT_STATES, t, joint_state_msg(t, [k, 0.0], [0.0, 0.0]))
        writer.write(interface.APPLIED_VOLTAGE, t, array_msg([float(k), 0.0]))
        clock.t += 1e-3


def _stamps(bag):
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        out = [reader.deserialize(raw, c.msgtype).position[0]
               for c, _, raw in reader.messages() if c.topic == interface.topic_name(interface.JOINT_STATES)]
        assert reader.message_count in (2 * len(out) - 1, 2 * len(out))
    return out


def test_a_closed_split_bag_holds_every_message_in_order(tmp_path):
    clock = FakeClock()
    with SplitBagWriter(tmp_path / "bag", split_period=0.25, clock=clock) as w:
        _write(w, clock, 1000)
    assert w.splits == 4
    assert _stamps(tmp_path / "bag") == list(range(1000))
    series = read_topics(tmp_path / "bag", [interface.JOINT_STATES, interface.APPLIED_VOLTAGE])
    assert np.array_equal(series[interface.APPLIED_VOLTAGE].values["data"][:, 0], np.arange(1000))
    assert not list((tmp_path / "bag").glob(".open-*"))


def test_an_abandoned_writer_leaves_the_closed_splits_readable(tmp_path):
    """What a SIGKILL leaves: the open split is lost, every closed one reads."""
    clock = FakeClock()
    w = SplitBagWriter(tmp_path / "bag", split_period=0.25, clock=clock)
    _write(w, clock, 900)  # 3 closed splits and one open, never closed
    assert w.splits == 3 and list((tmp_path / "bag").glob(".open-*"))
    got = _stamps(tmp_path / "bag")
    assert got == list(range(len(got))) and 749 <= len(got) <= 751


def test_no_message_still_gives_a_valid_empty_bag(tmp_path):
    SplitBagWriter(tmp_path / "bag").close()
    with AnyReader([tmp_path / "bag"], default_typestore=TYPESTORE) as reader:
        assert reader.message_count == 0


def test_split_period_must_be_positive(tmp_path):
    with pytest.raises(ValueError, match="split_period"):
        SplitBagWriter(tmp_path / "bag", split_period=0.0)
