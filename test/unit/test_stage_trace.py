"""The per-stage trace (dd2lm/ros/trace.py) and its breakdown (bench/stage_trace.py)."""
import numpy as np

from bench.stage_trace import late_ticks, stages
from dd2lm.ros.trace import ENV, StageTrace, load

T = 1_000_000  # ns


def test_marks_are_written_at_close_and_read_back_first_time_per_stamp(tmp_path):
    trace = StageTrace("dd2lm_controller", {ENV: str(tmp_path)})
    trace.mark("ctl_wake", 5 * T, 5 * T + 300)
    trace.mark("ctl_wake", 5 * T, 5 * T + 900)  # a repeated sample: the first time counts
    trace.mark("ctl_out", 5 * T, 5 * T + 400)
    trace.mark("ctl_out", None)  # no stamp (a malformed message): nothing
    trace.write()
    assert load(tmp_path) == {"dd2lm_controller": {"ctl_wake": {5 * T: 5 * T + 300},
                                                   "ctl_out": {5 * T: 5 * T + 400}}}


def test_off_without_the_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    trace = StageTrace("dd2lm_hw", {})
    trace.mark("due", 1, 2)
    trace.write()
    assert not trace.enabled and trace.rows == [] and list(tmp_path.iterdir()) == []


def test_breakdown_of_one_on_time_and_one_late_tick():
    s0, s1 = 10 * T + 20_000, 11 * T + 30_000  # published 20 and 30 µs after due
    trace = {
        "dd2lm_hw": {"due": {s0: 10 * T, s1: 11 * T},
                     "state_out": {s0: s0 + 5_000, s1: s1 + 5_000},
                     "applied_out": {s0: s0 + 8_000, s1: s1 + 8_000},
                     "cmd_rx": {s0: s0 + 400_000, s1: s1 + 1_100_000}},
        "dd2lm_controller": {"ctl_wake": {s0: s0 + 105_000, s1: s1 + 805_000},
                             "ctl_out": {s0: s0 + 305_000, s1: s1 + 1_005_000}},
        "dd2lm_observer": {"obs_wake": {s0: s0 + 108_000}, "obs_out": {s0: s0 + 308_000}},
    }
    d = stages(trace, T)
    us = {k: v / 1e3 for k, v in d.items()}
    np.testing.assert_array_equal(us["tick lateness (state published - due)"], [25, 35])
    np.testing.assert_array_equal(us["hop hw -> controller (woke - state published)"], [100, 800])
    np.testing.assert_array_equal(us["controller work (command ready - woke)"], [200, 200])
    np.testing.assert_array_equal(us["hop controller -> hw (received - ready)"], [95, 95])
    np.testing.assert_array_equal(us["slack (next due - command received)"], [580, -130])
    assert us["observer work (published - woke)"][0] == 200 and np.isnan(us["observer work (published - woke)"][1])
    lines = late_ticks(d)
    assert lines[0] == "late commands: 1 of 2 ticks"
    assert "the largest excess in 1 of them" in [l for l in lines if "hop hw -> controller" in l][0]
