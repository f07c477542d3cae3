"""One number of the thesis beside ours: a :class:`Row`, its :class:`Tolerance` and verdict.

A row holds the thesis's value and the project's (a number or a list of
numbers of the same shape), the tolerance that decides whether they agree,
and, when they do not, the reason: the physical or methodological cause,
with the numbers that show it. A row that differs without a reason is a bug
(:func:`row` refuses it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

VERDICTS = ("reproduced", "differs")

#: kinds of :class:`Tolerance`
KINDS = ("rel", "abs", "factor", "at_least", "at_most", "range", "factor_range", "equal")


@dataclass(frozen=True)
class Tolerance:
    """How close ours must be to the thesis's value, element by element.

    ``rel``: |ours − thesis| ≤ value·|thesis| (+ ``floor`` absolute, for zeros);
    ``abs``: |ours − thesis| ≤ value; ``factor``: ours/thesis within
    [1/value, value] (same sign); ``at_least``/``at_most``: ours ≥ / ≤ the
    thesis's value (a bound the thesis's text implies); ``range``: ours within
    [lo − value, hi + value] where lo, hi are the thesis's values of its
    repeated tests (``thesis`` then has a trailing axis of two); ``factor_range``:
    ours within [lo/value, hi·value]; ``equal``:
    the same numbers. ``why`` says where the tolerance comes from.
    """
    kind: str
    value: float = 0.0
    floor: float = 0.0
    why: str = ""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"tolerance kind {self.kind!r}: choose one of {', '.join(KINDS)}")
        if not (math.isfinite(self.value) and self.value >= 0 and self.floor >= 0):
            raise ValueError(f"tolerance value {self.value!r}, floor {self.floor!r} must be >= 0")

    def agrees(self, thesis, project) -> bool:
        t, p = np.asarray(thesis, float), np.asarray(project, float)
        if not np.all(np.isfinite(p)):
            return False
        if self.kind in ("range", "factor_range"):
            lo, hi = np.min(t, axis=-1), np.max(t, axis=-1)
            if self.kind == "factor_range":
                return bool(np.all((p >= lo / self.value) & (p <= hi * self.value)))
            return bool(np.all((p >= lo - self.value) & (p <= hi + self.value)))
        if t.shape != p.shape:
            raise ValueError(f"thesis shape {t.shape} and project shape {p.shape} differ")
        if self.kind == "rel":
            return bool(np.all(np.abs(p - t) <= self.value * np.abs(t) + self.floor))
        if self.kind == "abs":
            return bool(np.all(np.abs(p - t) <= self.value))
        if self.kind == "factor":
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = p / t
            return bool(np.all((ratio >= 1.0 / self.value) & (ratio <= self.value)))
        if self.kind == "at_least":
            return bool(np.all(p >= t))
        if self.kind == "at_most":
            return bool(np.all(p <= t))
        return bool(np.array_equal(p, t))

    def describe(self) -> str:
        rel = (f"equal to round-off ({self.value:g} relative)" if self.value < 1e-6
               else f"within {100 * self.value:g} %")
        text = {"rel": rel + (f" (or {self.floor:g})" if self.floor else ""),
                "abs": f"within ±{self.value:g}",
                "factor": f"within a factor {self.value:g}",
                "at_least": "at least the thesis's value",
                "at_most": "at most the thesis's value",
                "range": f"within the thesis's tests' range ±{self.value:g}",
                "factor_range": f"within a factor {self.value:g} of the thesis's tests' range",
                "equal": "equal"}[self.kind]
        return f"{text}: {self.why}" if self.why else text


@dataclass(frozen=True)
class Row:
    """One compared number: see the module docstring; ``chapter`` groups the report."""
    id: str
    chapter: str
    source: str
    quantity: str
    thesis: object
    project: object
    tolerance: Tolerance
    reason: str = ""
    note: str = ""
    unit: str = ""
    figure: str | None = None         # our figure's file name, beside ``thesis_figure``
    thesis_figure: str | None = None  # e.g. "fig 5.11"
    beside: str = ""                  # a figure shown beside the row (e.g. the ROS stack's)
    tests: object = None              # 'range' rows: the thesis's value per repeated test

    @property
    def verdict(self) -> str:
        ok = self.tolerance.agrees(self.thesis if self.tests is None else self.tests, self.project)
        return "reproduced" if ok else "differs"

    def as_dict(self) -> dict:
        out = {"id": self.id, "chapter": self.chapter, "source": self.source,
               "quantity": self.quantity, "thesis": self.thesis, "project": self.project,
               "tolerance": self.tolerance.describe(), "verdict": self.verdict,
               "reason": self.reason if self.verdict == "differs" else "", "unit": self.unit}
        for key in ("note", "figure", "thesis_figure", "beside", "tests"):
            if getattr(self, key):
                out[key] = getattr(self, key)
        return out


def _plain(value):
    """A number or nested list of plain floats (JSON), rounded to 6 significant digits."""
    arr = np.asarray(value, float)
    if arr.ndim == 0:
        return float(f"{float(arr):.6g}")
    return [_plain(v) for v in arr]


def row(id: str, chapter: str, source: str, quantity: str, thesis, project, tolerance: Tolerance,
        reason: str = "", tests=None, **extra) -> Row:
    """Build a row with plain-float values; refuse a differing row without a reason, and
    values whose shapes differ."""
    t, p = _plain(thesis), _plain(project)
    if np.shape(t) != np.shape(p):
        raise ValueError(f"row {id}: thesis shape {np.shape(t)} and project shape {np.shape(p)} differ")
    r = Row(id, chapter, source, quantity, t, p, tolerance, reason,
            tests=None if tests is None else _plain(tests), **extra)
    if r.verdict == "differs" and not reason.strip():
        raise ValueError(f"row {id} differs (thesis {t}, project {p}) and gives no reason")
    return r
