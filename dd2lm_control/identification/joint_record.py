"""One joint's recorded motion and voltage, and its preparation for fitting.

Real recordings have unequal sample times, gaps and two topics on different
clocks. :func:`uniform_segments` puts voltage and motion on one uniform time
base per gap-free stretch: angle and velocity interpolated linearly, the
voltage as its mean over each sample interval with every voltage sample held
until the next (the amplifier holds each command).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dd2lm_control import interface

#: Fewest samples a gap-free segment needs to be used.
MIN_SEGMENT_SAMPLES = 20


class IdentificationError(ValueError):
    """The data cannot be used for identification; the message says why."""


@dataclass(frozen=True)
class JointRecord:
    """Samples of one joint (1-based ``joint``).

    ``t`` [s] with angle ``q`` [rad] and velocity ``v`` [rad/s] (``v`` may be
    None when the recording has no velocity); ``t_u`` [s] with armature
    voltage ``u`` [V]. ``source`` names where the data came from for errors.
    """
    joint: int
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray | None
    t_u: np.ndarray
    u: np.ndarray
    source: str = "data"


@dataclass(frozen=True)
class Segment:
    """A gap-free stretch on a uniform grid: times t [s] (step dt), u [V], q [rad], v [rad/s]."""
    t: np.ndarray
    u: np.ndarray
    q: np.ndarray
    v: np.ndarray | None

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])


def _check_series(name: str, t: np.ndarray, values: dict[str, np.ndarray | None]) -> None:
    if t.ndim != 1 or len(t) == 0:
        raise IdentificationError(f"{name}: no samples")
    if not np.all(np.isfinite(t)):
        raise IdentificationError(f"{name}: sample times contain NaN or infinity")
    for field, x in values.items():
        if x is None:
            continue
        if x.shape != t.shape:
            raise IdentificationError(f"{name}.{field}: {x.shape[0] if x.ndim else 0} values "
                                      f"for {len(t)} sample times")
        bad = np.flatnonzero(~np.isfinite(x))
        if len(bad):
            raise IdentificationError(f"{name}.{field}: sample {bad[0]} (t = {t[bad[0]]:.6g} s) "
                                      "is NaN or infinite")


def _sorted_unique(t: np.ndarray, *xs):
    """Sort by time and drop repeated time stamps (keeping the last value)."""
    order = np.argsort(t, kind="stable")
    t = t[order]
    keep = np.append(np.diff(t) > 0, True)
    return (t[keep],) + tuple(None if x is None else x[order][keep] for x in xs)


def make_record(joint: int, t, q, v, t_u, u, source: str = "data") -> JointRecord:
    """Validate arrays of one joint into a :class:`JointRecord` (sorted, duplicates dropped)."""
    t, q = np.asarray(t, float), np.asarray(q, float)
    v = None if v is None else np.asarray(v, float)
    t_u, u = np.asarray(t_u, float), np.asarray(u, float)
    _check_series(f"{source}: motion", t, {"angle": q, "velocity": v})
    _check_series(f"{source}: voltage", t_u, {"voltage": u})
    t, q, v = _sorted_unique(t, q, v)
    t_u, u = _sorted_unique(t_u, u)
    return JointRecord(joint, t, q, v, t_u, u, source)


def record_from_bag(path: str | Path, joint: int, motion_topic: str = interface.JOINT_STATES,
                    voltage_topic: str = interface.APPLIED_VOLTAGE) -> JointRecord:
    """Read joint ``joint`` (1-based) from a bag's motion and voltage topics.

    Raises :class:`dd2lm_control.bag.BagError` for a missing bag or topic and
    :class:`IdentificationError` for a joint index the bag does not have.
    """
    from dd2lm_control.bag import read_topics, topic_name

    data = read_topics(path, [motion_topic, voltage_topic])
    motion, volts = data[motion_topic], data[voltage_topic]
    pos, vel = motion.values["position"], motion.values["velocity"]
    u = volts.values["data"]
    n_pos = pos.shape[1] if pos.ndim == 2 else 0
    n_u = u.shape[1] if u.ndim == 2 else 0
    n = min(n_pos, n_u)
    if not 1 <= joint <= n:
        raise IdentificationError(
            f"joint {joint} is out of range: must be 1..{n} ({topic_name(motion_topic)} has "
            f"{n_pos} positions, {topic_name(voltage_topic)} has {n_u} voltages per message)")
    j = joint - 1
    v = vel[:, j] if vel.ndim == 2 and vel.shape[1] > j else None
    return make_record(joint, motion.t, pos[:, j], v, volts.t, u[:, j], source=str(path))


def interval_mean(t_u: np.ndarray, u: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Mean over [t[k], t[k+1]) of the voltage held from each sample (t_u, u); the last
    grid point gets the voltage held at it. Exact for any voltage rate or latency."""
    # ∫u dt of the held signal is piecewise linear between the voltage samples
    U = np.concatenate([[0.0], np.cumsum(u[:-1] * np.diff(t_u))])
    held = np.clip(np.searchsorted(t_u, t, side="right") - 1, 0, len(u) - 1)
    area = U[held] + u[held] * (t - t_u[held])
    out = np.empty(len(t))
    out[:-1] = np.diff(area) / np.diff(t)
    out[-1] = u[held[-1]]
    return out


def _gaps(t: np.ndarray, limit: float) -> np.ndarray:
    """Indices i where t[i+1] - t[i] exceeds ``limit``."""
    return np.flatnonzero(np.diff(t) > limit)


def uniform_segments(rec: JointRecord, rate: float | None = None, gap_factor: float = 3.0,
                     min_samples: int = MIN_SEGMENT_SAMPLES) -> list[Segment]:
    """Resample a record onto a uniform grid, split at gaps in either topic.

    ``rate`` [Hz] defaults to the median motion sample rate. A gap is a step
    longer than ``gap_factor`` sample intervals; segments shorter than
    ``min_samples`` are dropped.
    """
    if len(rec.t) < min_samples:
        raise IdentificationError(f"{rec.source}: too few samples: {len(rec.t)} motion samples, "
                                  f"need at least {min_samples}")
    if len(rec.t_u) < 2:
        raise IdentificationError(f"{rec.source}: too few samples: {len(rec.t_u)} voltage "
                                  "samples, need at least 2")
    dt = 1.0 / rate if rate else float(np.median(np.diff(rec.t)))
    if not dt > 0:
        raise IdentificationError(f"rate = {rate!r} must be > 0 Hz")
    limit = gap_factor * max(dt, float(np.median(np.diff(rec.t))))
    limit_u = gap_factor * float(np.median(np.diff(rec.t_u)))
    start, stop = max(rec.t[0], rec.t_u[0]), min(rec.t[-1], rec.t_u[-1])
    if stop <= start:
        raise IdentificationError(f"{rec.source}: the motion and voltage samples do not overlap in time")
    # Spans [a, b] free of gaps in both topics.
    bounds = [(start, stop)]
    for times, lim in ((rec.t, limit), (rec.t_u, max(limit, limit_u))):
        cuts = [(times[i], times[i + 1]) for i in _gaps(times, lim)]
        new = []
        for a, b in bounds:
            for lo, hi in cuts:
                if a < hi and lo < b:
                    if lo > a:
                        new.append((a, lo))
                    a = max(a, hi)
            if b > a:
                new.append((a, b))
        bounds = new
    segments = []
    for a, b in bounds:
        t = a + dt * np.arange(int(np.floor((b - a) / dt + 1e-9)) + 1)
        if len(t) < min_samples:
            continue
        u = interval_mean(rec.t_u, rec.u, t)
        v = None if rec.v is None else np.interp(t, rec.t, rec.v)
        segments.append(Segment(t, u, np.interp(t, rec.t, rec.q), v))
    if not segments:
        raise IdentificationError(f"{rec.source}: too few samples: no gap-free stretch of at least "
                                  f"{min_samples} samples at {1 / dt:.4g} Hz")
    return segments
