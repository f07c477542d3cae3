"""Per-stage timestamps of the control path, for finding where a tick's time goes.

Off unless the environment names a directory in ``DD2LM_TRACE_DIR``: then a
node's :class:`StageTrace` keeps ``(stage, sample stamp, time)`` rows in
memory (one ``time.time_ns()`` and a list append per mark, about 0.3 µs) and
writes them at close to ``<dir>/<node>.npz`` (``stages``: the stage names,
``rows``: int64 ``(stage index, stamp [ns], time [ns])``). Times are the
system clock (``CLOCK_REALTIME``), the clock of the sample stamps and of
DDS's reception times, so rows of different processes compare directly.
``bench.stage_trace`` runs the stack with it and prints the breakdown.
"""
from __future__ import annotations

import os
import time
from pathlib import Path

ENV = "DD2LM_TRACE_DIR"


class StageTrace:
    """The stage timestamps of one node; ``enabled`` False (no ``DD2LM_TRACE_DIR``) makes
    :meth:`mark` return at once."""

    def __init__(self, node: str, environ=os.environ):
        directory = environ.get(ENV, "")
        self.enabled = bool(directory)
        self.path = Path(directory) / f"{node}.npz" if directory else None
        self.stages: dict[str, int] = {}
        self.rows: list[tuple[int, int, int]] = []

    def mark(self, stage: str, stamp: int | None, t_ns: int | None = None) -> None:
        """Stage ``stage`` of the sample stamped ``stamp`` [ns] happened at ``t_ns`` (now)."""
        if not self.enabled or stamp is None:
            return
        index = self.stages.setdefault(stage, len(self.stages))
        self.rows.append((index, int(stamp), time.time_ns() if t_ns is None else int(t_ns)))

    def write(self) -> None:
        """Write the rows (once, at the node's close)."""
        if not self.enabled:
            return
        import numpy as np
        self.path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(self.path, stages=np.array(list(self.stages)),
                 rows=np.array(self.rows, dtype=np.int64).reshape(-1, 3))


def load(directory: str | Path) -> dict[str, dict[str, dict[int, int]]]:
    """The rows written in ``directory``: node -> stage -> {stamp: time [ns]} (the first
    time a stage was marked for a stamp)."""
    import numpy as np
    out: dict[str, dict[str, dict[int, int]]] = {}
    for path in sorted(Path(directory).glob("*.npz")):
        data = np.load(path)
        names = list(data["stages"])
        stages: dict[str, dict[int, int]] = {str(n): {} for n in names}
        for index, stamp, t in data["rows"].tolist():
            stages[str(names[index])].setdefault(stamp, t)
        out[path.stem] = stages
    return out
