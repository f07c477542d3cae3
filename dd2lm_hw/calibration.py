"""DAQ volts ↔ SI units for the arm's instruments (table 3.1, §3.5.1).

Inputs in the board's channel order (``dd2lm_sim.daq.INPUT_CHANNELS``:
pot1, tach1, pot2, tach2, vmon1, vmon2): angle q = pot_gain·v [rad],
velocity q̇ = v/tach_gain [rad/s], motor voltage = v/vmon_divider [V].
Outputs: the DAC volts that make the amplifier apply motor volts u, ao =
u/amplifier.gain. The same object serves the simulated and the real arm.
"""
from __future__ import annotations

import numpy as np

from dd2lm_sim.daq import INPUT_CHANNELS
from dd2lm_sim.params import Params
from dd2lm_sim.signals import JointState


class Calibration:
    """Linear calibration of the DD2lm's channels from the parameters."""

    def __init__(self, params: Params, channels=INPUT_CHANNELS):
        missing = [c for c in INPUT_CHANNELS if c not in channels]
        if missing:
            raise ValueError(f"input channels {tuple(channels)} lack {', '.join(missing)}")
        self.channels = tuple(channels)
        self._index = {c: self.channels.index(c) for c in INPUT_CHANNELS}
        self._picks: dict[tuple[str, str], list[int]] = {}
        s = params.sensors
        self.pot_gain = np.asarray(s.pot_gain, float)
        self.tach_gain = np.asarray(s.tach_gain, float)
        self.vmon_divider = np.asarray(s.vmon_divider, float)
        self.gain = params.amplifier.gain

    def _pick(self, ai, names: tuple[str, str]) -> np.ndarray:
        ai = np.asarray(ai, float)
        if ai.shape != (len(self.channels),):
            raise ValueError(f"expected {len(self.channels)} input volts for "
                             f"{self.channels}, got shape {ai.shape}")
        return ai[self._indices(names)]

    def _indices(self, names: tuple[str, str]) -> list[int]:
        if names not in self._picks:
            self._picks[names] = [self._index[n] for n in names]
        return self._picks[names]

    def to_joint_state(self, ai) -> JointState:
        """Joint angles [rad] and velocities [rad/s] from the input volts."""
        return JointState(q=self.pot_gain * self._pick(ai, ("pot1", "pot2")),
                          v=self._pick(ai, ("tach1", "tach2")) / self.tach_gain)

    def motor_voltage(self, ai) -> np.ndarray:
        """Applied armature voltages [V] from the monitor channels."""
        return self._pick(ai, ("vmon1", "vmon2")) / self.vmon_divider

    def monitor_to_motor(self, vmon) -> np.ndarray:
        """Applied armature voltages [V] from the two monitor volts (vmon1, vmon2)."""
        return np.asarray(vmon, float) / self.vmon_divider

    def to_inputs(self, q, v, motor_voltage=(0.0, 0.0)) -> np.ndarray:
        """The ideal input volts for a state (the inverse of the above)."""
        ai = np.empty(len(self.channels))
        values = dict(zip(("pot1", "pot2"), np.asarray(q, float) / self.pot_gain))
        values.update(zip(("tach1", "tach2"), np.asarray(v, float) * self.tach_gain))
        values.update(zip(("vmon1", "vmon2"),
                          np.asarray(motor_voltage, float) * self.vmon_divider))
        for name, k in self._index.items():
            ai[k] = values[name]
        return ai

    def motor_to_dac(self, u) -> np.ndarray:
        """DAC volts (ao1, ao2) for demanded motor volts u [V]."""
        return np.asarray(u, float) / self.gain

    def dac_to_motor(self, ao) -> np.ndarray:
        """Demanded motor volts [V] for DAC volts ao."""
        return np.asarray(ao, float) * self.gain


#: The link (0, 1) whose instruments each input channel carries.
CHANNEL_LINK = {"pot1": 0, "tach1": 0, "vmon1": 0, "pot2": 1, "tach2": 1, "vmon2": 1}


def input_ranges(params: Params, channels=INPUT_CHANNELS) -> tuple[float, ...]:
    """The ADC input range ±[V] of each channel: link 1's ±``daq.adc_range_1`` (10 V), link 2's
    ±``daq.adc_range_2`` (2.5 V: its tachometer gives a quarter of the volts, table 3.1)."""
    return tuple(params.daq.adc_range[CHANNEL_LINK[c]] for c in channels)


def check_daq(params: Params, daq) -> Calibration:
    """The calibration of ``daq``'s input channels; raises ValueError when the DAQ lacks a
    channel, has not two outputs, or reports input ranges (``daq.input_ranges`` ±[V]) other
    than the arm's (:func:`input_ranges`), whose volts the calibration assumes."""
    calibration = Calibration(params, channels=tuple(daq.input_channels))
    if len(daq.output_channels) != 2:
        raise ValueError(f"DAQ output channels {tuple(daq.output_channels)}: expected 2 (ao1, ao2)")
    reported = getattr(daq, "input_ranges", None)
    if reported is not None:
        for name, have, want in zip(daq.input_channels, reported, input_ranges(params, daq.input_channels)):
            if abs(have - want) > 1e-6 * want:
                link = CHANNEL_LINK[name] + 1
                raise ValueError(f"DAQ input {name}: range ±{have:g} V, the calibration expects "
                                 f"±{want:g} V (daq.adc_range_{link})")
    return calibration
