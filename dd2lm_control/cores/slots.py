"""The controller's matching of its input streams by sample slot (no ROS).

Each measured state (``state``) is paired with the reference (``ref``) and,
with observed velocities, the observer's estimate (``observed``) of the same
sample slot: slot = round((stamp − first stamp seen) / T), the first stamp
of any stream. References and estimates are published a tick ahead, so they
usually wait for their state in a queue (KEEP samples per stream).

- Lockstep: every state waits for its own reference and estimate.
- Real time: a state is commanded as soon as its slot is complete, unless a
  newer state has overtaken it (never commanded). A state whose reference or
  estimate is missing is commanded at once with the newest earlier one if
  that is at most STALE_SLOTS slots old (a stand-in: a command on a slightly
  old estimate beats 0 V); otherwise it waits (it may still be completed
  before a newer state comes) and counts as ``without_stand_in``.
- A state of the slot last commanded that comes again is answered again
  (:data:`dd2lm_control.cores.REPEAT`); any other sample of a slot at or
  before the last commanded one is late and dropped. So a peer that restarts
  from earlier stamps (a restarted lockstep arm) is never answered, while
  one that continues later (a restarted real-time arm, whose clock moved on)
  is, in the slots of the first origin.

Counters (for /diagnostics): ``states`` (slots of the states received),
``commands``, ``stand_in_commands``, ``without_stand_in``,
``repeated_states``, ``late_samples`` (a sample that came after its slot
was commanded) and ``uncommanded_states``.
"""
from __future__ import annotations

from collections import OrderedDict
from typing import NamedTuple

from dd2lm_control.cores import REPEAT
from dd2lm_sim.signals import JointState, Reference

KEEP = 128  # samples of each stream kept while waiting for the others (references come ahead)
STALE_SLOTS = 10  # real time: how old a stand-in reference or estimate may be [slots]
_NEVER = -(2**62)


class Match(NamedTuple):
    """A state to command now, with the reference and estimate it is paired with."""
    stamp: int                   # the state's sampling stamp [ns]
    t: float                     # controller time: since the first commanded state [s]
    state: JointState
    ref: Reference
    observed: JointState | None  # the estimate (velocity source observed), else None


class SlotMatcher:
    """Pairs ``state``, ``ref`` and (``observed=True``) ``observed`` samples by slot."""

    def __init__(self, period_ns: int, lockstep: bool, observed: bool, keep: int = KEEP,
                 stale_slots: int = STALE_SLOTS):
        self.period_ns = period_ns
        self.lockstep = lockstep
        self.keep = keep
        self.stale_slots = stale_slots
        self.streams = ("state", "ref") + (("observed",) if observed else ())
        self.pending: dict[str, OrderedDict] = {s: OrderedDict() for s in self.streams}
        self.previous: dict[str, tuple] = {}  # stream -> (slot, (stamp, value)) last used or passed over
        self.counts = dict(states=0, commands=0, stand_in_commands=0, without_stand_in=0,
                           repeated_states=0, late_samples=0)
        self._origin: int | None = None
        self._t0: int | None = None  # stamp of the first commanded state [ns]
        self._last_slot = _NEVER
        self._newest_state = _NEVER

    def counters(self) -> dict:
        return dict(self.counts, uncommanded_states=self.counts["states"] - self.counts["commands"])

    def slot(self, stamp: int) -> int:
        if self._origin is None:
            self._origin = stamp
        return round((stamp - self._origin) / self.period_ns)

    def lacks(self, streams) -> bool:
        """Does a waiting state lack a sample of one of ``streams``?"""
        return any(slot not in self.pending[s] for slot in self.pending["state"] for s in streams)

    def arrive(self, stream: str, stamp: int, value) -> Match | object | None:
        """A sample of ``stream`` stamped ``stamp`` [ns]: the state to command now (a
        :class:`Match`), REPEAT (answer the last command again) or None."""
        slot = self.slot(stamp)
        if slot <= self._last_slot:
            if slot == self._last_slot and stream == "state":
                self.counts["repeated_states"] += 1
                return REPEAT
            self.counts["late_samples"] += 1
            return None
        queue = self.pending[stream]
        if stream == "state" and slot not in queue:
            self.counts["states"] += 1
        queue[slot] = (stamp, value)
        while len(queue) > self.keep:
            queue.popitem(last=False)
        if stream == "state":
            self._newest_state = max(self._newest_state, slot)
        pending = self.pending
        if all(slot in pending[s] for s in self.streams):
            if self.lockstep or slot == self._newest_state:
                return self._command(slot, *(pending[s].pop(slot) for s in self.streams))
            return None
        if stream == "state" and not self.lockstep:
            others = [self._stand_in(name, slot) for name in self.streams[1:]]
            if any(o is None for o in others):
                self.counts["without_stand_in"] += 1
                return None
            self.counts["stand_in_commands"] += 1
            return self._command(slot, pending["state"].pop(slot), *others)
        return None

    def _stand_in(self, stream: str, slot: int):
        """The sample of ``stream`` for ``slot``, else the newest one at most stale_slots
        slots before it, else None (references wait in the queue for later slots too)."""
        best = self.previous.get(stream)
        for k, entry in self.pending[stream].items():
            if k > slot:
                break
            best = (k, entry)
        return best[1] if best is not None and best[0] >= slot - self.stale_slots else None

    def _command(self, slot: int, state, ref, observed=None) -> Match:
        for name, queue in self.pending.items():  # older samples will never be commanded now
            while queue and next(iter(queue)) < slot:
                self.previous[name] = queue.popitem(last=False)
        for name, entry in (("ref", ref), ("observed", observed)):
            if entry is not None:  # kept under its own slot: a stand-in does not get younger
                self.previous[name] = (self.slot(entry[0]), entry)
        stamp = state[0]
        if self._t0 is None:
            self._t0 = stamp
        self._last_slot = slot
        self.counts["commands"] += 1
        return Match(stamp, (stamp - self._t0) * 1e-9, state[1], ref[1],
                     observed[1] if observed is not None else None)
