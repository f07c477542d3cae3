"""The hardware node's fail-safe guard and the command provenance labels (no ROS)."""
import math

import numpy as np
import pytest

from dd2lm_control.interface import format_label, parse_label, stamp_field
from dd2lm_hw.failsafe import CommandGuard

T = 1e-3  # sample period [s]


def guard(**kw):
    return CommandGuard(command_timeout=3 * T, v_max=24.0, reject_above=100.0, **kw)


def test_zero_volts_before_any_command():
    d = guard().decide(0.0)
    assert d.mode == "no_command" and np.all(d.volts == 0.0)


@pytest.mark.parametrize("bad, why", [
    ([math.nan, 1.0], "not finite"), ([1.0, math.inf], "not finite"), ([1.0], "wrong length"),
    ([1.0, 2.0, 3.0], "wrong length"), ([], "wrong length"), ([150.0, 0.0], "outside"),
    (["x", 1.0], "not a number"),
])
def test_bad_commands_are_rejected_counted_and_never_applied(bad, why):
    g = guard()
    assert g.submit([3.0, -4.0], 0.0, 7)
    assert not g.submit(bad, 0.0005, 8)
    assert g.stats.rejected == 1 and why in g.stats.last_rejection
    d = g.decide(0.001)
    assert d.mode == "command" and d.volts.tolist() == [3.0, -4.0] and d.state_stamp_ns == 7


def test_output_is_clamped_to_the_amplifier_limit_and_counted():
    g = guard()
    g.submit([30.0, -99.0], 0.0)
    d = g.decide(0.0)
    assert d.volts.tolist() == [24.0, -24.0] and d.saturated and g.stats.saturated_ticks == 1


def test_timeout_after_three_periods_without_a_valid_command():
    g = guard()
    g.submit([5.0, 5.0], 0.0, 1)
    for k in range(1, 4):  # 1, 2, 3 periods later: still the command
        assert g.decide(k * T).mode == "command"
    d = g.decide(4 * T)
    assert d.mode == "timeout" and np.all(d.volts == 0.0)
    g.submit([math.nan, 0.0], 4 * T)  # a rejected command does not revive the output
    assert g.decide(4.5 * T).mode == "timeout"
    g.submit([1.0, 1.0], 5 * T)
    assert g.decide(5 * T).mode == "command"


def test_shutdown_is_final():
    g = guard()
    g.submit([5.0, 5.0], 0.0)
    g.shutdown()
    g.submit([5.0, 5.0], 0.0)
    d = g.decide(0.0)
    assert d.mode == "shutdown" and np.all(d.volts == 0.0)


def test_joint_range_stop():
    g = guard(joint_min=[-1.0, -1.0], joint_max=[1.0, 1.0])
    g.submit([5.0, 5.0], 0.0)
    assert g.decide(0.0, [0.5, -0.5]).mode == "command"
    d = g.decide(0.0, [0.5, -1.2])
    assert d.mode == "joint_limit" and np.all(d.volts == 0.0) and g.stats.limit_ticks == 1


def test_timeout_must_be_positive():
    with pytest.raises(ValueError, match="command_timeout"):
        CommandGuard(command_timeout=0.0)


def test_labels_round_trip():
    label = format_label(tick_ns=5_000_000, state_stamp_ns=None, mode="timeout")
    fields = parse_label(label)
    assert fields == {"tick_ns": "5000000", "state_stamp_ns": "none", "mode": "timeout"}
    assert stamp_field(fields, "tick_ns") == 5_000_000 and stamp_field(fields) is None
    assert parse_label("garbage") == {}
