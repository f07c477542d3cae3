"""The input watchdog's bookkeeping (dd2lm.ros.watchdog.InputWatch) with a scripted clock."""
import math

import pytest

from dd2lm.ros.watchdog import InputWatch


def test_inputs_go_stale_after_the_timeout_and_before_their_first_message():
    now = [10.0]
    w = InputWatch(("joint_states", "reference"), 0.1, clock=lambda: now[0])
    assert w.stale() == ("joint_states", "reference")
    assert w.ages() == {"joint_states": math.inf, "reference": math.inf}
    w.seen("joint_states")
    now[0] += 0.05
    w.seen("reference")
    assert w.stale() == () and w.ages()["joint_states"] == pytest.approx(0.05)
    now[0] += 0.08
    assert w.stale() == ("joint_states",)  # 0.13 s since its last message
    w.forget("joint_states")
    assert w.stale() == () and w.count == {"reference": 1}
    with pytest.raises(ValueError, match="timeout = 0 must be > 0 s"):
        InputWatch(("a",), 0)
