"""The trajectory node's schedule (dd2lm_control.cores.reference_schedule) with a scripted clock.

The fake profile's reference at profile time t has q = (t, t), so each
reference shows the profile time it was computed for.
"""
import numpy as np
import pytest

from dd2lm_control.cores import REPEAT
from dd2lm_control.cores.reference_schedule import ReferenceSchedule
from dd2lm_sim.signals import Reference

T = 1_000_000  # 1 kHz [ns]
B = 20


class TimeProfile:
    def sample(self, t):
        return Reference(np.array([t, t]), np.zeros(2), np.zeros(2))


class Clock:
    def __init__(self, now=0):
        self.now = now

    def __call__(self):
        return self.now


def ticks(batch, grid=0):
    """[(tick index on the grid, profile time [s])]"""
    out = []
    for stamp, ref in batch:
        assert (stamp - grid) % T == 0
        out.append(((stamp - grid) // T, round(float(ref.q[0]), 9)))
    return out


def real_time(now=0, **kw):
    clock = Clock(now)
    return ReferenceSchedule(TimeProfile(), T, clock=clock, **kw), clock


def test_real_time_learns_the_grid_then_holds_the_start_until_the_run_starts():
    grid = 7 * T + 250_000  # the hardware node's ticks, off our 0
    s, clock = real_time(grid + 300_000)
    assert s.applied(None, None) == [] and s.top_up() == []  # nothing known yet
    # a handshake sample: the grid, not the start; the profile is held at its start
    assert ticks(s.applied(grid, None), grid) == [(k, 0.0) for k in range(1, B + 1)]
    assert not s.started
    clock.now += B // 2 * T  # the timer, half a burst later: the next B/2 only
    assert ticks(s.top_up(), grid) == [(k, 0.0) for k in range(B + 1, B + B // 2 + 1)]
    assert s.top_up() == []  # the clock has not moved: nothing new


def test_real_time_learning_the_start_resends_timed_from_it_and_stops_listening():
    grid = 3 * T
    s, clock = real_time(grid + 100)
    s.applied(grid, None)
    start = grid + 5 * T  # the first counted tick
    clock.now = start + 2 * T + 100
    got = ticks(s.applied(start + 2 * T, start), start)
    assert got == [(k, round(k * T * 1e-9, 9)) for k in range(3, 3 + B)]
    assert s.started
    assert s.applied(start + 3 * T, start) == []  # later labels are ignored
    clock.now += 5 * T
    assert ticks(s.top_up(), start) == [(k, round(k * T * 1e-9, 9)) for k in range(3 + B, 8 + B)]


def test_a_restarted_node_picks_the_profile_up_where_the_run_is():
    start = 1_000 * T
    s, clock = real_time(start + 12_345 * T + 10, time_offset=0.5)
    got = ticks(s.applied(start + 12_345 * T, start), start)
    assert got[0] == (12_346, pytest.approx(12.346 + 0.5)) and len(got) == B


def test_a_late_timer_sends_only_the_ticks_still_ahead():
    s, clock = real_time(50)
    s.applied(0, 0)
    clock.now = 100 * T + 50  # the timer stalled for 100 ticks
    assert [k for k, _ in ticks(s.top_up())] == list(range(101, 101 + B))


def test_lockstep_follows_the_samples_and_keeps_b_to_2b_ahead():
    s = ReferenceSchedule(TimeProfile(), T, time_offset=0.25)
    t0 = 40 * T
    first = ticks(s.state(t0), t0)
    assert first == [(k, round(0.25 + k * T * 1e-9, 9)) for k in range(0, B + 1)]  # its own too
    assert [k for k, _ in ticks(s.state(t0 + T), t0)] == list(range(B + 1, 2 * B + 1))
    for k in range(2, B + 1):  # B … 2B ahead: nothing to send until the next burst is due
        assert s.state(t0 + k * T) == []
    assert [k for k, _ in ticks(s.state(t0 + (B + 1) * T), t0)] == list(range(2 * B + 1, 3 * B + 1))
    # a sample that skips ahead far: the references start just after it
    assert [k for k, _ in ticks(s.state(t0 + 500 * T), t0)] == list(range(501, 501 + B))


def test_lockstep_repeated_sample_is_answered_again_and_an_earlier_one_ignored():
    s = ReferenceSchedule(TimeProfile(), T)
    s.state(0)
    assert s.state(0) is REPEAT  # the start-up repeats its first sample
    s.state(T)
    assert s.state(T) is REPEAT and s.state(0) == []  # a hardware node restarted from 0
