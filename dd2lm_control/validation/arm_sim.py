"""The arm model (rigid body + motors + friction) integrated for validation runs.

Fixed-step fourth-order Runge-Kutta on (q, q̇) under voltages held over each
step. With ``stiction`` friction (eq 4.3) a joint whose velocity reaches zero
sticks while the friction torque needed to hold it — from the coupled
dynamics with its acceleration zero — lies within [−f2, f1]; it breaks away
towards the side it is pushed when that torque leaves the band. A sliding
joint whose velocity would change sign within a step stops at zero and is
tested for sticking at the next step.
"""
from __future__ import annotations

import numpy as np

from dd2lm_sim.arm_model import ArmModel
from dd2lm_sim.motor import torque_from_voltage


class ArmSimulator:
    """Integrates :class:`~dd2lm_sim.arm_model.ArmModel`; ``max_step`` [s] bounds the RK4 step."""

    def __init__(self, model: ArmModel, max_step: float = 1e-3):
        if not max_step > 0:
            raise ValueError(f"max_step = {max_step!r} must be > 0 s")
        self.model = model
        self.max_step = float(max_step)
        f = model.params.friction
        self.sticks = model.friction == "stiction"
        self.slope = np.array(f.B if self.sticks else f.b if model.friction == "viscous" else (0.0, 0.0))
        self.f_pos, self.f_neg = np.array(f.f1), np.array(f.f2)

    def _mass_bias(self, q, v):
        rigid = self.model.rigid
        h = rigid.inverse(q, v, np.zeros(2))
        h0 = rigid.inverse(q, np.zeros(2), np.zeros(2))
        M = np.column_stack([rigid.inverse(q, np.zeros(2), e) - h0 for e in np.eye(2)])
        return M, h

    def _drive(self, v, u, direction):
        """Motor torque minus viscous and (while sliding in ``direction``) Coulomb friction."""
        tau = torque_from_voltage(u, v, self.model.k2, self.model.ra) - self.slope * v
        if self.sticks:
            tau = tau - np.where(direction > 0, self.f_pos, np.where(direction < 0, -self.f_neg, 0.0))
        return tau

    def _accel(self, q, v, u, direction, locked):
        tau = self._drive(v, u, direction)
        if not locked.any():
            return self.model.rigid.forward(q, v, tau)
        M, h = self._mass_bias(q, v)
        a = np.zeros(2)
        free = ~locked
        if free.any():
            a[free] = np.linalg.solve(M[np.ix_(free, free)], (tau - h)[free])
        return a

    def _holding(self, q, v, u, locked):
        """Friction torque each locked joint needs to stay at rest."""
        M, h = self._mass_bias(q, v)
        a = self._accel(q, v, u, np.zeros(2), locked)
        return self._drive(v, u, np.zeros(2)) - h - M @ a

    def _modes(self, q, v, u):
        """(direction, locked) at the start of a step: which resting joints stiction holds."""
        direction = np.sign(v)
        locked = np.zeros(2, bool)
        if not self.sticks:
            return direction, locked
        locked = v == 0.0
        for _ in range(2):
            if not locked.any():
                break
            need = self._holding(q, v, u, locked)
            breaks = locked & ((need > self.f_pos) | (need < -self.f_neg))
            if not breaks.any():
                break
            direction = np.where(breaks, np.sign(need), direction)
            locked &= ~breaks
        return direction, locked

    def step(self, q, v, u, h: float):
        """Advance (q [rad], q̇ [rad/s]) by h [s] under voltages u [V] held constant."""
        q, v, u = np.array(q, float), np.array(v, float), np.asarray(u, float)
        n = max(1, int(np.ceil(h / self.max_step - 1e-9)))
        dt = h / n
        for _ in range(n):
            direction, locked = self._modes(q, v, u)
            v = np.where(locked, 0.0, v)

            def f(qq, vv):
                return vv, self._accel(qq, vv, u, direction, locked)
            k1q, k1v = f(q, v)
            k2q, k2v = f(q + 0.5 * dt * k1q, v + 0.5 * dt * k1v)
            k3q, k3v = f(q + 0.5 * dt * k2q, v + 0.5 * dt * k2v)
            k4q, k4v = f(q + dt * k3q, v + dt * k3v)
            q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
            v_new = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            if self.sticks:
                v_new = np.where((direction != 0) & (v_new * direction < 0), 0.0, v_new)
            v = np.where(locked, 0.0, v_new)
        return q, v
