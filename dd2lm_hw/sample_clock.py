"""The hardware node's sample clock: ticks, the DAQ, the start-up handshake, lockstep steps (no ROS).

Each tick reads the DAQ's inputs, converts them to SI (:class:`Calibration`),
lets the :class:`CommandGuard` choose the output, writes it, reads the
voltage monitors again and returns the :class:`Sample` the node publishes:
``joint_states`` stamped at sampling, then ``applied_voltage``, the armature
voltage the amplifiers apply from this tick on, limits included (the
monitors as sampled with the inputs show the previous tick's; see
docs/ros-stack.md, "Which voltage"). The command a tick applies was computed from an
earlier state, at best the previous tick's (one period of delay, as a
sampled-data loop with a zero-order hold). :class:`TickStats` counts, for
/diagnostics, the run's ticks against every tick it should have had
(:class:`TickCount`: expected, on time, skipped — a skipped tick is a miss)
and the window's rate and lateness; :func:`count_ticks` counts a bag's ticks
the same way (:func:`answers_previous` decides "on time" for both).

- Real time (:meth:`SampleClock.tick`, :meth:`~SampleClock.move_on`): the
  simulated arm moves one period under a tick's output after the tick has
  been published (the controller works on the sample meanwhile), and first
  by the lateness of a late tick. Under the launcher the first samples are a
  handshake (0 V out, mode ``handshake``, not counted, the arm held) until a
  command answers one of them (:data:`ANSWERED`): the run proper starts once
  the whole loop is closed.
- Lockstep (simulated arm only; :meth:`~SampleClock.first`,
  :meth:`~SampleClock.step`, :meth:`~SampleClock.watch`): sim time moves one
  period when a command answers the last published state (:data:`STEP`).
  As the arm does not move while the clock waits, the next sample is read
  right after the arm's step (:meth:`~SampleClock.read_ahead`) and goes out
  first when the command comes. Until a first command is accepted the
  last sample is published again every START_REPUBLISH s of wall time
  (:data:`REPUBLISH`: it may have gone out before every reader matched);
  after that, a step is taken without a command after ``lockstep_wait``,
  so the fail-safes act in sim time.
- Lockstep pause (:meth:`~SampleClock.set_pause`): once sim time reaches
  ``pause_at`` (> 0) the clock holds — the sample at pause_at has gone out,
  and the command answering it (:data:`PAUSED`, the first time) makes no
  step — until pause_at is set to 0 or a later time. A run-time parameter
  change made meanwhile applies between two known steps: deterministic.
- Lifecycle (the node's managed states): while not :attr:`SampleClock.active`
  (the node is inactive) every output is 0 V with mode ``inactive``, no
  command is applied (:meth:`~SampleClock.command` ignores them), the ticks
  are not counted, and before the run has started the simulated arm is held
  (as in the handshake); :meth:`~SampleClock.activate` and
  :meth:`~SampleClock.deactivate` switch, :meth:`~SampleClock.fault` puts
  0 V out after a DAQ error.
- ``duration`` > 0 ends the run (``finished``) at the tick at ``duration``
  after the first counted tick (real time) or after sim time 0 (lockstep).
"""
from __future__ import annotations

import math
import time
from typing import Callable, NamedTuple

import numpy as np

from dd2lm_hw.calibration import Calibration
from dd2lm_hw.failsafe import CommandGuard, Decision
from dd2lm_sim.signals import JointState

#: lockstep: wall time before the first sample is published again while no command came [s]
START_REPUBLISH = 0.1
#: What a command or a look at the lockstep wait asks the node to do.
STEP, ANSWERED, REPUBLISH, PAUSED = "step", "answered", "republish", "paused"
#: The output mode of an inactive node's ticks (0 V, no command applied).
INACTIVE = "inactive"
#: real time: a /diagnostics window in which the clock skipped more than this share of its
#: expected ticks is an overrun (the host does not hold the rate)
OVERRUN_SKIPPED = 0.05


def answers_previous(mode: str, state_stamp: int | None, due: int,
                     previous: tuple[int, int] | None, period_ns: int) -> bool:
    """Is a tick on time: due at ``due`` [ns], does it apply the command computed from the
    sample of the tick due one period before it (mode ``command``)? ``previous`` is the
    (stamp, due) [ns] of the last sample published before it, a handshake sample
    included; None for a run's very first sample, which has nothing to answer and
    counts as on time. After a skipped tick the next one is late too: the state its
    command answers is two periods old."""
    if previous is None:
        return True
    prev_stamp, prev_due = previous
    return (mode == "command" and state_stamp == prev_stamp
            and round((due - prev_due) / period_ns) == 1)


class TickCount:
    """A run's ticks against the nominal grid: every tick it should have had, from the
    first counted tick to the last at the nominal period, whether it ran or not.

    A tick's slot is (due − first due)/T, its due time on the clock's grid [ns].
    ``expected`` ticks = last slot + 1; ``skipped`` = expected − ``present`` (ticks,
    not gaps); ``misses`` = expected − ``on_time`` (a skipped tick is a miss);
    ``fraction`` = on_time / expected."""

    def __init__(self, period_ns: int):
        self.period_ns = period_ns
        self.first_due: int | None = None
        self.last_slot = -1
        self.present = 0
        self.on_time = 0

    def add(self, due: int, on_time: bool) -> int:
        """Count a tick due at ``due`` [ns]; returns its slot. (Dues on the grid give
        increasing slots; a slot taken already — dues that are not on one grid — is
        moved on by one, so no slot counts twice.)"""
        if self.first_due is None:
            self.first_due = due
        slot = max(round((due - self.first_due) / self.period_ns), self.last_slot + 1)
        self.last_slot = slot
        self.present += 1
        self.on_time += bool(on_time)
        return slot

    @property
    def expected(self) -> int:
        return self.last_slot + 1

    @property
    def skipped(self) -> int:
        return self.expected - self.present

    @property
    def misses(self) -> int:
        return self.expected - self.on_time

    @property
    def fraction(self) -> float | None:
        return self.on_time / self.expected if self.expected else None

    def fields(self) -> dict:
        """The summary's and /diagnostics' names for the counts."""
        return {"expected_ticks": self.expected, "on_time_ticks": self.on_time,
                "skipped_ticks": self.skipped, "on_time_fraction": self.fraction}


class TickRecord(NamedTuple):
    """One published tick as a bag holds it (``applied_voltage`` label)."""
    stamp: int               # tick_ns [ns]
    due: int                 # due_ns [ns] (tick_ns in a bag without it)
    state_stamp: int | None  # state_stamp_ns
    mode: str


def count_ticks(ticks, period_ns: int) -> TickCount:
    """Count a run's ticks as the hardware node does (:class:`TickStats`), from its
    :class:`TickRecord` s in publishing order: handshake and inactive ticks set the sample the
    first counted tick answers but are not counted; ``shutdown`` entries are left out."""
    count, previous = TickCount(period_ns), None
    for t in ticks:
        if t.mode == "shutdown":
            continue
        if t.mode not in ("handshake", INACTIVE):
            count.add(t.due, answers_previous(t.mode, t.state_stamp, t.due, previous, period_ns))
        previous = (t.stamp, t.due)
    return count


class TickStats:
    """Counters of the sample clock for /diagnostics: the run's :class:`TickCount`
    (``count``) and the current window's rate and lateness."""

    def __init__(self, period_ns: int):
        self.period_ns = period_ns
        self.count = TickCount(period_ns)
        self.t0: int | None = None  # the first counted tick's stamp [ns]
        self.window_ticks = 0
        self.window_start: int | None = None
        self.window_late_max = 0
        self._window_expected = 0   # the run's expected ticks when the window started

    @property
    def ticks(self) -> int:
        return self.count.present

    @property
    def skipped(self) -> int:
        return self.count.skipped

    @property
    def deadline_misses(self) -> int:
        return self.count.misses

    def tick(self, now: int, due: int, on_time: bool) -> int:
        """Record a tick stamped ``now``, due at ``due`` [ns]; returns its lateness [ns]."""
        if self.t0 is None:
            self.t0 = self.window_start = now
        self.count.add(due, on_time)
        late = now - due
        self.window_ticks += 1
        self.window_late_max = max(self.window_late_max, late)
        return late

    def window(self, now: int) -> tuple[float, float, int, int]:
        """(achieved rate [Hz], max lateness [µs], ticks expected, ticks the clock skipped)
        since the last call."""
        span = (now - self.window_start) * 1e-9 if self.window_start is not None else 0.0
        rate = self.window_ticks / span if span > 0 else 0.0
        late = self.window_late_max * 1e-3
        expected = self.count.expected - self._window_expected
        skipped = max(expected - self.window_ticks, 0)
        self._window_expected = self.count.expected
        self.window_ticks, self.window_start, self.window_late_max = 0, now, 0
        return rate, late, expected, skipped


def _inactive(n: int) -> Decision:
    return Decision(np.zeros(n), INACTIVE, None)


def next_tick(scheduled_ns: int, now_ns: int, period_ns: int) -> int:
    """Real time: when the tick after the one ``scheduled_ns`` is due, given the time
    ``now_ns`` after it ran; a tick that came more than a period late skips to the next
    grid point (:class:`TickStats` counts the skipped ticks as misses)."""
    next_ns = scheduled_ns + period_ns
    late = now_ns - next_ns
    return next_ns + (late // period_ns + 1) * period_ns if late > 0 else next_ns


class Sample(NamedTuple):
    """One tick: what the node publishes on ``joint_states`` and ``applied_voltage``."""
    stamp: int                 # tick time = sampling stamp [ns]
    due: int                   # when the tick was due on the clock's grid [ns] (lockstep: stamp)
    state: JointState          # the measured state [rad, rad/s]
    applied: np.ndarray        # the armature volts the amplifiers apply from this tick on [V]:
                               # the monitor channels, read right after the output was written
    state_stamp: int | None    # the state the applied command answered
    mode: str                  # why (:data:`dd2lm_hw.failsafe.MODES`, ``handshake`` or ``inactive``)
    start: int | None          # the run's first counted tick [ns]


class SampleClock:
    """The hardware loop around ``daq`` (the DAQ protocol of :mod:`dd2lm_hw.backends`).

    ``clock()`` is the node's time [ns] (real time), ``monotonic()`` wall time [s]
    for the lockstep waits."""

    def __init__(self, daq, calibration: Calibration, guard: CommandGuard, rate_hz: float, *,
                 lockstep: bool = False, duration: float = 0.0, lockstep_wait: float = 1.0,
                 pause_at: float = 0.0, clock: Callable[[], int] | None = None,
                 monotonic: Callable[[], float] = time.monotonic):
        self.daq = daq
        self.calibration = calibration
        self.guard = guard
        self.rate_hz = rate_hz
        self.period_ns = period_ns = int(round(1e9 / rate_hz))
        self.period = period_ns * 1e-9
        self.lockstep = lockstep
        self.duration = duration
        self.lockstep_wait = lockstep_wait
        self.pause_at_ns = int(round(pause_at * 1e9))  # lockstep: hold from this sim time [ns]
        self.clock = clock
        self.monotonic = monotonic
        self.stats = TickStats(period_ns)
        self.mode = "no_command"   # the guard's last decision (also during the handshake)
        self.saturated = False
        self.now = 0               # stamp of the last tick [ns]
        self.started = False
        self.answered = True       # real time: False while the start-up handshake lasts
        self.finished = False      # the duration is over
        self._last_state_stamp: int | None = None  # stamp of the last published state [ns]
        self._previous: tuple[int, int] | None = None  # (stamp, due) of the last sample [ns]
        self._sim = 0                     # lockstep: sim time [ns]
        self._ahead: JointState | None = None  # lockstep: the next sample, read ahead
        self._plant: int | None = None    # real time: how far the arm has moved [ns]
        self._held = False                # real time: the last tick was a handshake
        self._waiting_since = monotonic()
        self._held_step = False           # lockstep: a step the pause holds back
        self.active = True                # lifecycle: False while the node is inactive
        self.ignored = 0                  # commands that came while inactive
        self._first: JointState | None = None  # lockstep: the sample at sim time 0

    # --- both ---------------------------------------------------------------------------------
    def read(self) -> JointState:
        return self.calibration.to_joint_state(self.daq.read_inputs())

    def output(self, now: int, state: JointState, handshake: bool = False,
               due: int | None = None) -> Sample:
        """Choose and write the output for ``state`` sampled at ``now`` [ns], the tick due
        at ``due`` [ns] (None: ``now``); 0 V while inactive."""
        due = now if due is None else due
        decision = (self.guard.decide(now * 1e-9, state.q) if self.active
                    else _inactive(self.calibration.n_joints))
        self.daq.write_outputs(self.calibration.motor_to_dac(decision.volts))
        applied = self.calibration.monitor_to_motor(self.daq.read_monitor())
        if not handshake and self.active:
            self.stats.tick(now, due, answers_previous(decision.mode, decision.state_stamp_ns, due,
                                                       self._previous, self.period_ns))
        self.mode, self.saturated = decision.mode, decision.saturated
        self.now = now
        self._last_state_stamp = now
        self._previous = (now, due)
        self._waiting_since = self.monotonic()
        return Sample(now, due, state, applied, decision.state_stamp_ns,
                      "handshake" if handshake and self.active else decision.mode, self.stats.t0)

    def command(self, values, stamp: int | None, received: int | None = None) -> str | None:
        """A command for the state stamped ``stamp``, received at ``received`` [ns] (real
        time; None: now). STEP (lockstep) or ANSWERED (the handshake is over) when it
        answers the last published state, else None; ignored while inactive."""
        if not self.active:
            self.ignored += 1
            return None
        if self.lockstep:
            now = self._sim
        else:
            now = received if received is not None else self.clock()
        self.guard.submit(values, now * 1e-9, stamp)
        if stamp != self._last_state_stamp:
            return None
        if self.lockstep and self.started:
            if self.paused:
                first, self._held_step = not self._held_step, True
                return PAUSED if first else None
            return STEP
        if not self.answered and self.guard.stats.accepted:
            self.answered = True  # a handshake sample was answered: the run starts
            return ANSWERED
        return None

    def advance(self, dt: float) -> None:
        """Let the arm move for ``dt`` [s] under the held outputs (in steps ≤ one period)."""
        n = max(1, math.ceil(dt / self.period - 1e-6))
        for _ in range(n):
            self.daq.advance(dt / n)

    # --- real time ----------------------------------------------------------------------------
    def start(self, handshake: bool) -> None:
        """Real time: the clock starts; ``handshake``: with the start-up handshake."""
        self.started = True
        self.answered = not handshake

    def tick(self, due: int | None = None) -> Sample:
        """Real time: the tick now, due at ``due`` [ns] on the clock's grid (None: now);
        the arm first catches up with a late tick."""
        now = self.clock()
        handshake = not self.answered
        self._held = handshake or (not self.active and self.stats.t0 is None)
        if not self._held and self._plant is not None and now > self._plant:
            self.advance((now - self._plant) * 1e-9)  # a late tick: the arm moved on meanwhile
        return self.output(now, self.read(), handshake, due)

    def move_on(self) -> None:
        """Real time, after the tick went out: the arm moves one period (held during the
        handshake); ``finished`` once the duration is over."""
        now = self.now
        if not self._held:
            self.advance(self.period)
            self._plant = now + self.period_ns
        t0 = self.stats.t0
        if self.duration and t0 is not None and (now - t0) * 1e-9 >= self.duration - 0.5 * self.period:
            self.finished = True

    # --- lockstep -----------------------------------------------------------------------------
    def first(self) -> Sample:
        """Lockstep: the sample at sim time 0."""
        self.started = True
        self._first = self.read()
        return self.output(0, self._first)

    def read_ahead(self) -> tuple[int, JointState]:
        """Lockstep: the arm moves one period; the next sample (stamp [ns], state), read now."""
        self.advance(self.period)
        self._ahead = self.read()
        return self._sim + self.period_ns, self._ahead

    def step(self) -> tuple[int, JointState] | None:
        """Lockstep: sim time moves one period to the sample read ahead (stamp [ns], state),
        which goes out before its :meth:`output`; None once finished."""
        if self.finished:
            return None
        self._sim += self.period_ns
        if self.duration and self._sim * 1e-9 >= self.duration - 0.5 * self.period:
            self.finished = True
        return self._sim, self._ahead

    @property
    def paused(self) -> bool:
        """Lockstep: the clock holds at ``pause_at``."""
        return (self.lockstep and self.started and self.pause_at_ns > 0
                and self._sim >= self.pause_at_ns)

    def set_pause(self, pause_at: float) -> str | None:
        """Lockstep: hold the clock once sim time reaches ``pause_at`` [s] (0: never); STEP
        when that lets go of a step the clock was holding."""
        was_paused = self.paused
        self.pause_at_ns = int(round(pause_at * 1e9))
        if self.paused:
            return None
        if was_paused:  # (the lockstep wait starts again: the pause was no missing command)
            self._waiting_since = self.monotonic()
        if not self._held_step:
            return None
        self._held_step = False
        return STEP

    def watch(self) -> str | None:
        """Lockstep, looked at every few ms: REPUBLISH (no command yet, the last sample
        again), STEP (no command for ``lockstep_wait``: step without it) or None (also
        while paused)."""
        if self.paused:
            return None
        waited = self.monotonic() - self._waiting_since
        if self.guard.stats.accepted == 0 and waited > START_REPUBLISH:
            self._waiting_since = self.monotonic()
            return REPUBLISH
        if self.guard.stats.accepted and waited > self.lockstep_wait:
            return STEP
        return None

    # --- lifecycle ----------------------------------------------------------------------------
    def activate(self) -> Sample | None:
        """Commands apply from now on. Lockstep, if the clock started while inactive and has
        not stepped: the first sample again, output and counted now (the same reading: the
        run is the one an active start gives)."""
        self.active = True
        if self.lockstep and self.started and self._sim == 0 and self.stats.t0 is None:
            return self.output(0, self._first)
        return None

    def deactivate(self) -> None:
        """0 V from the next output on (within one period), commands ignored."""
        self.active = False

    def fault(self) -> None:
        """After a DAQ error: inactive, and 0 V written if the DAQ still takes it."""
        self.active = False
        self.mode = INACTIVE
        try:
            self.daq.write_outputs(self.calibration.motor_to_dac(np.zeros(self.calibration.n_joints)))
        except Exception:  # noqa: BLE001 (the board failed already; the node reports that error)
            pass

    # --- reporting and shutdown ---------------------------------------------------------------
    def report(self) -> dict:
        """The sample clock's /diagnostics values (the rate window restarts); ``overrun`` says
        why the window is one (:data:`OVERRUN_SKIPPED`), else is empty."""
        rate, late_us, expected, skipped = self.stats.window(self.now)
        g, s = self.guard.stats, self.stats
        overrun = ""
        if not self.lockstep and expected and skipped > OVERRUN_SKIPPED * expected:
            overrun = (f"overrun: the clock skipped {skipped} of the last {expected} ticks "
                       f"({skipped / expected:.0%}); this host does not hold {self.rate_hz:g} Hz "
                       "(a lower rate_hz, or lockstep, gives a run it can hold)")
        return {
            "rate_hz": f"{rate:.1f}", "nominal_rate_hz": f"{self.rate_hz:g}",
            "ticks": s.ticks, **s.count.fields(), "deadline_misses": s.deadline_misses,
            "max_lateness_us": f"{late_us:.0f}", "rejected_commands": g.rejected,
            "last_rejection": g.last_rejection, "accepted_commands": g.accepted,
            "saturated_ticks": g.saturated_ticks, "timeout_ticks": g.timeout_ticks,
            "joint_limit_ticks": g.limit_ticks, "mode": self.mode, "paused": self.paused,
            "sim_time_s": f"{self._sim * 1e-9:.6f}" if self.lockstep else "",
            "window_skipped_ticks": skipped, "overrun": overrun,
        }

    def shutdown(self) -> int | None:
        """0 V out from now on; the stamp [ns] of the final ``shutdown`` output (None if the
        clock never started)."""
        self.guard.shutdown()
        self.daq.write_outputs(self.calibration.motor_to_dac(np.zeros(self.calibration.n_joints)))
        self.mode = "shutdown"
        if not self.started:
            return None
        return self._sim if self.lockstep else self.clock()
