"""DAQ volts ↔ SI units for the arm's instruments (table 3.1, §3.5.1).

Inputs in the board's channel order (``dd2lm_sim.daq.input_channels(n)``:
pot1, tach1, ..., potn, tachn, vmon1, ..., vmonn; the DD2lm's n = 2): angle
q = pot_gain·v [rad], velocity q̇ = v/tach_gain [rad/s], motor voltage =
v/vmon_divider [V], each with its joint's parameters. Outputs: the DAC volts
that make the amplifier apply motor volts u, ao = u/amplifier.gain. The same
object serves the simulated and the real arm.
"""
from __future__ import annotations

import numpy as np

import re

from dd2lm_sim.daq import input_channels
from dd2lm_sim.params import Params
from dd2lm_sim.signals import JointState


class Calibration:
    """Linear calibration of the arm's channels from the parameters (one set per joint:
    ``params.n_joints``); ``channels``: the DAQ's input order (default
    :func:`~dd2lm_sim.daq.input_channels`)."""

    def __init__(self, params: Params, channels=None):
        n = self.n_joints = params.n_joints
        wanted = input_channels(n)
        channels = wanted if channels is None else channels
        missing = [c for c in wanted if c not in channels]
        if missing:
            raise ValueError(f"input channels {tuple(channels)} lack {', '.join(missing)}")
        self.channels = tuple(channels)
        self._index = {c: self.channels.index(c) for c in wanted}
        self._picks: dict[tuple[str, ...], list[int]] = {}
        self._names = {kind: tuple(f"{kind}{j}" for j in range(1, n + 1)) for kind in ("pot", "tach", "vmon")}
        s = params.sensors
        self.pot_gain = np.asarray(s.pot_gain, float)
        self.tach_gain = np.asarray(s.tach_gain, float)
        self.vmon_divider = np.asarray(s.vmon_divider, float)
        # the same gains as floats: the per-sample conversions run in plain Python
        self._pot_gain, self._tach_gain, self._vmon_divider = (
            self.pot_gain.tolist(), self.tach_gain.tolist(), self.vmon_divider.tolist())
        self.gain = params.amplifier.gain

    def _values(self, ai) -> list[float]:
        """The input volts ``ai`` as floats, one per channel (a ValueError for another count)."""
        ai = np.asarray(ai, float)
        if ai.shape != (len(self.channels),):
            raise ValueError(f"expected {len(self.channels)} input volts for "
                             f"{self.channels}, got shape {ai.shape}")
        return ai.tolist()

    def _indices(self, names: tuple[str, ...]) -> list[int]:
        if names not in self._picks:
            self._picks[names] = [self._index[n] for n in names]
        return self._picks[names]

    def to_joint_state(self, ai) -> JointState:
        """Joint angles [rad] and velocities [rad/s] from the input volts."""
        values = self._values(ai)
        pot, tach = self._indices(self._names["pot"]), self._indices(self._names["tach"])
        return JointState(q=np.array([g * values[i] for g, i in zip(self._pot_gain, pot)]),
                          v=np.array([values[i] / g for g, i in zip(self._tach_gain, tach)]))

    def motor_voltage(self, ai) -> np.ndarray:
        """Applied armature voltages [V] from the monitor channels."""
        values = self._values(ai)
        vmon = self._indices(self._names["vmon"])
        return np.array([values[i] / d for d, i in zip(self._vmon_divider, vmon)])

    def monitor_to_motor(self, vmon) -> np.ndarray:
        """Applied armature voltages [V] from the monitor volts (vmon1, vmon2, ...)."""
        return np.asarray(vmon, float) / self.vmon_divider

    def to_inputs(self, q, v, motor_voltage=None) -> np.ndarray:
        """The ideal input volts for a state (the inverse of the above; motor volts default 0)."""
        ai = np.empty(len(self.channels))
        motor_voltage = np.zeros(self.n_joints) if motor_voltage is None else motor_voltage
        values = dict(zip(self._names["pot"], np.asarray(q, float) / self.pot_gain))
        values.update(zip(self._names["tach"], np.asarray(v, float) * self.tach_gain))
        values.update(zip(self._names["vmon"],
                          np.asarray(motor_voltage, float) * self.vmon_divider))
        for name, k in self._index.items():
            ai[k] = values[name]
        return ai

    def motor_to_dac(self, u) -> np.ndarray:
        """DAC volts (ao1, ao2, ...) for demanded motor volts u [V]."""
        return np.asarray(u, float) / self.gain

    def dac_to_motor(self, ao) -> np.ndarray:
        """Demanded motor volts [V] for DAC volts ao."""
        return np.asarray(ao, float) * self.gain


def channel_link(name: str) -> int:
    """The link (from 0) whose instruments the input channel ``name`` (``tach3``) carries."""
    hit = re.fullmatch(r"(?:pot|tach|vmon)([1-9][0-9]*)", name)
    if hit is None:
        raise ValueError(f"input channel '{name}' is not potJ, tachJ or vmonJ")
    return int(hit.group(1)) - 1


def input_ranges(params: Params, channels=None) -> tuple[float, ...]:
    """The ADC input range ±[V] of each channel: link j's ±``daq.adc_range`` of joint j (the
    DD2lm: link 1's 10 V, link 2's 2.5 V: its tachometer gives a quarter of the volts, table
    3.1); ``channels`` default :func:`~dd2lm_sim.daq.input_channels`."""
    channels = input_channels(params.n_joints) if channels is None else channels
    return tuple(params.daq.adc_range[channel_link(c)] for c in channels)


def check_daq(params: Params, daq) -> Calibration:
    """The calibration of ``daq``'s input channels; raises ValueError when the DAQ lacks a
    channel, has not one output per joint, or reports input ranges (``daq.input_ranges`` ±[V]) other
    than the arm's (:func:`input_ranges`), whose volts the calibration assumes."""
    calibration = Calibration(params, channels=tuple(daq.input_channels))
    n = params.n_joints
    if len(daq.output_channels) != n:
        outputs = ", ".join(f"ao{j}" for j in range(1, n + 1))
        raise ValueError(f"DAQ output channels {tuple(daq.output_channels)}: expected {n} ({outputs})")
    reported = getattr(daq, "input_ranges", None)
    if reported is not None:
        for name, have, want in zip(daq.input_channels, reported, input_ranges(params, daq.input_channels)):
            if abs(have - want) > 1e-6 * want:
                link = channel_link(name) + 1
                raise ValueError(f"DAQ input {name}: range ±{have:g} V, the calibration expects "
                                 f"±{want:g} V (daq.adc_range_{link})")
    return calibration
