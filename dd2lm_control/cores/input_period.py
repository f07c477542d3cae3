"""Do a node's inputs come at its own period? (no ROS)

Nodes started by hand can run at mismatched rates: a node-specific entry in
a parameter file beats ``-p rate_hz``, so e.g. the hardware node may stay at
1000 Hz while the controller and the trajectory node run at 250 Hz, and the
controller then pairs four states with each slot. :class:`PeriodWatch`
estimates each watched input's period from its sample stamps — not from
arrival times, so lockstep (sim time) and a loaded host measure the same —
as the median of WINDOW differences of increasing stamps (a skipped tick or
a lost sample is a multiple of the period and hardly moves the median; a
repeated or older stamp is passed over). After each WINDOW new differences
an input whose period differs from the node's own by more than TOLERANCE
(relative) is *mismatched*; :meth:`PeriodWatch.arrive` returns the message
to log when an input becomes mismatched or matches again, and
:meth:`~PeriodWatch.values` gives the /diagnostics entries.
"""
from __future__ import annotations

import statistics

WINDOW = 50  # stamp differences per verdict
TOLERANCE = 0.2  # relative difference of periods that counts as a mismatch
#: the other cause of a longer period: a hardware clock that skips ticks (its samples, and the
#: commands that answer them, come at a multiple of the period)
OVERRUN_HINT = " (if they have it, the hardware node is skipping ticks: 'overrun' on its /diagnostics)"


class PeriodWatch:
    """The periods of ``inputs`` (names) against the node's own ``period_ns`` [ns]."""

    def __init__(self, period_ns: int, inputs, window: int = WINDOW, tolerance: float = TOLERANCE):
        if not period_ns > 0:
            raise ValueError(f"period_ns = {period_ns} must be > 0 ns")
        self.period_ns = period_ns
        self.window = window
        self.tolerance = tolerance
        self._last: dict[str, int | None] = {name: None for name in inputs}
        self._diffs: dict[str, list[int]] = {name: [] for name in self._last}
        self.periods: dict[str, int | None] = {name: None for name in self._last}  # [ns]
        self.mismatched: set[str] = set()

    def arrive(self, name: str, stamp: int | None) -> str | None:
        """A sample of input ``name`` stamped ``stamp`` [ns]: a message when the input has
        just become mismatched or matches again, else None."""
        last = self._last[name]
        if stamp is None or (last is not None and stamp <= last):
            return None
        self._last[name] = stamp
        if last is None:
            return None
        diffs = self._diffs[name]
        diffs.append(stamp - last)
        if len(diffs) < self.window:
            return None
        period = int(statistics.median(diffs))
        diffs.clear()
        self.periods[name] = period
        wrong = abs(period - self.period_ns) > self.tolerance * self.period_ns
        if wrong == (name in self.mismatched):
            return None
        if wrong:
            self.mismatched.add(name)
            return self.message(name)
        self.mismatched.discard(name)
        return f"{name} now comes every {_ms(period)} ({_hz(period)}), this node's period"

    def message(self, name: str) -> str:
        """Why ``name`` is mismatched (say how to fix it)."""
        period = self.periods[name]
        return (f"{name} comes every {_ms(period)} ({_hz(period)}) but this node runs every "
                f"{_ms(self.period_ns)} ({_hz(self.period_ns)}, rate_hz): give every node of the "
                f"stack the same rate_hz{OVERRUN_HINT}")

    def decided(self, name: str) -> bool:
        """Has ``name``'s period been estimated at least once?"""
        return self.periods[name] is not None

    def values(self) -> dict[str, str]:
        """/diagnostics entries: ``<input>_period_ms`` (empty before a verdict) and
        ``rate_mismatch`` (the mismatched inputs, comma separated)."""
        out = {f"{name}_period_ms": "" if p is None else f"{p * 1e-6:.3f}"
               for name, p in self.periods.items()}
        out["rate_mismatch"] = ",".join(sorted(self.mismatched))
        return out


def _ms(period_ns: int) -> str:
    return f"{period_ns * 1e-6:.3g} ms"


def _hz(period_ns: int) -> str:
    rate = 1e9 / period_ns
    return f"{rate:.0f} Hz" if rate >= 100 else f"{rate:.3g} Hz"
