"""EM100B servo amplifier in constant-voltage-gain mode: voltage and current limits.

Voltage: the output follows the demand within ±v_max (appendix A: ±24 V).

Current (§5.4.2, appendix A): 10 A peak "only for short periods", 2 A
continuous; sustained saturation "depletes the capacitor reserves" and the
amplifier "reverts to its continual current rating of 2 Amps". Modelled as a
charge reserve Q [A·s] of capacity (i_peak − i_cont)·t_peak, so a full
reserve delivers the peak current for exactly t_peak:

    dQ/dt = i_cont − |i|          (clamped to 0 ≤ Q ≤ capacity)

While the reserve is *ready* the limit is i_peak; when it runs empty the
amplifier falls back to i_cont and stays there until the reserve has
recharged completely (hysteresis, so the limit cannot chatter between 10 A
and 2 A on alternate steps). Drawing exactly i_cont neither drains nor
recharges it, so a sustained stall stays at 2 A as the thesis observed.

The current limit acts as a voltage band: the output voltage is held within
k2·ω ± ra·i_lim, so the steady armature current (u − k2·ω)/ra never exceeds
i_lim; with armature inductance the same band makes di/dt ≤ 0 at the limit.
"""
from __future__ import annotations

import math

from dd2lm_sim.params import Params


def amplifier_output(demand: float, back_emf: float, ra: float, i_lim: float,
                     v_max: float) -> float:
    """Armature voltage [V] the amplifier applies for a demanded voltage [V].

    ``back_emf`` = k2·ω [V], ``ra`` [Ω], ``i_lim`` the present current limit [A].
    """
    lo = back_emf - ra * i_lim
    hi = back_emf + ra * i_lim
    if lo < -v_max:
        lo = -v_max
    if hi > v_max:
        hi = v_max
    if demand < lo:
        return lo
    if demand > hi:
        return hi
    return demand


def joint_value(value, joint: int) -> float:
    """An amplifier parameter for ``joint`` (from 0): one number for every joint, or a list."""
    return float(value) if isinstance(value, (int, float)) else float(value[joint])


class CurrentReserve:
    """The capacitor reserve of one amplifier channel, that of ``joint`` (from 0; see module
    docstring)."""

    def __init__(self, params: Params, joint: int = 0):
        amp = params.amplifier
        i_peak, i_cont = joint_value(amp.i_peak, joint), joint_value(amp.i_cont, joint)
        self.i_peak = max(i_peak, i_cont)
        self.i_cont = i_cont
        self.capacity = (self.i_peak - self.i_cont) * joint_value(amp.t_peak, joint)
        self.reset()

    def reset(self) -> None:
        """Full reserve, peak current available."""
        self.charge = self.capacity
        self.ready = self.capacity > 0.0

    @property
    def limit(self) -> float:
        """Present current limit [A]."""
        return self.i_peak if self.ready else self.i_cont

    def settle(self, charge: float) -> bool:
        """Accept an integrated charge [A·s]; return True if the limit changed."""
        if charge <= 0.0:
            charge = 0.0
        elif charge >= self.capacity:
            charge = self.capacity
        self.charge = charge
        if self.ready and charge <= 0.0:
            self.ready = False
            return True
        if not self.ready and self.capacity > 0.0 and charge >= self.capacity:
            self.ready = True
            return True
        return False


class NoCurrentLimit:
    """A channel without a current limit, in the place of a :class:`CurrentReserve`
    (the plant driven by armature voltages directly)."""

    limit = math.inf
    ready = True
    capacity = 0.0
    charge = 0.0

    def reset(self) -> None:
        """Nothing to restore."""

    def settle(self, charge: float) -> bool:
        """Ignore the integrated charge: the limit never changes."""
        return False
