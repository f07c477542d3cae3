"""The hardware node's sample clock (dd2lm_hw.sample_clock) with a scripted DAQ and clocks.

The fake DAQ's arm sits at q = (t, 0) after t seconds of advance, so each
sample's angle tells how far the arm had moved when it was read; it logs
every read, write and advance in order.
"""
import numpy as np
import pytest

from dd2lm_hw.calibration import Calibration
from dd2lm_hw.failsafe import CommandGuard
from dd2lm_hw.sample_clock import (
    ANSWERED,
    REPUBLISH,
    START_REPUBLISH,
    STEP,
    SampleClock,
    TickRecord,
    TickStats,
    answers_previous,
    count_ticks,
    next_tick,
)

RATE = 1000.0
T = 1_000_000  # [ns]


class FakeDaq:
    """``limit`` [V]: the most the fake amplifiers apply (the monitor shows it)."""

    def __init__(self, calibration, limit=np.inf):
        self.calibration = calibration
        self.limit = limit
        self.t = 0.0
        self.ao = np.zeros(2)
        self.log = []
        self.closed = False

    def read_inputs(self):
        self.log.append(("read", round(self.t * 1e3, 6)))
        return self.calibration.to_inputs((self.t, 0.0), (0.0, 0.0))

    def read_monitor(self):
        self.log.append(("monitor", round(self.t * 1e3, 6)))
        applied = np.clip(self.calibration.dac_to_motor(self.ao), -self.limit, self.limit)
        return applied * self.calibration.vmon_divider

    def write_outputs(self, volts):
        self.ao = np.asarray(volts, float)
        self.log.append(("write", tuple(round(float(v), 9) for v in volts)))

    def advance(self, dt):
        self.t += dt
        self.log.append(("advance", round(dt * 1e3, 6)))

    def close(self):
        self.closed = True


class Ns:
    """A scripted clock [ns] (the node's) and wall clock [s]."""

    def __init__(self, now=0):
        self.now = now

    def __call__(self):
        return self.now


def make(params, lockstep=False, duration=0.0, timeout=3e-3, wall=None, limit=np.inf, **kw):
    cal = Calibration(params)
    daq = FakeDaq(cal, limit)
    clock = Ns()
    guard = CommandGuard(timeout, v_max=24.0, reject_above=100.0)
    sc = SampleClock(daq, cal, guard, RATE, lockstep=lockstep, duration=duration, clock=clock,
                     monotonic=wall or (lambda: 0.0), **kw)
    return sc, daq, clock


def angle(sample):
    return round(float(sample.state.q[0]) * 1e3, 6)  # arm time in ms


# --- statistics and the tick schedule ----------------------------------------------------------
def test_tick_stats_count_every_expected_tick_and_skipped_ones_as_misses():
    s = TickStats(T)
    assert s.tick(10 * T, 10 * T, True) == 0
    assert s.tick(11 * T + 200, 11 * T, True) == 200  # lateness against its due time
    assert s.tick(14 * T + 50, 14 * T, False) == 50  # ticks due at 12 and 13 never ran
    c = s.count
    assert (c.expected, c.present, c.skipped, c.on_time, c.misses) == (5, 3, 2, 2, 3)
    assert c.fraction == 2 / 5  # (over the ticks that ran it would be 2/3)
    assert (s.ticks, s.skipped, s.deadline_misses) == (3, 2, 3)
    assert c.fields() == {"expected_ticks": 5, "on_time_ticks": 2, "skipped_ticks": 2,
                          "on_time_fraction": 0.4}
    rate, late_us, expected, skipped = s.window(14 * T)
    assert rate == pytest.approx(3 / 4e-3) and late_us == 0.2 and (expected, skipped) == (5, 2)
    s.tick(15 * T, 15 * T, True)
    assert s.window(15 * T)[2:] == (1, 0)  # the next window counts its own ticks only


def test_a_tick_is_on_time_when_it_answers_the_tick_due_one_period_before():
    assert answers_previous("no_command", None, 0, None, T)  # the first sample: nothing to answer
    assert answers_previous("command", 5 * T + 7, 6 * T, (5 * T + 7, 5 * T), T)
    assert not answers_previous("timeout", None, 6 * T, (5 * T + 7, 5 * T), T)
    assert not answers_previous("command", 4 * T, 6 * T, (5 * T + 7, 5 * T), T)  # an older state
    # after a skipped tick the command answers a state two periods old: late too
    assert not answers_previous("command", 5 * T, 7 * T, (5 * T, 5 * T), T)


def test_count_ticks_of_a_bag_counts_as_the_clock_does():
    """Records in publishing order: a handshake, then ticks with one skipped (due 4T)."""
    rec = [TickRecord(0, 0, None, "handshake"), TickRecord(T + 3, T, None, "handshake"),
           TickRecord(2 * T + 9, 2 * T, T + 3, "command"),   # answers the last handshake sample
           TickRecord(3 * T, 3 * T, 2 * T + 9, "command"),
           TickRecord(5 * T + 400, 5 * T, 3 * T, "command"),  # after the skip: two periods old
           TickRecord(6 * T, 6 * T, 5 * T + 400, "command"),
           TickRecord(6 * T + 10, 6 * T + 10, None, "shutdown")]
    c = count_ticks(rec, T)
    assert (c.expected, c.present, c.skipped, c.on_time) == (5, 4, 1, 3)
    assert c.fraction == 3 / 5
    # the clock itself, fed the same ticks, agrees
    s = TickStats(T)
    previous = (rec[1].stamp, rec[1].due)
    for r in rec[2:6]:
        s.tick(r.stamp, r.due, answers_previous(r.mode, r.state_stamp, r.due, previous, T))
        previous = (r.stamp, r.due)
    assert s.count.fields() == c.fields()


def test_next_tick_keeps_the_grid_and_skips_the_slots_a_late_tick_missed():
    assert next_tick(5 * T, 5 * T + 300, T) == 6 * T
    assert next_tick(5 * T, 6 * T, T) == 6 * T
    assert next_tick(5 * T, 8 * T + 1, T) == 9 * T


# --- real time ---------------------------------------------------------------------------------
def test_real_time_tick_outputs_first_and_the_arm_moves_after(params):
    sc, daq, clock = make(params)
    sc.start(handshake=False)
    first = sc.tick()
    assert (first.stamp, first.state_stamp, first.mode, first.start, angle(first)) == (0, None, "no_command", 0, 0)
    assert daq.log == [("read", 0.0), ("write", (0.0, 0.0)), ("monitor", 0.0)]  # nothing moved
    sc.move_on()
    assert daq.log[-1] == ("advance", 1.0)
    # a command for the state at 0, received half a period later, applies at the next tick
    assert sc.command([2.4, -1.2], 0, received=T // 2) is None  # real time: nothing to do now
    clock.now = T
    s = sc.tick()
    assert (s.stamp, s.state_stamp, s.mode, angle(s)) == (T, 0, "command", 1.0)
    assert s.applied == pytest.approx([2.4, -1.2])
    assert daq.log[-2:] == [("write", (1.0, -0.5)), ("monitor", 1.0)]  # DAC volts = motor volts / gain
    assert sc.stats.deadline_misses == 0 and sc.stats.ticks == 2


def test_applied_voltage_is_what_the_monitor_reads_after_the_output_is_written(params):
    """The amplifiers limit at 5 V: the DAC asks for 12 V, the tick reports the 5 V applied."""
    sc, daq, clock = make(params, limit=5.0)
    sc.start(handshake=False)
    sc.tick(0)
    sc.move_on()
    sc.command([12.0, -3.0], 0, received=T // 2)
    clock.now = T
    s = sc.tick(T)
    assert daq.log[-2:] == [("write", (5.0, -1.25)), ("monitor", 1.0)]  # the demand: 12 V, -3 V
    assert s.applied == pytest.approx([5.0, -3.0])


def test_real_time_a_late_tick_lets_the_arm_catch_up_first_and_counts_the_skips(params):
    sc, daq, clock = make(params)
    sc.start(handshake=False)
    sc.tick(0)
    sc.move_on()  # the arm is at 1 ms
    clock.now = 3 * T + T // 5  # the tick due at 3T runs 0.2 periods late; 1T and 2T never ran
    s = sc.tick(3 * T)
    catch_up = [("advance", round(2.2 / 3, 6))] * 3  # (in steps of at most one period)
    assert daq.log[-6:] == catch_up + [("read", 3.2), ("write", (0.0, 0.0)), ("monitor", 3.2)]
    assert (s.stamp, s.due) == (3 * T + T // 5, 3 * T)
    assert angle(s) == 3.2 and sc.stats.skipped == 2 and sc.stats.window_late_max == T // 5
    assert sc.stats.deadline_misses == 3  # the two skipped ticks, and it applied no answer
    sc.move_on()
    assert daq.log[-1] == ("advance", 1.0)
    # the answer to the late sample comes in time for the next tick: on time
    sc.command([1.0, 1.0], s.stamp, received=4 * T - 10)
    clock.now = 4 * T
    s = sc.tick(4 * T)
    assert (s.mode, s.state_stamp) == ("command", 3 * T + T // 5)
    assert sc.stats.deadline_misses == 3 and sc.stats.skipped == 2 and sc.stats.ticks == 3
    assert sc.stats.count.expected == 5 and sc.stats.count.on_time == 2


def run_ticks(sc, clock, dues):
    for due in dues:
        clock.now = due
        sc.tick(due)
        sc.move_on()


def test_real_time_a_window_with_more_than_one_in_twenty_ticks_skipped_is_an_overrun(params):
    sc, daq, clock = make(params)
    sc.start(handshake=False)
    run_ticks(sc, clock, [k * T for k in range(100)])  # every tick ran
    assert sc.report()["overrun"] == "" and sc.report()["window_skipped_ticks"] == 0
    run_ticks(sc, clock, [k * T for k in range(100, 200) if k % 20])  # 5 of 100 skipped: the limit
    assert sc.report()["overrun"] == ""
    run_ticks(sc, clock, [k * T for k in range(200, 300) if k % 3])  # 33 of 100 skipped
    report = sc.report()
    assert report["window_skipped_ticks"] == 33
    assert report["overrun"] == ("overrun: the clock skipped 33 of the last 100 ticks (33%); this host "
                                 "does not hold 1000 Hz (a lower rate_hz, or lockstep, gives a run it can hold)")


def test_lockstep_is_never_an_overrun(params):
    sc, daq, clock = make(params, lockstep=True)
    assert sc.report()["overrun"] == ""


def test_real_time_handshake_holds_the_arm_until_a_command_answers_a_sample(params):
    sc, daq, clock = make(params)
    sc.start(handshake=True)
    assert not sc.answered
    for k in range(3):
        clock.now = k * T
        s = sc.tick()
        sc.move_on()
        assert (s.mode, s.start) == ("handshake", None)
    assert not any(e[0] == "advance" for e in daq.log)  # held
    assert sc.stats.ticks == 0
    assert sc.command([float("nan"), 1.0], 2 * T, received=2 * T + 10) is None  # rejected
    assert sc.command([1.0, 1.0], 0, received=2 * T + 20) is None  # answers an old sample
    assert not sc.answered
    assert sc.command([1.0, 1.0], 2 * T, received=2 * T + 30) == ANSWERED
    assert sc.answered
    clock.now = 3 * T
    s = sc.tick()
    sc.move_on()
    assert (s.mode, s.state_stamp, s.start) == ("command", 2 * T, 3 * T)
    assert sc.stats.ticks == 1 and sc.stats.t0 == 3 * T
    assert daq.log[-1] == ("advance", 1.0)
    assert sc.command([1.0, 1.0], 3 * T, received=3 * T + 5) is None  # the run goes on


def test_real_time_duration_ends_at_the_tick_duration_after_the_first_counted_one(params):
    sc, daq, clock = make(params, duration=3e-3)
    sc.start(handshake=False)
    for k in range(4):
        clock.now = (10 + k) * T
        sc.tick()
        sc.move_on()
        assert sc.finished == (k == 3)


# --- lockstep ----------------------------------------------------------------------------------
def test_lockstep_steps_when_a_command_answers_the_last_state_with_the_sample_read_ahead(params):
    sc, daq, _ = make(params, lockstep=True)
    s0 = sc.first()
    assert (s0.stamp, s0.mode, angle(s0)) == (0, "no_command", 0.0)
    stamp, ahead = sc.read_ahead()
    assert stamp == T and round(ahead.q[0] * 1e3, 6) == 1.0
    assert daq.log == [("read", 0.0), ("write", (0.0, 0.0)), ("monitor", 0.0), ("advance", 1.0),
                       ("read", 1.0)]
    assert sc.command([2.4, 2.4], None) is None  # unlabelled: answers nothing
    assert sc.command([2.4, 2.4], 0) == STEP
    before = len(daq.log)
    stamp, state = sc.step()
    assert stamp == T and state is ahead and len(daq.log) == before  # no new reading
    s1 = sc.output(stamp, state)
    assert (s1.stamp, s1.state_stamp, s1.mode) == (T, 0, "command")
    assert sc.stats.deadline_misses == 0
    sc.read_ahead()
    assert daq.log[-2:] == [("advance", 1.0), ("read", 2.0)]
    assert sc.command([2.4, 2.4], 0) is None  # a command for an older state: no step


def test_lockstep_a_command_before_the_start_makes_no_step_but_counts(params):
    sc, _, _ = make(params, lockstep=True)
    assert sc.command([1.0, 1.0], None) is None and sc.guard.stats.accepted == 1
    assert sc.first().mode == "command"  # (submitted at sim time 0)


def test_lockstep_commands_time_out_in_sim_time(params):
    sc, _, _ = make(params, lockstep=True, timeout=3e-3)
    sc.first()
    sc.read_ahead()
    sc.command([1.0, 1.0], 0)  # submitted at sim time 0
    modes = []
    for _ in range(5):  # steps taken without commands (as after lockstep_wait)
        modes.append(sc.output(*sc.step()).mode)
        sc.read_ahead()
    assert modes == ["command", "command", "command", "timeout", "timeout"]


def test_lockstep_republishes_the_first_sample_until_a_command_then_waits_lockstep_wait(params):
    wall = Ns(0.0)
    sc, _, _ = make(params, lockstep=True, wall=wall, lockstep_wait=1.0)
    sc.first()
    sc.read_ahead()
    wall.now = START_REPUBLISH / 2
    assert sc.watch() is None
    wall.now = START_REPUBLISH * 1.5
    assert sc.watch() is REPUBLISH
    assert sc.watch() is None  # (the wait starts again)
    wall.now += START_REPUBLISH * 1.1
    assert sc.watch() is REPUBLISH
    assert sc.command([1.0, 1.0], 0) == STEP
    sc.output(*sc.step())  # the step's output restarts the wait
    sc.read_ahead()
    wall.now += 0.9
    assert sc.watch() is None
    wall.now += 0.2
    assert sc.watch() is STEP  # no command for lockstep_wait: step without it


def test_lockstep_duration_is_sim_time_and_no_step_follows_the_end(params):
    sc, _, _ = make(params, lockstep=True, duration=2e-3)
    sc.first()
    sc.read_ahead()
    assert sc.step()[0] == T and not sc.finished
    assert sc.step()[0] == 2 * T and sc.finished
    assert sc.step() is None


def test_shutdown_outputs_zero_and_gives_the_final_stamp(params):
    sc, daq, clock = make(params)
    assert sc.shutdown() is None and daq.log[-1] == ("write", (0.0, 0.0))  # never started
    sc, daq, clock = make(params)
    sc.start(handshake=False)
    sc.tick()
    sc.command([5.0, 5.0], 0, received=10)
    clock.now = 5 * T + 7
    assert sc.shutdown() == 5 * T + 7 and sc.mode == "shutdown"
    assert sc.output(6 * T, sc.read()).mode == "shutdown"  # whatever came before
    sc, _, _ = make(params, lockstep=True)
    sc.first()
    sc.read_ahead()
    sc.command([1.0, 1.0], 0)
    sc.output(*sc.step())
    assert sc.shutdown() == T


def test_report_has_the_diagnostics_fields(params):
    sc, _, clock = make(params)
    sc.start(handshake=False)
    sc.tick()
    sc.guard.reject("not a std_msgs/Float64MultiArray")
    r = sc.report()
    assert r["ticks"] == 1 and r["rejected_commands"] == 1 and r["mode"] == "no_command"
    assert (r["expected_ticks"], r["on_time_ticks"], r["skipped_ticks"]) == (1, 1, 0)
    assert r["nominal_rate_hz"] == "1000" and r["last_rejection"].startswith("not a")
    assert list(r)[:2] == ["rate_hz", "nominal_rate_hz"]
    assert np.isfinite(float(r["rate_hz"]))


def test_with_the_simulated_arm_applied_voltage_is_the_armature_voltage_of_the_interval(params):
    """Lockstep on the simulated arm with a step demand of 24 V on link 1 from rest after it
    has been spun to −50 rad/s: the current limit acts. Each tick's applied voltage is the
    plant's armature voltage under that tick's output at its sample (the interval's start);
    the offline loop's (``DaqArm.step``'s return) is that of the interval's end; they differ
    by the back-emf's change over the period, and not at all where no limit acts."""
    from dd2lm_hw.backends import SimOptions, open_sim
    from dd2lm_sim.arm_model import build_arm_model

    model = build_arm_model(params)
    daq = open_sim(model, SimOptions(v0=(-50.0, 0.0), noise=False, friction="none"))
    cal = Calibration(params)
    guard = CommandGuard(1.0, v_max=24.0, reject_above=100.0)
    sc = SampleClock(daq, cal, guard, RATE, lockstep=True, monotonic=lambda: 0.0)
    lsb = daq.monitor_adc.lsb / np.array(params.sensors.vmon_divider)
    sc.first()
    sc.read_ahead()
    start, end = [], []
    stamp = 0
    for k in range(30):
        assert sc.command([24.0, 2.0], stamp) == STEP
        stamp, state = sc.step()
        plant = daq.plant
        s = sc.output(stamp, state)
        start.append(plant.applied_voltage_for(daq.outputs * params.amplifier.gain))
        assert np.all(np.abs(s.applied - start[-1]) <= lsb / 2 + 1e-12)
        sc.read_ahead()
        end.append(plant.applied_voltage)  # what the offline loop's arm.step returns
    start, end = np.array(start), np.array(end)
    assert np.all(start[:, 0] < 23.0)  # limited, not the 24 V demanded
    # link 1 decelerates under the limited current: its back-emf, and the limited voltage
    # with it, moves within the period
    assert 0.001 < np.abs(end[:, 0] - start[:, 0]).max() < 0.2
    assert np.abs(end[:, 1] - start[:, 1]).max() < 1e-12  # link 2: no limit, the demand


def test_lockstep_pause_holds_the_step_after_pause_at_until_it_is_moved(params):
    from dd2lm_hw.sample_clock import PAUSED

    wall = Ns(0.0)
    sc, _, _ = make(params, lockstep=True, wall=wall, lockstep_wait=1.0, pause_at=2e-3)
    sc.first()
    sc.read_ahead()
    stamps = [0]
    for _ in range(2):
        assert sc.command([1.0, 1.0], stamps[-1]) == STEP and not sc.paused
        stamps.append(sc.output(*sc.step()).stamp)
        sc.read_ahead()
    assert stamps == [0, T, 2 * T] and sc.paused  # the sample at pause_at went out
    assert sc.command([1.0, 1.0], 2 * T) is PAUSED  # answered: no step, said once
    assert sc.command([1.0, 1.0], 2 * T) is None
    wall.now += 10.0  # far beyond lockstep_wait: a pause is no missing command
    assert sc.watch() is None
    assert sc.set_pause(5e-3) is STEP and not sc.paused  # moved on: the held step is taken
    assert sc.output(*sc.step()).stamp == 3 * T
    sc.read_ahead()
    assert sc.set_pause(0.0) is None  # nothing held
    assert sc.report()["paused"] is False and sc.report()["sim_time_s"] == "0.003000"


def test_lockstep_pause_reached_without_a_command_still_holds(params):
    wall = Ns(0.0)
    sc, _, _ = make(params, lockstep=True, wall=wall, lockstep_wait=1.0, pause_at=1e-3)
    sc.first()
    sc.read_ahead()
    sc.command([1.0, 1.0], 0)
    sc.output(*sc.step())
    sc.read_ahead()
    assert sc.paused
    wall.now += 5.0
    assert sc.watch() is None  # no step without a command while paused
    assert sc.set_pause(0.0) is None and not sc.paused  # no step was held; the wait restarts
    assert sc.watch() is None
    wall.now += 1.1
    assert sc.watch() is STEP


# --- lifecycle: inactive, activate, deactivate, fault ------------------------------------------
def test_inactive_outputs_zero_ignores_commands_holds_the_arm_and_counts_no_tick(params):
    sc, daq, clock = make(params)
    sc.deactivate()
    sc.start(handshake=False)
    for k in range(3):
        clock.now = k * T
        assert sc.command([5.0, -5.0], (k - 1) * T if k else None, received=k * T - 10) is None
        s = sc.tick()
        sc.move_on()
        assert (s.mode, s.start, s.state_stamp) == ("inactive", None, None)
        assert s.applied.tolist() == [0.0, 0.0]
    assert [e for e in daq.log if e[0] == "write"] == [("write", (0.0, 0.0))] * 3
    assert not any(e[0] == "advance" for e in daq.log)  # held: the run has not started
    assert sc.ignored == 3 and sc.guard.stats.accepted == 0 and sc.stats.ticks == 0
    # active: the next command answering the last state applies at the next tick, counted
    assert sc.activate() is None  # (real time: nothing to publish now)
    sc.command([2.4, -1.2], 2 * T, received=3 * T - 10)
    clock.now = 3 * T
    s = sc.tick()
    assert (s.mode, s.state_stamp, s.start) == ("command", 2 * T, 3 * T)
    assert s.applied == pytest.approx([2.4, -1.2]) and sc.stats.ticks == 1


def test_deactivate_gives_zero_volts_at_the_next_tick_and_the_arm_moves_on(params):
    sc, daq, clock = make(params, timeout=1.0)
    sc.start(handshake=False)
    sc.tick()
    sc.move_on()
    sc.command([2.4, 2.4], 0, received=T - 10)
    clock.now = T
    assert sc.tick().mode == "command"
    sc.move_on()
    sc.deactivate()  # between two ticks: the next one is 0 V although the command is fresh
    sc.command([2.4, 2.4], T, received=2 * T - 10)
    clock.now = 2 * T
    s = sc.tick()
    assert (s.mode, s.applied.tolist()) == ("inactive", [0.0, 0.0])
    assert daq.log[-2:] == [("write", (0.0, 0.0)), ("monitor", 2.0)]
    sc.move_on()
    assert daq.log[-1] == ("advance", 1.0)  # (after the start the arm coasts under 0 V)
    assert sc.stats.ticks == 2 and sc.ignored == 1


def test_lockstep_activated_late_outputs_the_first_sample_again_from_the_same_reading(params):
    sc, daq, clock = make(params, lockstep=True)
    sc.deactivate()
    first = sc.first()
    assert (first.mode, first.start) == ("inactive", None)
    sc.read_ahead()
    assert sc.command([1.0, 1.0], 0) is None  # inactive: no step
    reads = sum(1 for e in daq.log if e[0] == "read")
    again = sc.activate()
    assert (again.stamp, again.mode, again.start) == (0, "no_command", 0)
    assert again.state is first.state  # the same reading: no extra noise drawn
    assert sum(1 for e in daq.log if e[0] == "read") == reads
    assert sc.command([1.0, 1.0], 0) == STEP
    assert sc.step()[0] == T


def test_fault_writes_zero_volts_and_leaves_active(params):
    sc, daq, clock = make(params)
    sc.start(handshake=False)
    sc.tick()
    sc.fault()
    assert not sc.active and sc.mode == "inactive" and daq.log[-1] == ("write", (0.0, 0.0))
