"""Coulomb friction with a smooth zero crossing, for the models a controller or observer runs.

The simulated arm's stiction law (eq 4.3, :mod:`dd2lm_sim.friction`) switches
between −f2 and f1 at ω = 0; a model that is integrated (the observer) or fed
forward (the controllers) needs a continuous law. With s = tanh(ω/width):

    τc(ω) = f1·max(s, 0) − f2·max(−s, 0)                [N·m]

τc → f1 for ω ≫ width, → −f2 for ω ≪ −width, 0 at rest. ``SmoothCoulomb``
also gives the viscous slope B of the stiction law and b of the linear law,
so a model written with b·ω (the bond-graph file's R:b) becomes
B·ω + τc(ω) by adding ``extra(ω) = (B − b)·ω + τc(ω)``. Both act on the
joint's relative velocity and enter where the motor's torque does, so a
torque τ is the armature voltage ra/k2·τ (eq 6.36; no inductance).
"""
from __future__ import annotations

import math

import numpy as np

from dd2lm_sim.params import Params


def check_width(width: float) -> float:
    """``width`` [rad/s] if finite and > 0, else a ValueError naming it."""
    if not (isinstance(width, (int, float)) and math.isfinite(width) and width > 0):
        raise ValueError(f"friction width = {width!r} is out of range: must be a number > 0 rad/s "
                         "(the zero crossing of the smooth Coulomb law)")
    return float(width)


class SmoothCoulomb:
    """The smooth Coulomb law of every joint from ``params.friction`` (f1, f2, B, b) and ``width`` [rad/s]."""

    def __init__(self, params: Params, width: float):
        f = params.friction
        self.width = check_width(width)
        self.f1, self.f2 = tuple(f.f1), tuple(f.f2)
        self.slope_change = tuple(B - b for B, b in zip(f.B, f.b))   # B − b [N·m·s/rad]
        m = params.motor
        self.volts_per_torque = tuple(ra / k2 for ra, k2 in zip(m.ra, m.k2))  # ra/k2 [V/(N·m)]

    def coulomb(self, j: int, omega: float) -> float:
        """τc of joint ``j`` (from 0) at relative velocity ``omega`` [rad/s] -> [N·m]."""
        s = math.tanh(omega / self.width)
        return self.f1[j] * s if s >= 0.0 else self.f2[j] * s

    def extra(self, j: int, omega: float) -> float:
        """(B − b)·ω + τc(ω) of joint ``j`` [N·m]: what a viscous (b) model lacks."""
        return self.slope_change[j] * omega + self.coulomb(j, omega)

    def extra_array(self, j: int, omega: np.ndarray) -> np.ndarray:
        """:meth:`extra` of joint ``j`` over an array of velocities [rad/s] -> [N·m]."""
        s = np.tanh(omega / self.width)
        return self.slope_change[j] * omega + np.where(s >= 0.0, self.f1[j] * s, self.f2[j] * s)

    def describe(self) -> dict:
        return {"width": self.width, "f1": list(self.f1), "f2": list(self.f2)}
