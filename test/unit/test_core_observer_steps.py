"""The observer node's step schedule (dd2lm_control.cores.observer_steps) on scripted orders.

A fake observer counts its updates: its estimate after n updates has q = (n, 0),
so the published stamps and estimates show exactly which steps ran. The
measured state of tick k has q = (k, 0), the applied voltage of tick k is (k, −k).
"""
import numpy as np

from dd2lm_control.cores import REPEAT
from dd2lm_control.cores.observer_steps import MAX_BRIDGE, ObserverSteps
from dd2lm_sim.signals import JointState

T = 4_000_000  # 250 Hz [ns]


class CountingObserver:
    n_joints = 2

    def __init__(self):
        self.n = 0
        self.calls = []

    def reset(self, q, v):
        self.n = 0
        self.calls.append(("reset", tuple(q), tuple(v)))

    def estimate(self):
        return JointState(np.array([float(self.n), 0.0]), np.zeros(2))

    def update(self, dt, measured, volts):
        self.n += 1
        self.calls.append(("update", dt, measured.q[0], tuple(volts)))
        return self.estimate()


def measured(k):
    return JointState(np.array([float(k), 0.0]), np.zeros(2))


def volts(k):
    return (float(k), -float(k))


def published(estimates):
    """[(stamp in ticks, updates so far)]"""
    return [(stamp / T, int(e.q[0])) for stamp, e in estimates]


def test_first_step_resets_at_the_measured_angles_and_gives_the_start_estimate_too():
    obs = CountingObserver()
    steps = ObserverSteps(obs, T)
    assert steps.state(3 * T, measured(3)) is None
    assert published(steps.applied(3 * T, volts(3))) == [(3, 0), (4, 1)]
    assert obs.calls == [("reset", (3.0, 0.0), (0.0, 0.0)), ("update", T * 1e-9, 3.0, (3.0, -3.0))]
    # the next tick: one update, stamped a tick ahead
    steps.state(4 * T, measured(4))
    assert published(steps.applied(4 * T, volts(4))) == [(5, 2)]
    assert steps.bridged == 0 and not steps.waiting


def test_a_voltage_before_its_state_waits_and_the_step_runs_when_it_comes():
    steps = ObserverSteps(CountingObserver(), T)
    assert steps.applied(0, volts(0)) == [] and steps.waiting
    assert steps.step() == []  # still no state
    steps.state(0, measured(0))
    assert published(steps.step()) == [(0, 0), (1, 1)] and not steps.waiting
    # a voltage whose state is late still waits when the next tick's voltage comes first
    assert steps.applied(T, volts(1)) == []
    assert steps.applied(2 * T, volts(2)) == []
    steps.state(T, measured(1))
    steps.state(2 * T, measured(2))
    assert published(steps.step()) == [(2, 2), (3, 3)]  # ticks 1 and 2, each with its own inputs
    assert steps.bridged == 0 and not steps.waiting
    # a voltage whose state never comes is bridged over once a later tick is complete
    assert steps.applied(3 * T, volts(3)) == []
    steps.state(4 * T, measured(4))
    assert published(steps.applied(4 * T, volts(4))) == [(5, 5)]
    assert steps.bridged == 1 and not steps.waiting


def test_voltages_beyond_keep_are_dropped_oldest_first():
    steps = ObserverSteps(CountingObserver(), T, keep=2)
    for k in range(3):
        assert steps.applied(k * T, volts(k)) == []
    steps.state(0, measured(0))
    assert steps.step() == []  # voltage 0 was dropped
    steps.state(T, measured(1))
    assert published(steps.step()) == [(1, 0), (2, 1)]


def test_missed_ticks_are_bridged_with_the_last_inputs_held_up_to_max_bridge():
    obs = CountingObserver()
    steps = ObserverSteps(obs, T)
    for k in (0, 1):
        steps.state(k * T, measured(k))
        steps.applied(k * T, volts(k))
    steps.state(4 * T, measured(4))
    assert published(steps.applied(4 * T, volts(4))) == [(5, 5)]  # ticks 2, 3 bridged
    assert obs.calls[-3:] == [("update", T * 1e-9, 1.0, (1.0, -1.0))] * 2 + [
        ("update", T * 1e-9, 4.0, (4.0, -4.0))]
    assert steps.bridged == 2
    # a hardware node whose clock moved on by 1000 ticks: at most MAX_BRIDGE are bridged
    steps.state(1004 * T, measured(1004))
    assert published(steps.applied(1004 * T, volts(1004))) == [(1005, 5 + MAX_BRIDGE + 1)]
    assert steps.bridged == 2 + MAX_BRIDGE


def test_repeated_state_is_answered_again_older_samples_and_bad_voltages_are_dropped():
    steps = ObserverSteps(CountingObserver(), T)
    steps.state(0, measured(0))
    steps.applied(0, volts(0))
    assert steps.state(0, measured(0)) is REPEAT  # the lockstep start-up repeats its first sample
    assert steps.applied(0, volts(0)) is None  # the same tick again: dropped
    steps.state(T, measured(1))
    assert steps.applied(None, volts(1)) is None  # no tick in the label
    assert steps.applied(T, (1.0, float("nan"))) is None
    assert steps.applied(T, (1.0, 2.0, 3.0)) is None
    assert published(steps.applied(T, volts(1))) == [(2, 2)]
    assert steps.state(0, measured(0)) is None  # older than the last step: dropped


def test_a_hardware_node_restarted_from_earlier_stamps_is_ignored():
    steps = ObserverSteps(CountingObserver(), T)
    for k in range(5):
        steps.state(k * T, measured(k))
        steps.applied(k * T, volts(k))
    for k in range(5):  # sim time from 0 again
        assert steps.state(k * T, measured(k)) is (REPEAT if k == 4 else None)
        assert steps.applied(k * T, volts(k)) is None
    assert steps.bridged == 0


def test_states_older_than_a_stepped_one_and_beyond_keep_are_dropped():
    steps = ObserverSteps(CountingObserver(), T, keep=3)
    for k in range(5):  # no voltage yet: only the newest three wait
        steps.state(k * T, measured(k))
    assert steps.applied(0, volts(0)) == []  # state 0 is gone
    assert steps.waiting
    assert published(steps.applied(3 * T, volts(3))) == [(3, 0), (4, 1)]
    assert steps.applied(2 * T, volts(2)) is None  # its state was dropped with the step of 3
    assert published(steps.applied(4 * T, volts(4))) == [(5, 2)]


def test_the_schedule_reproduces_the_offline_loop_with_a_real_observer(params):
    """Two ticks through the schedule equal reset + update + update of the observer itself."""
    from dd2lm_control.observer import Observer, observer_form

    form = observer_form(params)

    def make():
        return Observer(form, poles=(-20.0,) * 4)

    steps = ObserverSteps(make(), T)
    direct = make()
    m0 = JointState(np.array([0.1, -0.2]), np.array([0.0, 0.0]))
    m1 = JointState(np.array([0.11, -0.21]), np.array([2.0, -1.0]))
    steps.state(0, m0)
    out0 = steps.applied(0, (1.0, -0.5))
    steps.state(T, m1)
    out1 = steps.applied(T, (2.0, 0.5))
    direct.reset(m0.q, np.zeros(2))
    e0 = direct.estimate()
    e1 = direct.update(T * 1e-9, m0, np.array([1.0, -0.5]))
    e2 = direct.update(T * 1e-9, m1, np.array([2.0, 0.5]))
    assert [s for s, _ in out0 + out1] == [0, T, 2 * T]
    for (_, got), want in zip(out0 + out1, (e0, e1, e2)):
        assert np.array_equal(got.q, want.q) and np.array_equal(got.v, want.v)
