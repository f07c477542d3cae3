"""The stack's run summary and run report count every tick the run should have had."""
import json

import numpy as np
import pytest

from dd2lm.stack.summary import run_warnings, summarize
from dd2lm_control import interface
from dd2lm_control.bag import TYPESTORE, BagWriter, joint_state_msg, string_msg
from dd2lm_control.interface import format_label
from dd2lm_control.report import write_report
from dd2lm_control.tick_counts import bag_tick_count
from dd2lm_control.validation import arm_record_from_bag

T = 1_000_000  # [ns] at 1 kHz


def labelled(volts, label):
    types = TYPESTORE.types
    dim = types["std_msgs/msg/MultiArrayDimension"](label=label, size=2, stride=2)
    layout = types["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0)
    return types[interface.ARRAY_TYPE](layout=layout, data=np.asarray(volts, np.float64))


def diagnostics_msg(t, **values):
    """A /diagnostics array with the hardware node's status holding ``values``."""
    types = TYPESTORE.types
    kv = [types["diagnostic_msgs/msg/KeyValue"](key=k, value=str(v)) for k, v in values.items()]
    status = types["diagnostic_msgs/msg/DiagnosticStatus"](
        level=0, name=f"{interface.HW_NODE}: sample clock", message="", hardware_id="sim",
        values=kv)
    sec, nsec = divmod(int(t * 1e9), 1_000_000_000)
    header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec),
                                          frame_id="")
    return types["diagnostic_msgs/msg/DiagnosticArray"](header=header, status=[status])


def stack_bag(path, ticks, final=None):
    """A bag as the stack records it: ``ticks`` = [(stamp, due, state_stamp, mode)] [ns];
    ``final``: the hardware node's final /diagnostics values, written last."""
    with BagWriter(path) as bag:
        bag.write(interface.CONFIG, 0.0, string_msg(json.dumps(
            {"node": "/dd2lm/dd2lm_hw", "parameters": {"rate_hz": 1000.0}})))
        for stamp, due, state, mode in ticks:
            t = stamp * 1e-9
            bag.write(interface.JOINT_STATES, t + 1e-4, joint_state_msg(t, [t, 0.0], [1.0, 0.0]))
            label = format_label(tick_ns=stamp, state_stamp_ns=state, mode=mode, start_ns=0, due_ns=due)
            bag.write(interface.APPLIED_VOLTAGE, t + 2e-4, labelled([1.0, -1.0], label))
        if final is not None:
            bag.write(interface.DIAGNOSTICS, 1.0, diagnostics_msg(1.0, final=True, **final),
                      interface.DIAGNOSTICS_TYPE)


def ten_ticks_one_skipped():
    """Ticks due at 0..9 ms; the one due at 5 ms never ran. Each command answers the tick
    before it: the one at 6 ms answers 4 ms, two periods old."""
    ran = [k for k in range(10) if k != 5]
    ticks = []
    for i, k in enumerate(ran):
        stamp = k * T + 30_000 * (k % 3)  # some lateness
        state = None if i == 0 else ticks[-1][0]
        ticks.append((stamp, k * T, state, "no_command" if i == 0 else "command"))
    return ticks


def test_summary_counts_the_skipped_tick_and_the_one_after_it_as_misses(tmp_path):
    stack_bag(tmp_path / "bag", ten_ticks_one_skipped())
    s = summarize(tmp_path / "bag", 1000.0)
    assert s["ticks"] == 9 and s["gaps"] == 1
    # expected: 0..9 ms; on time: the first (nothing to answer), 1-4, 7-9 ms
    assert (s["expected_ticks"], s["on_time_ticks"], s["skipped_ticks"]) == (10, 8, 1)
    assert s["on_time_fraction"] == 0.8 and s["deadline_misses"] == 2


def test_summary_of_a_run_without_misses_is_one(tmp_path):
    ticks = [(k * T, k * T, None if k == 0 else (k - 1) * T, "no_command" if k == 0 else "command")
             for k in range(20)]
    stack_bag(tmp_path / "bag", ticks)
    s = summarize(tmp_path / "bag", 1000.0)
    assert (s["expected_ticks"], s["on_time_ticks"], s["skipped_ticks"]) == (20, 20, 0)
    assert s["on_time_fraction"] == 1.0 and s["deadline_misses"] == 0


def test_a_real_time_run_that_did_not_hold_its_rate_is_a_warning_and_lockstep_never(tmp_path):
    stack_bag(tmp_path / "bag", ten_ticks_one_skipped())
    s = dict(summarize(tmp_path / "bag", 1000.0), mode="real_time", nominal_rate_hz=1000.0)
    assert s["recorder_missed_ticks"] is None  # no final /diagnostics: the bag's count speaks
    assert run_warnings(s) == ["on time 8 of 10 expected ticks (80.0%; 1 skipped by the hardware "
                               "clock; the bag's count): this host did not hold 1000 Hz; a lower "
                               "--rate, or --lockstep, gives a run it can hold"]
    assert run_warnings(dict(s, mode="lockstep")) == []
    assert run_warnings(dict(s, on_time_ticks=10)) == []  # every expected tick on time: held
    assert run_warnings(dict(s, expected_ticks=0, on_time_ticks=0)) == []  # no ticks counted


def test_ticks_the_recorder_missed_are_a_warning_and_the_rate_is_the_hardware_nodes(tmp_path):
    # the hardware node ran all ten ticks due at 0..9 ms, 10 on time; the bag lacks the one
    # at 5 ms (and so counts the one at 6 ms late): the clock skipped nothing
    stack_bag(tmp_path / "bag", ten_ticks_one_skipped(),
              final={"ticks": 10, "expected_ticks": 10, "on_time_ticks": 10, "skipped_ticks": 0})
    s = dict(summarize(tmp_path / "bag", 1000.0), mode="real_time", nominal_rate_hz=1000.0)
    assert (s["expected_ticks"], s["on_time_ticks"], s["skipped_ticks"]) == (10, 8, 1)  # the bag's
    assert (s["hw_ticks"], s["hw_expected_ticks"], s["hw_on_time_ticks"]) == (10, 10, 10)
    assert s["recorder_missed_ticks"] == 1
    assert run_warnings(s) == ["the bag lacks 1 of the 10 ticks the hardware node ran: the "
                               "recorder did not keep up (the bag's expected_ticks, on_time_ticks "
                               "and skipped_ticks count the ticks it holds; hw_* are the run's)"]
    # the hardware node's own count below target: that is the rate warning's
    stack_bag(tmp_path / "slow", ten_ticks_one_skipped(),
              final={"ticks": 9, "expected_ticks": 12, "on_time_ticks": 6, "skipped_ticks": 3})
    s = dict(summarize(tmp_path / "slow", 1000.0), mode="real_time", nominal_rate_hz=1000.0)
    assert s["recorder_missed_ticks"] == 0
    assert run_warnings(s) == ["on time 6 of 12 expected ticks (50.0%; 3 skipped by the hardware "
                               "clock; the hardware node's count): this host did not hold 1000 Hz; "
                               "a lower --rate, or --lockstep, gives a run it can hold"]


def test_report_states_the_expected_ticks_in_summary_md(tmp_path):
    stack_bag(tmp_path / "bag", ten_ticks_one_skipped())
    assert bag_tick_count(tmp_path / "bag").fields() == {
        "expected_ticks": 10, "on_time_ticks": 8, "skipped_ticks": 1, "on_time_fraction": 0.8}
    write_report(arm_record_from_bag(tmp_path / "bag"), tmp_path / "out", 24.0)
    md = (tmp_path / "out" / "summary.md").read_text()
    assert ("Sample clock: 10 ticks expected at 1000 Hz from the first counted tick to the last, "
            "9 ran, 1 skipped; 8 on time") in md
    assert "on-time fraction 80.00% of the expected ticks" in md


@pytest.mark.parametrize("config", [False, True])
def test_report_of_an_offline_bag_has_no_tick_paragraph(tmp_path, config):
    from dd2lm_control.bag import array_msg
    with BagWriter(tmp_path / "bag") as bag:
        if config:
            bag.write(interface.CONFIG, 0.0, string_msg(json.dumps({"controller": "pd"})))
        for k in range(5):
            bag.write(interface.JOINT_STATES, k * 1e-3, joint_state_msg(k * 1e-3, [0, 0], [0, 0]))
            bag.write(interface.APPLIED_VOLTAGE, k * 1e-3, array_msg([0.0, 0.0]))
    assert bag_tick_count(tmp_path / "bag") is None
    write_report(arm_record_from_bag(tmp_path / "bag"), tmp_path / "out", 24.0)
    assert "Sample clock" not in (tmp_path / "out" / "summary.md").read_text()
