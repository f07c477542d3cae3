"""The trajectory node's schedule: which references to send, ahead of their ticks (no ROS).

A reference is stamped with the tick it is for and holds the profile at
profile time (stamp − t0) + ``time_offset`` (never before 0: until t0 is
known, the profile's start). They go out B = ``burst`` at a time, ahead of
their ticks, so the controller finds each waiting.

- Real time (:meth:`ReferenceSchedule.applied`, :meth:`~ReferenceSchedule.top_up`):
  the tick grid comes from the first ``applied_voltage`` label's ``tick_ns``,
  t0 from the first one that has ``start_ns`` (the run's first counted tick;
  none during the start-up handshake). Then ``started`` is True, later labels
  are ignored, and the node listens to nothing more. ``top_up`` keeps
  references sent for every grid tick up to B ahead of ``clock()`` [ns].
  Learning the start sends the next B again, timed from t0; a node
  restarted mid-run learns the same start from the next label and so picks
  the profile up where the run is.
- Lockstep (:meth:`~ReferenceSchedule.state`): sim time moves only with the
  samples; from a sample at t_k the references sent reach at least t_k + B·T
  (B more each time they fall short). Profile time 0 is the first sample,
  whose own reference is sent too. A repeated last sample is answered again
  (:data:`dd2lm_control.cores.REPEAT`); an older one (a hardware node
  restarted from earlier stamps) is ignored.
"""
from __future__ import annotations

from typing import Callable

from dd2lm_control.cores import REPEAT
from dd2lm_control.interface import REFERENCE_BURST
from dd2lm_sim.signals import Reference

Batch = list  # [(stamp [ns], Reference)] to publish, in order


class ReferenceSchedule:
    """References of ``profile`` (``sample(t) -> Reference``) on a grid of ``period_ns``."""

    def __init__(self, profile, period_ns: int, time_offset: float = 0.0,
                 burst: int = REFERENCE_BURST, clock: Callable[[], int] | None = None):
        self.profile = profile
        self.period_ns = period_ns
        self.time_offset = time_offset
        self.burst = burst
        self.clock = clock  # real time: now [ns] on the node's clock
        self.started = False  # real time: the run's start is known
        self._t0: int | None = None       # profile time 0 [ns]
        self._grid: int | None = None     # a tick stamp of the hardware node's clock [ns]
        self._horizon: int | None = None  # stamp of the last reference sent [ns]
        self._last: int | None = None     # lockstep: stamp of the last sample [ns]

    # --- real time ----------------------------------------------------------------------------
    def applied(self, tick: int | None, start: int | None) -> Batch:
        """An ``applied_voltage`` label's ``tick_ns`` and ``start_ns``: the references to send."""
        if tick is None or self.started:
            return []
        learned = self._grid is None
        if learned:
            self._grid = tick
        if start is not None:
            self._t0, self._grid, self._horizon = start, start, None  # resend, timed from t0
            self.started = learned = True
        return self.top_up() if learned else []

    def top_up(self) -> Batch:
        """References for every tick up to B ahead of now not sent yet."""
        if self._grid is None:
            return []
        T, grid = self.period_ns, self._grid
        slot_now = (self.clock() - grid) // T
        first = slot_now + 1 if self._horizon is None else max((self._horizon - grid) // T + 1,
                                                               slot_now + 1)
        return self._batch([grid + k * T for k in range(first, slot_now + self.burst + 1)])

    # --- lockstep -----------------------------------------------------------------------------
    def state(self, stamp: int) -> Batch | object:
        """A sample stamped ``stamp`` [ns]: the references to send, or REPEAT."""
        if self._last is not None and stamp <= self._last:
            return REPEAT if stamp == self._last else []
        stamps = []
        if self._last is None:
            self._t0 = stamp
            stamps.append(stamp)
        self._last = stamp
        T = self.period_ns
        if self._horizon is None or self._horizon < stamp + self.burst * T:
            first = stamp + T if self._horizon is None else max(self._horizon + T, stamp + T)
            stamps += [first + j * T for j in range(self.burst)]
        return self._batch(stamps)

    # --- both ---------------------------------------------------------------------------------
    def _batch(self, stamps: list[int]) -> Batch:
        if stamps:
            self._horizon = stamps[-1]
        return [(stamp, self.reference(stamp)) for stamp in stamps]

    def reference(self, stamp: int) -> Reference:
        """The profile at the tick ``stamp`` [ns]."""
        since = 0.0 if self._t0 is None else max(0.0, (stamp - self._t0) * 1e-9)
        return self.profile.sample(since + self.time_offset)
