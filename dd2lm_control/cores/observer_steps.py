"""The observer node's step schedule around a :class:`dd2lm_control.observer.Observer` (no ROS).

The estimate used at sample k+1 is the observer advanced over one period T
from sample k with the measurement at k and the armature voltage applied from
tick k on (the hardware node's ``applied_voltage``: the monitors read right
after tick k's output), as the offline loop does with the plant's. A step runs as soon as the state and the
applied voltage of the same tick are both in, and its estimate is stamped
t_k + T (one tick ahead of the controller, which pairs it with sample k+1).

- The first step resets the observer at the measured angles, at rest, and
  also gives that start estimate stamped t_k itself.
- Ticks whose state or voltage never came (a loaded machine, best-effort
  delivery) are bridged with the last inputs held, at most MAX_BRIDGE at
  once (``bridged`` counts them); states older than a stepped one are dropped.
- A state of the tick last stepped that comes again is answered again
  (:data:`dd2lm_control.cores.REPEAT`); any older state, or a voltage of a
  tick at or before the last stepped one, is dropped. So a hardware node
  restarted from earlier stamps (lockstep) is ignored, and one whose clock
  moved on (real time) is bridged to, up to MAX_BRIDGE ticks.
- At most KEEP states wait for their voltage and KEEP voltages for their
  state: a voltage whose state is late waits for it even when the next
  tick's voltage comes first (in lockstep the hardware node can step on
  before the observer has read a state: a late state is no lost state).
"""
from __future__ import annotations

import numpy as np

from dd2lm_control.cores import REPEAT
from dd2lm_sim.signals import JointState

MAX_BRIDGE = 100  # most missed ticks bridged at once
KEEP = 64  # states kept waiting for their voltage

Estimates = list  # [(stamp [ns], JointState)] to publish, in order


class ObserverSteps:
    """Schedules ``observer`` (``reset(q, v)``, ``estimate()``, ``update(dt, measured, volts)``)."""

    def __init__(self, observer, period_ns: int, keep: int = KEEP, max_bridge: int = MAX_BRIDGE):
        self.observer = observer
        self.n_joints = observer.n_joints  # volts per tick
        self.period_ns = period_ns
        self.keep = keep
        self.max_bridge = max_bridge
        self.bridged = 0  # ticks advanced over with held inputs
        self._states: dict[int, JointState] = {}  # stamp -> measured, waiting for their voltage
        self._applied: dict[int, np.ndarray] = {}  # tick -> volts, waiting for their state
        self._done = -1  # stamp of the last tick stepped [ns]
        self._inputs = None  # (measured, volts) of the last tick stepped

    @property
    def waiting(self) -> bool:
        """A voltage waits for its state."""
        return bool(self._applied)

    def state(self, stamp: int, measured: JointState):
        """A measured state stamped ``stamp`` [ns]: REPEAT for a repeated one, else None (it
        waits; :meth:`applied` or :meth:`step` runs it)."""
        if stamp <= self._done:
            return REPEAT if stamp == self._done else None
        self._states[stamp] = measured
        while len(self._states) > self.keep:
            del self._states[next(iter(self._states))]
        return None

    def applied(self, tick: int | None, volts) -> Estimates | None:
        """The voltage applied from ``tick`` [ns] on: the estimates of the step it completes
        (empty while its state has not come), or None when it is dropped (no tick, not one
        finite volt per joint, or a tick at or before the last stepped one)."""
        volts = np.array(volts, float)
        if tick is None or volts.shape != (self.n_joints,) or not np.all(np.isfinite(volts)) or tick <= self._done:
            return None
        self._applied[tick] = volts
        while len(self._applied) > self.keep:
            del self._applied[min(self._applied)]
        return self.step()

    def step(self) -> Estimates:
        """Advance over every tick whose state and applied voltage are both in, in order."""
        out = []
        for stamp in sorted(k for k in self._applied if k in self._states):
            out += self._step(stamp)
        return out

    def _step(self, stamp: int) -> Estimates:
        measured, volts = self._states.pop(stamp), self._applied.pop(stamp)
        for pending in (self._states, self._applied):
            for older in [k for k in pending if k < stamp]:
                del pending[older]  # their state or voltage never came: bridged below
        T = self.period_ns
        out = []
        if self._done < 0:
            self.observer.reset(measured.q, np.zeros(len(measured.q)))
            start = self.observer.estimate()  # (copied: the update below must not move it)
            out.append((stamp, JointState(np.array(start.q, float), np.array(start.v, float))))
        else:
            missed = max(0, min(round((stamp - self._done) / T) - 1, self.max_bridge))
            for _ in range(missed):
                self.observer.update(T * 1e-9, *self._inputs)
            self.bridged += missed
        out.append((stamp + T, self.observer.update(T * 1e-9, measured, volts)))
        self._inputs = (measured, volts)
        self._done = stamp
        return out
