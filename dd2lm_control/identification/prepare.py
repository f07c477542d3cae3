"""Pre-filtering and the friction regressors shared by the identification methods.

Every signal goes through the same zero-phase first-order Butterworth
low-pass (20 Hz in §4.2.3, ``scipy.signal.filtfilt``), so the linear motor
equation still holds between the filtered signals. The stiction 'inputs'
sign(ω+|ω|) = [ω>0] and sign(ω−|ω|) = −[ω<0] are built from the filtered
velocity and then filtered the same way.

While stiction holds the link (ω = 0, ω̇ = 0) the friction torque is whatever
balances the motor torque, so eq 4.3 with the kinetic levels does not hold.
But then I·ω̇ = 0 exactly: replacing the voltage by zero on those stretches
makes the equation exact for the whole record. Stretches shorter than a few
samples (a velocity reversal) keep their voltage.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, filtfilt

from dd2lm_control.identification.joint_record import IdentificationError, Segment


@dataclass(frozen=True)
class Prepared:
    """One segment ready for fitting, all filtered: t [s], u [V] (zero where stuck),
    q [rad], v [rad/s], pos = [ω>0], neg = −[ω<0], ``stuck`` mask (unfiltered)."""
    t: np.ndarray
    u: np.ndarray
    q: np.ndarray
    v: np.ndarray
    pos: np.ndarray
    neg: np.ndarray
    stuck: np.ndarray

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])


def lowpass(x: np.ndarray, dt: float, cutoff: float) -> np.ndarray:
    """Zero-phase first-order Butterworth low-pass at ``cutoff`` [Hz]."""
    b, a = butter(1, cutoff, fs=1.0 / dt)
    return filtfilt(b, a, x)


def _short_runs(mask: np.ndarray, shortest: int) -> np.ndarray:
    """The part of ``mask`` made of True runs shorter than ``shortest`` samples."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    out = np.zeros_like(mask)
    for a, b in zip(starts, stops):
        if b - a < shortest:
            out[a:b] = True
    return out


#: Fewest samples a stretch of motion needs to be fitted on its own.
MIN_STRETCH = 10


def moving_stretches(stuck: np.ndarray, shortest: int = MIN_STRETCH) -> list[tuple[int, int]]:
    """Index ranges [a, b) where the link moves, at least ``shortest`` samples long."""
    edges = np.diff(np.concatenate([[1], stuck.astype(np.int8), [1]]))
    return [(a, b) for a, b in zip(np.flatnonzero(edges == -1), np.flatnonzero(edges == 1))
            if b - a >= shortest]


def _noise_gain(dt: float, cutoff: float, derivative: bool) -> float:
    """Noise std left in the filtered velocity per unit std the pre-filter removes, for white
    measurement noise on the velocity (``derivative`` False) or on the angle (True)."""
    x = np.random.default_rng(0).standard_normal(8192)
    y = lowpass(x, dt, cutoff)
    left = np.gradient(y, dt) if derivative else y
    return float(np.std(left[100:-100]) / np.std((x - y)[100:-100]))


def stationary_threshold(raw: np.ndarray, filtered: np.ndarray, v_filt: np.ndarray, dt: float,
                         cutoff: float, derivative: bool) -> float:
    """Speed [rad/s] below which the link counts as stationary.

    Three standard deviations of the noise left in the filtered velocity,
    estimated from what the pre-filter removed from the raw velocity (or, for
    ``derivative``, from the raw angle the velocity is differentiated from),
    and at least 1 % of the typical (95th percentile) speed.
    """
    typical = float(np.percentile(np.abs(v_filt), 95))
    noise = float(np.std(raw - filtered)) * _noise_gain(dt, cutoff, derivative)
    return max(3.0 * noise, 0.01 * typical, 1e-9)


def prepare(segments: list[Segment], cutoff: float = 20.0,
            threshold: float | None = None) -> tuple[list[Prepared], float]:
    """Filter segments and build the regressors; returns them and the stationary threshold used."""
    dt = segments[0].dt
    nyquist = 0.5 / dt
    if not 0 < cutoff < nyquist:
        raise IdentificationError(f"pre-filter cutoff = {cutoff:g} Hz is out of range: must be > 0 "
                                  f"and below the data's Nyquist frequency {nyquist:.4g} Hz")
    filt = [(lowpass(s.q, dt, cutoff), None if s.v is None else lowpass(s.v, dt, cutoff)) for s in segments]
    filt = [(q, v if v is not None else np.gradient(q, dt)) for q, v in filt]
    if threshold is None:
        derivative = any(seg.v is None for seg in segments)
        raw = np.concatenate([seg.q if derivative else seg.v for seg in segments])
        kept = np.concatenate([q if derivative else v for (q, v) in filt])
        threshold = stationary_threshold(raw, kept, np.concatenate([v for _, v in filt]), dt, cutoff,
                                         derivative)
    elif not threshold >= 0:
        raise IdentificationError(f"stationary threshold = {threshold!r} must be >= 0 rad/s")
    shortest = max(3, int(round(0.03 / dt)))
    out = []
    for seg, (q, v) in zip(segments, filt):
        still = np.abs(v) <= threshold
        stuck = still & ~_short_runs(still, shortest)
        out.append(Prepared(
            t=seg.t, u=lowpass(np.where(stuck, 0.0, seg.u), dt, cutoff), q=q, v=v,
            pos=lowpass((v > threshold).astype(float), dt, cutoff),
            neg=lowpass(-(v < -threshold).astype(float), dt, cutoff), stuck=stuck))
    return out, threshold
