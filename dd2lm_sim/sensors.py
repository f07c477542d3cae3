"""Sensor voltages and the converters between them and numbers.

Potentiometer: v = q/pot_gain [V] (table 3.1, 2.618 rad/V; q2 is measured
between the links). Tachometer: v = K·ω + ½·r·K·|ω|·sin(N·θ + φ) [V] with K
the gain [V/(rad/s)], r the commutation ripple as a peak-to-peak fraction
(appendix A: 2 % and 5 % at 500 rpm, taken as a constant fraction of the
output at every speed), N commutator segments so the ripple frequency is
N·|ω|/2π [Hz], tied to the shaft angle θ, and φ the segment phase at θ = 0.
White noise of a set standard deviation [V] is added to each sample.
"""
from __future__ import annotations

import math

import numpy as np

from dd2lm_sim.params import Params


class Converter:
    """A bipolar converter: ``bits`` over ±``full_scale`` volts, offset-binary codes.

    Step (LSB) = 2·full_scale/2**bits; the output is clipped to
    [−full_scale, full_scale − LSB], as a real 12-bit ADC or DAC does.
    """

    def __init__(self, full_scale, bits: int):
        self.full_scale = np.asarray(full_scale, float)
        self.bits = int(bits)
        self.lsb = 2.0 * self.full_scale / 2 ** self.bits
        self._mid = 2 ** (self.bits - 1) + 0.5
        self._top = 2 ** self.bits - 1.0
        self._plain = None   # ((lsb, full_scale) per channel) for quantise_floats

    def _code_values(self, volts) -> np.ndarray:
        raw = np.floor(np.asarray(volts, float) / self.lsb + self._mid)
        return np.minimum(np.maximum(raw, 0.0), self._top)  # (np.clip costs 4x as much)

    def codes(self, volts) -> np.ndarray:
        """Integer codes 0 … 2**bits − 1 for these voltages."""
        return self._code_values(volts).astype(np.int64)

    def volts(self, codes) -> np.ndarray:
        """Voltages the codes stand for."""
        return np.asarray(codes) * self.lsb - self.full_scale

    def quantise(self, volts) -> np.ndarray:
        """The voltage after conversion (nearest step, clipped to the range)."""
        return self._code_values(volts) * self.lsb - self.full_scale

    def quantise_floats(self, volts: list) -> list:
        """:meth:`quantise` of one value per channel in plain floats (the same operations: the
        DAQ's per-sample path, where numpy's per-call cost exceeds the arithmetic)."""
        if self._plain is None:
            self._plain = list(zip(np.broadcast_to(self.lsb, (len(volts),)).tolist(),
                                   np.broadcast_to(self.full_scale, (len(volts),)).tolist()))
        mid, top, floor = self._mid, self._top, math.floor
        out = []
        for v, (lsb, full_scale) in zip(volts, self._plain):
            code = float(floor(v / lsb + mid))
            code = 0.0 if code < 0.0 else code
            out.append((top if code > top else code) * lsb - full_scale)
        return out


def tach_ripple(omega: float, theta: float, gain: float, ripple: float, segments: int,
                phase: float) -> float:
    """Commutation ripple voltage [V] of a tachometer at ω [rad/s], shaft angle θ [rad]."""
    return 0.5 * ripple * gain * abs(omega) * math.sin(segments * theta + phase)


class AntiAliasFilter:
    """Analogue anti-aliasing low-pass on several channels (appendix C), per sample.

    An elliptic filter of ``daq.aa_order`` poles, pass-band edge
    ``daq.aa_cutoff`` [Hz], ripple ``aa_ripple`` and attenuation
    ``aa_attenuation`` [dB], discretised for sample interval dt by the
    bilinear transform pre-warped at the edge (scipy.signal.ellip with fs), as
    second-order sections scaled to unit d.c. gain. The state starts in steady state at ``initial``.
    """

    def __init__(self, params: Params, dt: float, initial):
        d = params.daq
        fs = 1.0 / dt
        if d.aa_cutoff >= 0.5 * fs:
            raise ValueError(f"daq.aa_cutoff = {d.aa_cutoff} Hz must be below the Nyquist "
                             f"frequency {0.5 * fs:g} Hz of the {dt:g} s step")
        self.dt = dt
        from scipy import signal  # (here, not at import: it costs a node about a second)
        self.sos = signal.ellip(d.aa_order, d.aa_ripple, d.aa_attenuation, d.aa_cutoff,
                                btype="low", output="sos", fs=fs)
        # an even-order elliptic filter sits at the bottom of its ripple at d.c.;
        # scale to unit d.c. gain so a calibrated channel reads true at rest
        _, h0 = signal.sosfreqz(self.sos, worN=[0.0], fs=fs)
        self.sos[0, :3] /= h0[0].real
        self._coef = [tuple(float(c) for c in (sec[0], sec[1], sec[2], sec[4], sec[5]))
                      for sec in self.sos]
        zi = signal.sosfilt_zi(self.sos)
        # transposed direct form II state per channel and section, as scipy's sosfilt
        self._z = [[[float(a) * x0, float(b) * x0] for a, b in zi]
                   for x0 in np.asarray(initial, float)]

    def __call__(self, sample) -> np.ndarray:
        """Filter one sample (one value per channel) and return the output."""
        out = []
        for x, z in zip(sample, self._z):
            x = float(x)
            for (b0, b1, b2, a1, a2), zk in zip(self._coef, z):
                y = b0 * x + zk[0]
                zk[0] = b1 * x - a1 * y + zk[1]
                zk[1] = b2 * x - a2 * y
                x = y
            out.append(x)
        return np.array(out)
