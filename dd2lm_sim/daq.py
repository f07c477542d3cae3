"""A simulated pair of MPV901A data-acquisition boards wired to the simulated arm.

It exposes analogue channels exactly as a board driver does, so the hardware
interface treats the simulated and the real arm alike; conversion to SI
units lives in :mod:`dd2lm_hw.calibration`.

Inputs (volts, in :data:`INPUT_CHANNELS` order): ``pot1, tach1, pot2,
tach2`` (:mod:`dd2lm_sim.sensors`) and ``vmon1, vmon2``, the applied motor
voltages through the monitor dividers (§3.5.1: "scaled down using a
potential divider"). Motor 1's channels use the ±adc_range_1 (10 V) board,
motor 2's the ±adc_range_2 (2.5 V) board (table 3.1), 12-bit each.
Outputs ``ao1, ao2``: 12-bit DACs over ±dac_range; the amplifier demand is
amplifier.gain × the DAC voltage. ``read_monitor`` converts the two monitor
channels again after an output was written: the amplifiers respond at once
(their dynamics are not modelled), so it shows the armature voltage the new
output makes them apply, with their voltage and current limits, at the
arm's present state.

Noise: white noise on the pots and tachs (``sensors.*_noise``) and tach
commutation ripple, from one ``numpy.random.default_rng(seed)``; ``noise``
switches all of it, ``ripple`` just the ripple. With ``aa_filter`` the pot and
tach signals pass through the appendix-C elliptic filter; the filter is
analogue, so ``advance`` runs it (and the arm) in steps of at most
:data:`AA_MAX_STEP` whatever the sample interval: discretised at a 34 Hz
sample step instead, its delay at the arm's frequencies would be 31 ms
instead of the analogue filter's 56 ms (call ``advance`` with a fixed dt).
Without it, each ``read_inputs`` is a fresh conversion with fresh noise.
"""
from __future__ import annotations

import math

import numpy as np

from dd2lm_sim.params import Params
from dd2lm_sim.sensors import AntiAliasFilter, Converter, tach_ripple

INPUT_CHANNELS = ("pot1", "tach1", "pot2", "tach2", "vmon1", "vmon2")
OUTPUT_CHANNELS = ("ao1", "ao2")
_FILTERED = slice(0, 4)  # pot and tach channels (appendix C)
#: Longest step [s] the analogue anti-aliasing filter is simulated with.
AA_MAX_STEP = 1e-3


class SimulatedDaq:
    """Analogue in/out channels of the simulated arm (see module docstring)."""

    input_channels = INPUT_CHANNELS
    output_channels = OUTPUT_CHANNELS

    def __init__(self, plant, params: Params, seed: int = 0, noise: bool = True,
                 ripple: bool | None = None, quantise: bool = True,
                 aa_filter: bool | None = None):
        self.plant = plant
        self.params = params
        self.noise = bool(noise)
        self.ripple = self.noise if ripple is None else bool(ripple)
        self.quantise = bool(quantise)
        self.aa_filter = params.daq.aa_filter if aa_filter is None else bool(aa_filter)
        d, s = params.daq, params.sensors
        r1, r2 = d.adc_range
        self.adc = Converter([r1, r1, r2, r2, r1, r2], d.adc_bits)
        self.monitor_adc = Converter([r1, r2], d.adc_bits)  # vmon1, vmon2 on their boards
        self.dac = Converter([d.dac_range, d.dac_range], d.dac_bits)
        self._rng = np.random.default_rng(seed)
        self._sigma = np.array([s.pot_noise_1, s.tach_noise_1, s.pot_noise_2, s.tach_noise_2,
                                0.0, 0.0])
        self._phase = self._rng.uniform(0.0, 2.0 * math.pi, 2)
        self._divider = np.asarray(s.vmon_divider, float)
        self._ao = np.zeros(2)
        self._filter = None
        self._filtered = None
        self._advance_dt = None
        self._closed = False

    # --------------------------------------------------------------- driver API
    def read_inputs(self) -> np.ndarray:
        """Convert every input channel once; volts in :attr:`input_channels` order."""
        self._check_open()
        if self.aa_filter:
            if self._filtered is None:
                self._filtered = self._analogue(ideal=True)[_FILTERED]
            volts = np.concatenate([self._filtered, self._monitor()])
            return self.adc.quantise(volts) if self.quantise else volts
        volts = self._analogue_floats()
        return np.array(self.adc.quantise_floats(volts) if self.quantise else volts)

    def read_monitor(self) -> np.ndarray:
        """Convert the monitor channels (vmon1, vmon2) once more, now [V]: the armature
        voltages under the outputs last written (no noise source is drawn from)."""
        self._check_open()
        demand = self.params.amplifier.gain * self._ao
        volts = self.plant.applied_voltage_for((float(demand[0]), float(demand[1]))) * self._divider
        return self.monitor_adc.quantise(volts) if self.quantise else volts

    def write_outputs(self, volts) -> None:
        """Set the DAC outputs [V] (``ao1, ao2``); beyond ±dac_range they saturate."""
        self._check_open()
        ao = np.asarray(volts, float)
        if ao.shape != (2,) or not (math.isfinite(ao[0]) and math.isfinite(ao[1])):
            raise ValueError(f"write_outputs needs two finite volts for {OUTPUT_CHANNELS}, "
                             f"got {volts!r}")
        self._ao = np.array(self.dac.quantise_floats(ao.tolist())) if self.quantise else np.clip(
            ao, -self.params.daq.dac_range, self.params.daq.dac_range)

    def advance(self, dt: float) -> None:
        """Let dt [s] pass: the arm moves under the last outputs (zero-order hold)."""
        self._check_open()
        gain = self.params.amplifier.gain
        a, b = self._ao.tolist()
        demand = (gain * a, gain * b)
        if not self.aa_filter:
            self.plant.step(dt, demand)
            return
        if self._advance_dt is None:
            self._advance_dt = dt
        elif not math.isclose(dt, self._advance_dt, rel_tol=1e-6):
            raise ValueError(f"advance(dt = {dt:g} s): the anti-aliasing filter was "
                             f"discretised for dt = {self._advance_dt:g} s; use a fixed dt")
        n = max(1, math.ceil(dt / AA_MAX_STEP - 1e-9))
        h = dt / n
        for _ in range(n):
            self.plant.step(h, demand)
            sample = self._analogue()[_FILTERED]
            if self._filter is None:
                # start in steady state on the signal's mean (no ripple, no noise)
                start = self._filtered if self._filtered is not None else \
                    self._analogue(ideal=True)[_FILTERED]
                self._filter = AntiAliasFilter(self.params, h, start)
            self._filtered = self._filter(sample)

    def close(self) -> None:
        """Release the boards: outputs go to 0 V; further calls raise."""
        self._ao = np.zeros(2)
        self._closed = True

    @property
    def outputs(self) -> np.ndarray:
        """The DAC voltages now applied [V]."""
        return self._ao.copy()

    # ---------------------------------------------------------------- signals
    def _monitor(self) -> np.ndarray:
        return self.plant.applied_voltage * self._divider

    def _analogue(self, ideal: bool = False) -> np.ndarray:
        """Sensor voltages now, before the converter [V]; ``ideal``: no ripple or noise."""
        s = self.params.sensors
        q1, q2, v1, v2 = self.plant.state[0:4]
        ua1, ua2 = self.plant.applied_voltage
        t1, t2 = s.tach_gain_1 * v1, s.tach_gain_2 * v2
        if self.ripple and not ideal:
            t1 += tach_ripple(v1, q1, s.tach_gain_1, s.tach_ripple_1, s.tach_segments_1,
                              self._phase[0])
            t2 += tach_ripple(v2, q2, s.tach_gain_2, s.tach_ripple_2, s.tach_segments_2,
                              self._phase[1])
        volts = np.array([q1 / s.pot_gain_1, t1, q2 / s.pot_gain_2, t2,
                          ua1 * self._divider[0], ua2 * self._divider[1]])
        if self.noise and not ideal:
            volts += self._sigma * self._rng.standard_normal(6)
        return volts

    def _analogue_floats(self) -> list:
        """:meth:`_analogue` (not ideal) as a list of floats, with the same operations."""
        s = self.params.sensors
        q1, q2, v1, v2 = self.plant.state[0:4]
        ua1, ua2 = self.plant.applied_voltage.tolist()
        t1, t2 = s.tach_gain_1 * v1, s.tach_gain_2 * v2
        phase = self._phase
        if self.ripple:
            t1 += tach_ripple(v1, q1, s.tach_gain_1, s.tach_ripple_1, s.tach_segments_1, phase[0])
            t2 += tach_ripple(v2, q2, s.tach_gain_2, s.tach_ripple_2, s.tach_segments_2, phase[1])
        divider = self._divider
        volts = [q1 / s.pot_gain_1, t1, q2 / s.pot_gain_2, t2, ua1 * divider[0], ua2 * divider[1]]
        if self.noise:
            z = (self._sigma * self._rng.standard_normal(6)).tolist()
            volts = [v + n for v, n in zip(volts, z)]
        return volts

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the simulated DAQ is closed")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
