"""Hand derivations of the DD2lm dynamics, independent of Pinocchio and of the bond graph.

``mass_matrix``/``coriolis`` follow Lagrange for two uniform rods and a point
motor mass; ``compact_mass_bias`` is the same in the lumped constants

    M11 = α + β + 2·h·cos q2,  M12 = β + h·cos q2,  M22 = β,
    c1 = −h·sin q2·(2·q̇1·q̇2 + q̇2²),  c2 = h·sin q2·q̇1²,

α = m1·l1²/3 + (mm + m2)·l1² (+ jr1), β = m2·l2²/3 (+ jr2), h = m2·l1·l2/2
[kg·m²]; ``thesis_inverse`` transcribes eq 6.34-6.35 literally (x1, x2
relative angles, x3, x4 velocities, u1, u2 accelerations). ``ClosedFormArm``
wraps them as a rigid-body backend. This is the tests' oracle: production
code takes its models from the bond graph (and Pinocchio as the cross-check).
"""
from math import cos, sin

import numpy as np


def mass_matrix(p, q):
    a = p.arm
    lc1, lc2 = a.l1 / 2, a.l2 / 2
    i1, i2 = a.m1 * a.l1 ** 2 / 12, a.m2 * a.l2 ** 2 / 12
    j1, j2 = (a.jr1, a.jr2) if a.rotor_inertia else (0.0, 0.0)
    c2 = cos(q[1])
    m22 = i2 + a.m2 * lc2 ** 2 + j2
    m12 = m22 + a.m2 * a.l1 * lc2 * c2
    m11 = (i1 + a.m1 * lc1 ** 2 + a.mm * a.l1 ** 2 + j1
           + i2 + j2 + a.m2 * (a.l1 ** 2 + lc2 ** 2 + 2 * a.l1 * lc2 * c2))
    return np.array([[m11, m12], [m12, m22]])


def compact_mass_bias(p, q1, q2, v1, v2):
    """(M11, M12, M22, c1, c2) from α, β, h (see module doc) [kg·m², N·m]."""
    a = p.arm
    jr1, jr2 = (a.jr1, a.jr2) if a.rotor_inertia else (0.0, 0.0)
    alpha = a.m1 * a.l1 ** 2 / 3.0 + (a.mm + a.m2) * a.l1 ** 2 + jr1
    beta = a.m2 * a.l2 ** 2 / 3.0 + jr2
    h = a.m2 * a.l1 * a.l2 / 2.0
    hc, hs = h * cos(q2), h * sin(q2)
    return (alpha + beta + 2.0 * hc, beta + hc, beta, -hs * (2.0 * v1 * v2 + v2 * v2), hs * v1 * v1)


def coriolis(p, q, v):
    h = p.arm.m2 * p.arm.l1 * p.arm.l2 / 2 * sin(q[1])
    return np.array([-h * (2 * v[0] * v[1] + v[1] ** 2), h * v[0] ** 2])


def thesis_inverse(p, q, v, acc):
    """Eq 6.34-6.35 as printed, viscous friction b included [N·m]."""
    a, f = p.arm, p.friction
    x1, x2, x3, x4 = q[0], q[1], v[0], v[1]
    u1, u2 = acc
    l1, l2, m1, m2, mm = a.l1, a.l2, a.m1, a.m2, a.mm
    y1 = (2 * ((m1 + 3 * m2 + 3 * mm) * l1 ** 2 + l2 ** 2 * m2) * u1
          - 3 * ((2 * x3 + x4) * cos(x1) * x4 - (2 * u1 + u2) * sin(x1)) * sin(x1 + x2) * l1 * l2 * m2
          + 3 * (2 * x3 + x4) * sin(x1) * cos(x1 + x2) * l1 * l2 * m2 * x4
          + 3 * (2 * u1 + u2) * cos(x1 + x2) * cos(x1) * l1 * l2 * m2
          + 2 * l2 ** 2 * m2 * u2 + 6 * f.b1 * x3) / 6
    y2 = (3 * (sin(x1) * u1 + cos(x1) * x3 ** 2) * sin(x1 + x2) * l1 * l2 * m2
          + 2 * (u1 + u2) * l2 ** 2 * m2 - 3 * sin(x1) * cos(x1 + x2) * l1 * l2 * m2 * x3 ** 2
          + 3 * cos(x1 + x2) * cos(x1) * l1 * l2 * m2 * u1 + 6 * f.b2 * x4) / 6
    return np.array([y1, y2])


class ClosedFormArm:
    """The hand derivation as a rigid-body backend (no friction, no motors), for the tests.

    The same body as :mod:`dd2lm_sim.rigid_body` and the bond graph (uniform
    rods, the second motor a point mass at the end of link 1, optional rotor
    inertias): M(q) of :func:`mass_matrix`, c(q, q̇) of :func:`coriolis`, in
    the shape of a :data:`dd2lm_sim.arm_model.BACKENDS` entry.
    """

    def __init__(self, params):
        self.params = params

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) [kg·m²]."""
        return mass_matrix(self.params, q)

    def bias(self, q, v) -> np.ndarray:
        """c(q, q̇) [N·m]."""
        return coriolis(self.params, q, v)

    def inverse(self, q, v, a) -> np.ndarray:
        """τ = M(q)·q̈ + c(q, q̇) [N·m]."""
        return mass_matrix(self.params, q) @ np.asarray(a, float) + coriolis(self.params, q, v)

    def forward(self, q, v, tau) -> np.ndarray:
        """q̈ = M(q)⁻¹·(τ − c(q, q̇)) [rad/s²]."""
        return np.linalg.solve(mass_matrix(self.params, q), np.asarray(tau, float) - coriolis(self.params, q, v))

    def kinetic_energy(self, q, v) -> float:
        """½·q̇ᵀ·M(q)·q̇ [J]."""
        v = np.asarray(v, float)
        return 0.5 * float(v @ mass_matrix(self.params, q) @ v)
