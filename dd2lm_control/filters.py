"""Stateful low-pass filters for tachometer and position signals.

The thesis filters the tachometers with second-order Butterworth low-passes
at 10 Hz (§3.3) and, as anti-aliasing before the observer, 15 Hz (§5.4.1).
Coefficients come from :func:`scipy.signal.butter` as second-order sections;
:meth:`ButterworthLowPass.step` runs them one sample at a time (transposed
direct form II, the recursion :func:`scipy.signal.sosfilt` uses) so a 1 kHz
loop pays no per-call scipy overhead, and :meth:`filter` runs a block
through ``sosfilt`` with the same state. (scipy.signal is imported where a filter is
designed, not with this module: it costs a node about a second of start-up.)
"""
from __future__ import annotations

import math

import numpy as np

#: Tachometer filter of §3.3 and the observer's anti-aliasing filter of §5.4.1 [Hz].
TACHOMETER_CUTOFF_HZ = 10.0
ANTI_ALIAS_CUTOFF_HZ = 15.0


class ButterworthLowPass:
    """Butterworth low-pass on ``channels`` signals sampled at ``fs`` [Hz]."""

    def __init__(self, cutoff_hz: float, fs: float, order: int = 2, channels: int = 2):
        if not (math.isfinite(fs) and fs > 0):
            raise ValueError(f"fs = {fs} must be a sample rate > 0 Hz")
        if not (math.isfinite(cutoff_hz) and 0 < cutoff_hz < fs / 2):
            raise ValueError(f"cutoff_hz = {cutoff_hz} must be > 0 and below the Nyquist "
                             f"frequency {fs / 2} Hz")
        if int(order) < 1 or int(channels) < 1:
            raise ValueError(f"order = {order} and channels = {channels} must be >= 1")
        self.cutoff_hz, self.fs, self.order = float(cutoff_hz), float(fs), int(order)
        from scipy import signal
        self.sos = signal.butter(self.order, self.cutoff_hz, btype="low", fs=self.fs, output="sos")
        self.channels = int(channels)
        # state per section and channel: shape (sections, 2, channels), as sosfilt's zi with axis=0
        self.zi = np.zeros((self.sos.shape[0], 2, self.channels))

    def reset(self, value=None) -> None:
        """Start at rest (zero), or settled at ``value`` (a constant input)."""
        if value is None:
            self.zi[:] = 0.0
        else:
            from scipy import signal
            steady = signal.sosfilt_zi(self.sos)  # (sections, 2) for a unit step
            self.zi[:] = steady[:, :, None] * np.broadcast_to(np.asarray(value, float), (self.channels,))

    def step(self, x) -> np.ndarray:
        """Filter one sample per channel; returns the filtered values."""
        y = np.array(x, dtype=float)
        zi = self.zi
        for k, (b0, b1, b2, _a0, a1, a2) in enumerate(self.sos):
            z = zi[k]
            out = b0 * y + z[0]
            z[0] = b1 * y - a1 * out + z[1]
            z[1] = b2 * y - a2 * out
            y = out
        return y

    def filter(self, x) -> np.ndarray:
        """Filter a block of shape (samples, channels), continuing from the state."""
        from scipy import signal
        y, self.zi = signal.sosfilt(self.sos, np.asarray(x, float), axis=0, zi=self.zi)
        return y
