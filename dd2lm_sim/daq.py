"""A simulated set of MPV901A data-acquisition boards wired to the simulated arm (n joints).

It exposes analogue channels exactly as a board driver does, so the hardware
interface treats the simulated and the real arm alike; conversion to SI
units lives in :mod:`dd2lm_hw.calibration`.

Inputs (volts, in :func:`input_channels` order; the DD2lm's
:data:`INPUT_CHANNELS`): ``pot1, tach1, pot2, tach2, ...`` (:mod:`dd2lm_sim.sensors`)
and ``vmon1, vmon2, ...``, the applied motor voltages through the monitor
dividers (§3.5.1: "scaled down using a potential divider"). Motor j's channels
use the ±adc_range_j board (the DD2lm: 10 V for motor 1, 2.5 V for motor 2,
table 3.1), 12-bit each; every value per joint is the parameters'.
Outputs ``ao1, ao2, ...``: 12-bit DACs over ±dac_range; the amplifier demand is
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



def input_channels(n: int) -> tuple[str, ...]:
    """The input channels of n joints: pot1, tach1, ..., potn, tachn, vmon1, ..., vmonn."""
    return tuple(c for j in range(1, n + 1) for c in (f"pot{j}", f"tach{j}")) + tuple(
        f"vmon{j}" for j in range(1, n + 1))


def output_channels(n: int) -> tuple[str, ...]:
    """The output channels of n joints: ao1, ..., aon."""
    return tuple(f"ao{j}" for j in range(1, n + 1))


INPUT_CHANNELS = input_channels(2)
OUTPUT_CHANNELS = output_channels(2)
#: Longest step [s] the analogue anti-aliasing filter is simulated with.
AA_MAX_STEP = 1e-3
#: samples of noise drawn from the generator at a time (see SimulatedDaq._noise_row)
_NOISE_ROWS = 256


class SimulatedDaq:
    """Analogue in/out channels of the simulated arm (see module docstring), one set per
    joint of ``plant``; ``params`` must have as many per-joint values."""

    def __init__(self, plant, params: Params, seed: int = 0, noise: bool = True,
                 ripple: bool | None = None, quantise: bool = True,
                 aa_filter: bool | None = None):
        self.plant = plant
        self.params = params
        self.noise = bool(noise)
        self.ripple = self.noise if ripple is None else bool(ripple)
        self.quantise = bool(quantise)
        self.aa_filter = params.daq.aa_filter if aa_filter is None else bool(aa_filter)
        n = self.n_joints = int(getattr(plant, "n_joints", 2))
        if params.n_joints != n:
            raise ValueError(f"the parameters have {params.n_joints} values per joint, the arm "
                             f"{n} joints: give the arm's own parameter file")
        self.input_channels = input_channels(n)
        self.output_channels = output_channels(n)
        d, s = params.daq, params.sensors
        r = d.adc_range
        self.adc = Converter([r[j] for j in range(n) for _ in (0, 1)] + list(r), d.adc_bits)
        self.monitor_adc = Converter(list(r), d.adc_bits)  # vmon1..vmonn on their boards
        self.dac = Converter([d.dac_range] * n, d.dac_bits)
        self._rng = np.random.default_rng(seed)
        self._sigma = np.array([x for j in range(n) for x in (s.pot_noise[j], s.tach_noise[j])]
                               + [0.0] * n)
        self._phase = self._rng.uniform(0.0, 2.0 * math.pi, n)
        self._noise_block, self._noise_next = [], 0
        self._divider = np.asarray(s.vmon_divider, float)
        self._divider_floats = self._divider.tolist()
        self._per_joint = (s.pot_gain, s.tach_gain, s.tach_ripple, s.tach_segments)
        self._gain = np.broadcast_to(np.asarray(params.amplifier.gain, float), (n,)).copy()
        self._filtered_channels = slice(0, 2 * n)  # pot and tach channels (appendix C)
        self._hold(np.zeros(n))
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
                self._filtered = self._analogue(ideal=True)[self._filtered_channels]
            volts = np.concatenate([self._filtered, self._monitor()])
            return self.adc.quantise(volts) if self.quantise else volts
        volts = self._analogue_floats()
        return np.array(self.adc.quantise_floats(volts) if self.quantise else volts)

    def read_monitor(self) -> np.ndarray:
        """Convert the monitor channels (vmon1, vmon2, ...) once more, now [V]: the armature
        voltages under the outputs last written (no noise source is drawn from)."""
        self._check_open()
        applied = self.plant.applied_voltage_for(self._demand).tolist()
        volts = [u * d for u, d in zip(applied, self._divider_floats)]
        return np.array(self.monitor_adc.quantise_floats(volts) if self.quantise else volts)

    def write_outputs(self, volts) -> None:
        """Set the DAC outputs [V] (``ao1, ao2, ...``); beyond ±dac_range they saturate."""
        self._check_open()
        ao = np.asarray(volts, float)
        n = self.n_joints
        if ao.shape != (n,) or not all(math.isfinite(x) for x in ao.tolist()):
            count = "two" if n == 2 else str(n)
            raise ValueError(f"write_outputs needs {count} finite volts for {self.output_channels}, "
                             f"got {volts!r}")
        self._hold(np.array(self.dac.quantise_floats(ao.tolist())) if self.quantise else np.clip(
            ao, -self.params.daq.dac_range, self.params.daq.dac_range))

    def advance(self, dt: float) -> None:
        """Let dt [s] pass: the arm moves under the last outputs (zero-order hold)."""
        self._check_open()
        demand = self._demand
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
            sample = self._analogue()[self._filtered_channels]
            if self._filter is None:
                # start in steady state on the signal's mean (no ripple, no noise)
                start = self._filtered if self._filtered is not None else \
                    self._analogue(ideal=True)[self._filtered_channels]
                self._filter = AntiAliasFilter(self.params, h, start)
            self._filtered = self._filter(sample)

    def close(self) -> None:
        """Release the boards: outputs go to 0 V; further calls raise."""
        self._hold(np.zeros(self.n_joints))
        self._closed = True

    @property
    def outputs(self) -> np.ndarray:
        """The DAC voltages now applied [V]."""
        return self._ao.copy()

    # ---------------------------------------------------------------- signals
    def _monitor(self) -> np.ndarray:
        return self.plant.applied_voltage * self._divider

    def _hold(self, ao: np.ndarray) -> None:
        """Hold DAC volts ``ao`` [V] and the amplifiers' demanded motor volts for them [V]."""
        self._ao = ao
        gain = self.params.amplifier.gain
        if isinstance(gain, float):
            self._demand = tuple(gain * a for a in ao.tolist())
        else:
            self._demand = tuple(g * a for g, a in zip(self._gain.tolist(), ao.tolist()))

    def _analogue(self, ideal: bool = False) -> np.ndarray:
        """Sensor voltages now, before the converter [V]; ``ideal``: no ripple or noise."""
        return np.array(self._signals(self.plant.applied_voltage, ideal))

    def _analogue_floats(self) -> list:
        """:meth:`_analogue` (not ideal) as a list of floats, with the same operations."""
        return self._signals(self.plant.applied_voltage.tolist(), False)

    def _signals(self, ua, ideal: bool) -> list:
        """pot and tach volts per joint, then the monitors' (see :attr:`input_channels`), for
        the applied armature volts ``ua``."""
        n = self.n_joints
        state = self.plant.state
        pot_gain, tach_gain, ripple, segments = self._per_joint
        phase, divider = self._phase, self._divider_floats
        with_ripple = self.ripple and not ideal
        volts = []
        for j in range(n):
            q = state[j]
            v = state[n + j]
            t = tach_gain[j] * v
            if with_ripple:
                t += tach_ripple(v, q, tach_gain[j], ripple[j], segments[j], phase[j])
            volts.append(q / pot_gain[j])
            volts.append(t)
        for j in range(n):
            volts.append(ua[j] * divider[j])
        if self.noise and not ideal:
            volts = [v + e for v, e in zip(volts, self._noise_row())]
        return volts

    def _noise_row(self) -> list:
        """The next sample's noise volts per input channel: the generator's normals drawn
        _NOISE_ROWS samples at a time (the same numbers, in the same order, as one draw per
        sample: the per-call cost of numpy is what this saves)."""
        if self._noise_next == len(self._noise_block):
            normals = self._rng.standard_normal((_NOISE_ROWS, len(self._sigma)))
            self._noise_block = (normals * self._sigma).tolist()
            self._noise_next = 0
        row = self._noise_block[self._noise_next]
        self._noise_next += 1
        return row

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the simulated DAQ is closed")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
