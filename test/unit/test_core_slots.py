"""The controller's slot matching (dd2lm_control.cores.slots) on scripted message orders.

Samples are tagged: the state of slot k has q = (k, 0), the reference of
slot k q = (100 + k, 0), the estimate of slot k v = (200 + k, 0), so every
match shows which samples it paired.
"""
import numpy as np
import pytest

from dd2lm_control.cores import REPEAT
from dd2lm_control.cores.slots import STALE_SLOTS, Match, SlotMatcher
from dd2lm_sim.signals import JointState, Reference

T = 1_000_000  # 1 kHz [ns]


def state(k):
    return JointState(np.array([float(k), 0.0]), np.zeros(2))


def ref(k):
    return Reference(np.array([100.0 + k, 0.0]), np.zeros(2), np.zeros(2))


def est(k):
    return JointState(np.zeros(2), np.array([200.0 + k, 0.0]))


SAMPLE = {"state": state, "ref": ref, "observed": est}


def feed(m, script, t0=0):
    """Feed ``[(stream, slot), ...]`` stamped t0 + slot·T; every non-None answer as
    (stream, slot, (state slot, ref slot, estimate slot)) or (stream, slot, REPEAT)."""
    out = []
    for stream, k in script:
        got = m.arrive(stream, t0 + k * T, SAMPLE[stream](k))
        if got is REPEAT:
            out.append((stream, k, REPEAT))
        elif got is not None:
            assert isinstance(got, Match) and got.stamp == int(got.state.q[0]) * T + t0
            obs = None if got.observed is None else int(got.observed.v[0]) - 200
            out.append((stream, k, (int(got.state.q[0]), int(got.ref.q[0]) - 100, obs)))
    return out


def counts(m, **expected):
    full = dict(states=0, commands=0, stand_in_commands=0, without_stand_in=0, repeated_states=0,
                late_samples=0, uncommanded_states=0)
    full.update(expected)
    assert m.counters() == full


def test_lockstep_pairs_each_state_with_its_own_reference_and_estimate():
    m = SlotMatcher(T, lockstep=True, observed=True)
    got = feed(m, [("ref", 0), ("ref", 1), ("ref", 2), ("state", 0), ("observed", 0),
                   ("observed", 1), ("state", 1), ("state", 2), ("observed", 2)])
    assert got == [("observed", 0, (0, 0, 0)), ("state", 1, (1, 1, 1)), ("observed", 2, (2, 2, 2))]
    counts(m, states=3, commands=3)
    assert not m.lacks(("ref",))


def test_lockstep_state_waits_for_its_reference_and_says_so():
    m = SlotMatcher(T, lockstep=True, observed=False)
    assert feed(m, [("ref", 0), ("state", 0), ("state", 1)]) == [("state", 0, (0, 0, None))]
    assert m.lacks(("ref",))
    assert feed(m, [("ref", 1)]) == [("ref", 1, (1, 1, None))]
    assert not m.lacks(("ref",))
    counts(m, states=2, commands=2)


@pytest.mark.parametrize("lockstep", [True, False])
def test_a_complete_older_slot_is_commanded_in_lockstep_only(lockstep):
    m = SlotMatcher(T, lockstep=lockstep, observed=True)
    feed(m, [("ref", 0), ("observed", 0), ("state", 0), ("ref", 1), ("ref", 2)])
    # states 1 and 2 come before their estimates: lockstep waits for them; real time
    # commands each at once with estimate 0 standing in (1 and 2 slots old)
    got = feed(m, [("state", 1), ("state", 2), ("observed", 1), ("observed", 2)])
    if lockstep:  # every state gets its own estimate, state 1 too, though 2 has overtaken it
        assert got == [("observed", 1, (1, 1, 1)), ("observed", 2, (2, 2, 2))]
        counts(m, states=3, commands=3)
    else:
        assert got == [("state", 1, (1, 1, 0)), ("state", 2, (2, 2, 0))]
        counts(m, states=3, commands=3, stand_in_commands=2, late_samples=2)


def test_controller_time_and_slots_start_at_the_first_sample_seen():
    m = SlotMatcher(T, lockstep=True, observed=False)
    t0 = 5 * T + 300  # references come first, on a grid offset from 0
    first = m.arrive("ref", t0, ref(0))
    assert first is None and m.slot(t0 + 2 * T + 400) == 2  # rounded to the nearest slot
    m.arrive("ref", t0 + T, ref(1))
    a = m.arrive("state", t0 + 400, state(0))  # 0.4 µs later: the same slot
    b = m.arrive("state", t0 + T - 200, state(1))
    assert a.t == 0.0 and b.t == pytest.approx((T - 600) * 1e-9, abs=1e-15)
    assert int(a.ref.q[0]) == 100 and int(b.ref.q[0]) == 101


def test_real_time_stand_in_is_the_newest_earlier_sample_at_most_stale_slots_old():
    m = SlotMatcher(T, lockstep=False, observed=True)
    refs = [("ref", k) for k in range(0, 40)]
    feed(m, refs)
    assert feed(m, [("observed", 0), ("state", 0)]) == [("state", 0, (0, 0, 0))]
    # the estimate stops: states 1..STALE_SLOTS use estimate 0 (it does not get younger)
    got = feed(m, [("state", k) for k in range(1, STALE_SLOTS + 2)])
    assert got == [("state", k, (k, k, 0)) for k in range(1, STALE_SLOTS + 1)]
    counts(m, states=STALE_SLOTS + 2, commands=STALE_SLOTS + 1, stand_in_commands=STALE_SLOTS,
           without_stand_in=1, uncommanded_states=1)
    # the estimate for the waiting state comes late: that state is commanded after all
    k = STALE_SLOTS + 1
    assert feed(m, [("observed", k)]) == [("observed", k, (k, k, k))]
    # the estimates of slots already commanded with a stand-in are late
    assert feed(m, [("observed", 3)]) == []
    counts(m, states=k + 1, commands=k + 1, stand_in_commands=STALE_SLOTS, without_stand_in=1,
           late_samples=1)


def test_real_time_a_missing_reference_is_stood_in_by_the_previous_one():
    m = SlotMatcher(T, lockstep=False, observed=False)
    got = feed(m, [("ref", 0), ("ref", 1), ("ref", 3), ("state", 0), ("state", 1), ("state", 2),
                   ("state", 3)])
    assert got == [("state", 0, (0, 0, None)), ("state", 1, (1, 1, None)),
                   ("state", 2, (2, 1, None)), ("state", 3, (3, 3, None))]
    counts(m, states=4, commands=4, stand_in_commands=1)


def test_real_time_a_state_overtaken_by_a_newer_one_is_never_commanded():
    m = SlotMatcher(T, lockstep=False, observed=True)
    feed(m, [("ref", k) for k in range(30)])
    # no estimate at all yet: states 20 and 21 wait (no stand-in)
    assert feed(m, [("state", 20), ("state", 21)]) == []
    assert feed(m, [("observed", 20)]) == []  # complete, but 21 has overtaken it
    assert feed(m, [("observed", 21)]) == [("observed", 21, (21, 21, 21))]
    counts(m, states=2, commands=1, without_stand_in=2, uncommanded_states=1)
    # out of order: state 23 before 22; 22 then comes after 23 was commanded: late
    feed(m, [("observed", 22), ("observed", 23)])
    assert feed(m, [("state", 23), ("state", 22)]) == [("state", 23, (23, 23, 23))]
    counts(m, states=3, commands=2, without_stand_in=2, late_samples=1, uncommanded_states=1)


@pytest.mark.parametrize("lockstep", [True, False])
def test_a_repeated_state_is_answered_again_and_a_duplicate_waiting_one_counted_once(lockstep):
    m = SlotMatcher(T, lockstep=lockstep, observed=False)
    assert feed(m, [("ref", 0), ("state", 0), ("state", 0), ("state", 0)]) == [
        ("state", 0, (0, 0, None)), ("state", 0, REPEAT), ("state", 0, REPEAT)]
    assert feed(m, [("ref", 0)]) == []  # a repeated reference is late, not answered
    counts(m, states=1, commands=1, repeated_states=2, late_samples=1)
    m = SlotMatcher(T, lockstep=True, observed=False)
    feed(m, [("ref", 0), ("state", 0), ("state", 1), ("state", 1)])
    counts(m, states=2, commands=1, uncommanded_states=1)  # (waiting for reference 1)


def test_keep_bounds_what_waits_and_the_oldest_goes_first():
    m = SlotMatcher(T, lockstep=True, observed=False, keep=4)
    feed(m, [("ref", k) for k in range(6)])  # references 0 and 1 fall out of the window
    assert list(m.pending["ref"]) == [2, 3, 4, 5]
    assert feed(m, [("state", 0)]) == [] and m.lacks(("ref",))
    m = SlotMatcher(T, lockstep=False, observed=False, keep=4)
    feed(m, [("ref", k) for k in range(6)])
    # real time: state 0's reference is gone and nothing older stands in
    assert feed(m, [("state", 0), ("state", 2)]) == [("state", 2, (2, 2, None))]
    counts(m, states=2, commands=1, without_stand_in=1, uncommanded_states=1)


def test_a_peer_restarted_from_earlier_stamps_is_not_answered_one_continuing_later_is():
    # lockstep: the hardware node restarts its sim time from 0 after slot 5
    m = SlotMatcher(T, lockstep=True, observed=False)
    feed(m, [s for k in range(6) for s in (("ref", k), ("state", k))])
    counts(m, states=6, commands=6)
    got = feed(m, [("state", 0), ("ref", 1), ("state", 1), ("state", 5)])
    assert got == [("state", 5, REPEAT)]  # stamps up to the last slot: late, or answered again
    counts(m, states=6, commands=6, late_samples=3, repeated_states=1)
    # real time: a restarted arm's clock has moved on, off the old grid by 0.3 T
    m = SlotMatcher(T, lockstep=False, observed=False)
    feed(m, [("ref", 0), ("state", 0)])
    t = 5000 * T + 300_000
    assert m.arrive("ref", t, ref(9)) is None
    match = m.arrive("state", t, state(5000))
    assert match.stamp == t and int(match.ref.q[0]) == 109 and match.t == pytest.approx(t * 1e-9)
