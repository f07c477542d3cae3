"""A node sees its inputs come at another period than its own (dd2lm_control.cores.input_period)."""
import numpy as np
import pytest

from dd2lm_control.cores.input_period import OVERRUN_HINT, TOLERANCE, WINDOW, PeriodWatch

MS = 1_000_000  # [ns]


def feed(watch, name, stamps):
    return [m for m in (watch.arrive(name, s) for s in stamps) if m is not None]


def test_the_hardware_at_1_khz_seen_by_a_node_at_250_hz_is_reported_once():
    watch = PeriodWatch(4 * MS, ["joint_states"])
    messages = feed(watch, "joint_states", [k * MS for k in range(WINDOW)])
    assert messages == [] and not watch.decided("joint_states")  # WINDOW differences first
    messages = feed(watch, "joint_states", [k * MS for k in range(WINDOW, 5 * WINDOW)])
    assert messages == ["joint_states comes every 1 ms (1000 Hz) but this node runs every 4 ms "
                        "(250 Hz, rate_hz): give every node of the stack the same rate_hz" + OVERRUN_HINT]
    assert watch.mismatched == {"joint_states"}
    assert watch.values() == {"joint_states_period_ms": "1.000", "rate_mismatch": "joint_states"}


def test_a_slower_input_and_its_recovery():
    watch = PeriodWatch(MS, ["reference", "joint_states"])
    stamps = [4 * k * MS for k in range(WINDOW + 1)]
    assert feed(watch, "reference", stamps) == [
        "reference comes every 4 ms (250 Hz) but this node runs every 1 ms (1000 Hz, rate_hz): "
        "give every node of the stack the same rate_hz" + OVERRUN_HINT]
    start = stamps[-1]
    assert feed(watch, "reference", [start + k * MS for k in range(1, WINDOW + 1)]) == [
        "reference now comes every 1 ms (1000 Hz), this node's period"]
    assert watch.mismatched == set() and watch.values()["joint_states_period_ms"] == ""


def test_jitter_lost_samples_repeats_and_restarts_are_no_mismatch(rng):
    """Real-time stamps jitter by up to a third of a period; a tenth of the samples are lost,
    some ticks skipped, some samples repeated and a peer restarts from earlier stamps."""
    watch = PeriodWatch(MS, ["joint_states"])
    k = np.arange(20 * WINDOW)
    keep = rng.random(len(k)) > 0.1
    stamps = (k * MS + rng.uniform(0, 0.33 * MS, len(k)).astype(int))[keep].tolist()
    stamps[100:100] = [stamps[99]] * 3  # repeated
    stamps[300:300] = [s - 200 * MS for s in stamps[200:260]]  # a restarted peer's older stamps
    assert feed(watch, "joint_states", stamps) == []
    assert watch.periods["joint_states"] == pytest.approx(MS, rel=0.2)


def test_the_tolerance_is_relative():
    for factor, wrong in ((1 + 0.9 * TOLERANCE, False), (1 + 1.1 * TOLERANCE, True)):
        watch = PeriodWatch(MS, ["x"])
        period = int(factor * MS)
        feed(watch, "x", [k * period for k in range(WINDOW + 1)])
        assert (watch.mismatched == {"x"}) is wrong, factor
    with pytest.raises(ValueError, match="period_ns = 0"):
        PeriodWatch(0, ["x"])


def test_stamps_missing_from_a_label_are_ignored():
    watch = PeriodWatch(MS, ["voltage_command"])
    assert feed(watch, "voltage_command", [None] * (2 * WINDOW)) == []
    assert not watch.decided("voltage_command")
