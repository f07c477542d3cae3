"""Hand derivations of the DD2lm dynamics, independent of Pinocchio and of the bond graph.

``mass_matrix``/``coriolis`` follow Lagrange for two uniform rods and a point
motor mass; ``thesis_inverse`` transcribes eq 6.34-6.35 literally (x1, x2
relative angles, x3, x4 velocities, u1, u2 accelerations).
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
