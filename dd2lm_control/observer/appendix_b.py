"""The DD2lm observer form as printed in appendix B (eq B.18-B.28), by hand.

States x = (h1, h2, θ1, θ2): h1 = I1·ω1 and h2 = I2·ωa2 are the angular
momenta of the links about their centres of mass (I = m·l²/12, ωa2 the
absolute velocity of link 2) [N·m·s]; θ1, θ2 the joint angles [rad], θ2
relative to link 1. Inputs u = (v1, v2) armature volts [V]; observer
inputs l = (l1, l2, l3, l4) add to the four state equations (§5.2.1).

The constrained-state form is E(x)·ẋ = χ̇(x, u) + l: χ̇ is linear in x and u
(B.18-B.21, motors by eq 6.36 and linear viscous friction) and E(x) carries
the inertia coupling and the velocity-product terms (B.28). This is an
independent formulation of the same API as the generated bond-graph form
(:class:`dd2lm_control.observer.form.ObserverForm`): the tests' cross-check of that
form (E, rhs, outputs, the gain T and whole observer runs agree), selectable
as ``form="appendix-b"`` / ``--form appendix-b``, and never a default: the
observer, the experiments, the CLI and the nodes run the generated form.
"""
from __future__ import annotations

import math

import numpy as np

#: Outputs of eq B.22-B.27: joint (relative) velocities w1, w2, absolute
#: velocities wa1, wa2 [rad/s] and joint angles th1, th2 [rad].
OUTPUT_NAMES = ("w1", "w2", "wa1", "wa2", "th1", "th2")
STATE_NAMES = ("h1", "h2", "th1", "th2")


class AppendixBObserverForm:
    """Appendix B's observer equations for the arm's parameters; see module doc."""

    state_names = STATE_NAMES
    output_names = OUTPUT_NAMES

    def __init__(self, params, friction: str = "viscous"):
        if friction not in ("none", "viscous"):
            raise ValueError(f"observer friction = {friction!r}: the appendix-b observer form holds "
                             "none or viscous")
        if params.arm.rotor_inertia or params.motor.inductance:
            raise ValueError("arm.rotor_inertia and motor.inductance must be false: appendix B's "
                             "observer neglects rotor inertia and armature inductance")
        a, m = params.arm, params.motor
        self.l1, self.l2, self.m1, self.m2, self.mm = a.l1, a.l2, a.m1, a.m2, a.mm
        self.I1, self.I2 = a.m1 * a.l1 ** 2 / 12.0, a.m2 * a.l2 ** 2 / 12.0
        b1, b2 = params.friction.b if friction == "viscous" else (0.0, 0.0)
        # motor + viscous damping and input gains on each joint (eq 6.36): τ = g·v − d·θ̇
        self.g = (m.k2_1 / m.ra_1, m.k2_2 / m.ra_2)
        self.d = (m.k2_1 ** 2 / m.ra_1 + b1, m.k2_2 ** 2 / m.ra_2 + b2)

    def _velocities(self, x):
        w1 = x[0] / self.I1
        wa2 = x[1] / self.I2
        return w1, wa2 - w1, wa2

    def E(self, x) -> np.ndarray:
        """E(x) of eq B.28 (4×4)."""
        l1, l2, m1, m2 = self.l1, self.l2, self.m1, self.m2
        c, s = math.cos(x[3]), math.sin(x[3])
        e = np.eye(4)
        e[0, 0] = 4.0 * (3.0 * m2 + m1 + 3.0 * self.mm) / m1
        e[0, 1] = 6.0 * c * l1 / l2
        e[0, 2] = e[0, 3] = -6.0 * s * l1 * x[1] / l2
        e[1, 0] = 6.0 * c * l2 * m2 / (l1 * m1)
        e[1, 1] = 4.0
        e[1, 2] = 6.0 * s * l2 * m2 * x[0] / (l1 * m1)
        return e

    def rhs(self, x, u, l) -> np.ndarray:
        """χ̇(x, u) + l of eq B.18-B.21."""
        w1, w2, wa2 = self._velocities(x)
        tau1 = self.g[0] * u[0] - self.d[0] * w1
        tau2 = self.g[1] * u[1] - self.d[1] * w2
        return np.array((tau1 - tau2 + l[0], tau2 + l[1], w1 + l[2], w2 + l[3]))

    def xdot(self, x, u, l) -> np.ndarray:
        """ẋ solving E(x)·ẋ = χ̇ + l by its structure, in scalar arithmetic.

        Rows 3-4 of E are the identity, so ẋ3, ẋ4 are χ̇3 + l3, χ̇4 + l4 and
        ẋ1, ẋ2 solve the 2×2 inertia block with the velocity-product terms
        moved to the right.
        """
        h1, h2, _, th2 = x.tolist() if isinstance(x, np.ndarray) else x
        (u1, u2), (o1, o2, o3, o4) = _floats(u), _floats(l)
        l1, l2, m1, m2 = self.l1, self.l2, self.m1, self.m2
        w1 = h1 / self.I1
        w2 = h2 / self.I2 - w1
        tau1 = self.g[0] * u1 - self.d[0] * w1
        tau2 = self.g[1] * u2 - self.d[1] * w2
        r3, r4 = w1 + o3, w2 + o4
        c, s = math.cos(th2), math.sin(th2)
        e11 = 4.0 * (3.0 * m2 + m1 + 3.0 * self.mm) / m1
        e12 = 6.0 * c * l1 / l2
        e21 = 6.0 * c * l2 * m2 / (l1 * m1)
        b1 = tau1 - tau2 + o1 + 6.0 * s * l1 * h2 / l2 * (r3 + r4)
        b2 = tau2 + o2 - 6.0 * s * l2 * m2 * h1 / (l1 * m1) * r3
        det = e11 * 4.0 - e12 * e21
        return np.array(((4.0 * b1 - e12 * b2) / det, (e11 * b2 - e21 * b1) / det, r3, r4))

    def outputs(self, x, u) -> np.ndarray:
        """(w1, w2, wa1, wa2, th1, th2) of eq B.22-B.27."""
        w1, w2, wa2 = self._velocities(x)
        return np.array((w1, w2, w1, wa2, x[2], x[3]))

    def linearize(self, x0, u0) -> dict[str, np.ndarray]:
        """A, B, C, D at (x0, u0) and E(x0) (eq 5.16-5.20); χ̇ and y are linear here."""
        I1, I2 = self.I1, self.I2
        (g1, g2), (d1, d2) = self.g, self.d
        A = np.zeros((4, 4))
        A[0, 0] = -(d1 + d2) / I1
        A[0, 1] = d2 / I2
        A[1, 0] = d2 / I1
        A[1, 1] = -d2 / I2
        A[2, 0] = 1.0 / I1
        A[3, 0], A[3, 1] = -1.0 / I1, 1.0 / I2
        B = np.array([[g1, -g2], [0.0, g2], [0.0, 0.0], [0.0, 0.0]])
        C = np.zeros((6, 4))
        C[0, 0] = C[2, 0] = 1.0 / I1
        C[1, 0], C[1, 1] = -1.0 / I1, 1.0 / I2
        C[3, 1] = 1.0 / I2
        C[4, 2] = C[5, 3] = 1.0
        return {"A": A, "B": B, "C": C, "D": np.zeros((6, 2)), "E": self.E(np.asarray(x0, float))}

    def state_from_joint(self, q, v) -> np.ndarray:
        """x = (I1·θ̇1, I2·(θ̇1 + θ̇2), θ1, θ2)."""
        return np.array((self.I1 * v[0], self.I2 * (v[0] + v[1]), q[0], q[1]), dtype=float)

    def joint_from_state(self, x) -> tuple[np.ndarray, np.ndarray]:
        w1, w2, _ = self._velocities(x)
        return np.array((x[2], x[3])), np.array((w1, w2))


def _floats(values):
    """A short vector as Python floats (ndarray.tolist is the fast way out of numpy)."""
    return values.tolist() if isinstance(values, np.ndarray) else values
