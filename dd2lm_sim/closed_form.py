"""Closed-form rigid-body dynamics of the arm in plain scalar Python.

The same body as :mod:`dd2lm_sim.rigid_body` (uniform rods, the second motor a
point mass at the end of link 1, optional rotor inertias, horizontal plane):

    M11 = α + β + 2·h·cos q2,  M12 = β + h·cos q2,  M22 = β,
    c1 = −h·sin q2·(2·q̇1·q̇2 + q̇2²),  c2 = h·sin q2·q̇1²,

with α = m1·l1²/3 + (mm + m2)·l1² (+ jr1), β = m2·l2²/3 (+ jr2) [kg·m²] and
h = m2·l1·l2/2 [kg·m²]. :meth:`ClosedFormArm.mass_bias` is the simulator's
hot path (no numpy); ``inverse``/``forward`` make it a backend like Pinocchio.
"""
from __future__ import annotations

from math import cos, sin

import numpy as np

from .params import Params


class ClosedFormArm:
    """Rigid-body backend from the hand derivation above (no friction, no motors)."""

    def __init__(self, params: Params):
        a = params.arm
        jr1, jr2 = (a.jr1, a.jr2) if a.rotor_inertia else (0.0, 0.0)
        self.alpha = a.m1 * a.l1 ** 2 / 3.0 + (a.mm + a.m2) * a.l1 ** 2 + jr1
        self.beta = a.m2 * a.l2 ** 2 / 3.0 + jr2
        self.h = a.m2 * a.l1 * a.l2 / 2.0
        alpha, beta, h = self.alpha, self.beta, self.h

        def mass_bias(q1: float, q2: float, v1: float, v2: float):
            """(M11, M12, M22, c1, c2) at (q, q̇) as floats [kg·m², N·m]."""
            hc = h * cos(q2)
            hs = h * sin(q2)
            return (alpha + beta + 2.0 * hc, beta + hc, beta,
                    -hs * (2.0 * v1 * v2 + v2 * v2), hs * v1 * v1)

        self.mass_bias = mass_bias

    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia matrix M(q) [kg·m²]."""
        m11, m12, m22, _, _ = self.mass_bias(q[0], q[1], 0.0, 0.0)
        return np.array([[m11, m12], [m12, m22]])

    def bias(self, q, v) -> np.ndarray:
        """Coriolis and centrifugal torques c(q, q̇) [N·m]."""
        return np.array(self.mass_bias(q[0], q[1], v[0], v[1])[3:])

    def inverse(self, q, v, a) -> np.ndarray:
        """Joint torques for accelerations a [N·m]."""
        m11, m12, m22, c1, c2 = self.mass_bias(q[0], q[1], v[0], v[1])
        return np.array([m11 * a[0] + m12 * a[1] + c1, m12 * a[0] + m22 * a[1] + c2])

    def forward(self, q, v, tau) -> np.ndarray:
        """Joint accelerations for torques tau [rad/s²]."""
        m11, m12, m22, c1, c2 = self.mass_bias(q[0], q[1], v[0], v[1])
        t1, t2 = tau[0] - c1, tau[1] - c2
        det = m11 * m22 - m12 * m12
        return np.array([(m22 * t1 - m12 * t2) / det, (m11 * t2 - m12 * t1) / det])

    def kinetic_energy(self, q, v) -> float:
        """Kinetic energy ½·q̇ᵀ·M(q)·q̇ [J]."""
        m11, m12, m22, _, _ = self.mass_bias(q[0], q[1], 0.0, 0.0)
        return 0.5 * (m11 * v[0] ** 2 + 2.0 * m12 * v[0] * v[1] + m22 * v[1] ** 2)


def scalar_mass_bias(backend):
    """A ``mass_bias(q1, q2, v1, v2) -> (M11, M12, M22, c1, c2)`` for any backend.

    Uses the backend's own scalar ``mass_bias`` if it has one, else
    ``mass_matrix``/``bias``, else three ``inverse`` calls (M·e_j with q̇ = 0,
    and c with q̈ = 0; valid because the arm moves in a horizontal plane).
    """
    own = getattr(backend, "mass_bias", None)
    if callable(own):
        return own
    from .rigid_body import PinocchioArm
    if isinstance(backend, PinocchioArm):
        return _pinocchio_mass_bias(backend)
    if hasattr(backend, "mass_matrix") and hasattr(backend, "bias"):
        def via_matrices(q1, q2, v1, v2):
            q = np.array([q1, q2])
            m = backend.mass_matrix(q)
            c = backend.bias(q, np.array([v1, v2]))
            return (float(m[0, 0]), float(m[0, 1]), float(m[1, 1]), float(c[0]), float(c[1]))
        return via_matrices
    zero, e1, e2 = np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, 1.0])

    def via_inverse(q1, q2, v1, v2):
        q = np.array([q1, q2])
        col1 = backend.inverse(q, zero, e1)
        col2 = backend.inverse(q, zero, e2)
        c = backend.inverse(q, np.array([v1, v2]), zero)
        return (float(col1[0]), float(col2[0]), float(col2[1]), float(c[0]), float(c[1]))
    return via_inverse


def _pinocchio_mass_bias(arm):
    """CRBA (upper triangle) and the nonlinear effects straight from Pinocchio."""
    import pinocchio as pin
    model, data = arm.model, arm.data
    q, v = np.zeros(2), np.zeros(2)

    def via_pinocchio(q1, q2, v1, v2):
        q[0], q[1], v[0], v[1] = q1, q2, v1, v2
        m = pin.crba(model, data, q)
        c = pin.nonLinearEffects(model, data, q, v)
        return (float(m[0, 0]), float(m[0, 1]), float(m[1, 1]), float(c[0]), float(c[1]))
    return via_pinocchio
