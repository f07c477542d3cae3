"""The controllers of :mod:`dd2lm_control.controllers` for N arms at once (Monte-Carlo).

``batch_law(controller)`` returns ``law(t, q, v, ref) -> (N, n) volts`` for a
built scalar controller of an n-joint arm: the same law, gains and ±v_max
clamp over (N, n) arrays of fed-back angles [rad] and velocities [rad/s] at time t [s],
with the reference (one :class:`~dd2lm_sim.signals.Reference` for every arm). The
model-based laws run the generated array code of the bond-graph inverse model (eq
6.34-6.36) with the controller's own (nominal) parameters, their Coulomb compensation
and their integral action (one integral per arm and joint, :class:`BatchIntegral`).
"""
from __future__ import annotations

import numpy as np

from dd2lm_control import controllers as C


def clamp(u: np.ndarray, v_max) -> np.ndarray:
    """:func:`dd2lm_control.controllers.clamp` over an array: ±v_max [V] (one, or one per joint
    along the last axis), NaN becomes 0 V."""
    return np.where(u > v_max, v_max, np.where(u < -v_max, -v_max, np.where(u != u, 0.0, u)))


def _inverse_voltage(controller):
    """``(q, v, a) -> (u1, ..., un)`` over arrays: the bond-graph inverse model with its motors and
    viscous friction (what the scalar controller runs for friction 'viscous' on that backend)."""
    from dd2lm_sim.bondgraph.numeric import generated_form_module

    model = controller.model
    if controller.friction != "viscous" or not model.whole("viscous") or model.backend != "bondgraph":
        raise ValueError(f"{controller.name}: the batch law runs the bond-graph inverse model with "
                         f"viscous friction; this controller has backend {model.backend!r}, friction "
                         f"{controller.friction!r}")
    inv = model.rigid._inv
    fns = generated_form_module("inverse", model.model_file, arrays=True).bind(inv.values)
    joints = controller.joints

    def inverse_voltage(q, v, a):
        x = tuple(q[:, j] for j in joints) + tuple(v[:, j] for j in joints)
        return fns.motor_voltages(x, fns.y(x, a))
    return inverse_voltage


class BatchIntegral:
    """The model-based law's integral action for N arms (:class:`dd2lm_control.controllers._ModelBased`):
    ki·∫e within ±i_max per arm and joint, conditional integration (no integration of an error
    that drives an output already at ±v_max further), the integral clamped to ±i_max/ki."""

    def __init__(self, controller):
        self.ki, self.i_max, self.limits = controller.ki, controller.i_max, controller._limits
        self.active = [j for j in controller.joints if self.ki[j] != 0.0]
        self.z = [0.0 for _ in controller.joints]   # ∫e dt [rad·s] per joint (arrays of N once integrated)
        self.t = None

    def term(self, j: int):
        """ki·∫e of joint ``j`` within ±i_max (N values, or 0.0 before any integration)."""
        return np.clip(self.ki[j] * self.z[j], -self.i_max[j], self.i_max[j])

    def integrate(self, t: float, e, u) -> None:
        """Advance ∫e dt to ``t`` [s] with the errors ``e`` [rad] and the law's outputs ``u`` [V]
        of each joint (arrays of N)."""
        dt = 0.0 if self.t is None or t <= self.t else t - self.t
        self.t = t
        for j in self.active:
            hold = (np.abs(u[j]) >= self.limits[j]) & (e[j] * u[j] > 0.0)
            bound = self.i_max[j] / self.ki[j]
            self.z[j] = np.where(hold, self.z[j], np.clip(self.z[j] + e[j] * dt, -bound, bound))


def batch_law(controller):
    """``law(t, q, v, ref) -> (N, n)`` volts of ``controller`` for N arms (see module doc); a
    model-based law's integral state is the law's own (one law per run)."""
    kp, kv, v_max, J = controller.kp, controller.kv, controller.v_max, controller.joints
    if isinstance(controller, C._ModelBased):
        inverse = _inverse_voltage(controller)
        # the Coulomb compensation: the scalar law's own, adding to the volts of each joint
        friction = controller.friction_volts if controller.coulomb else None
        integral = BatchIntegral(controller) if any(controller.ki) else None
    if isinstance(controller, C.ComputedTorque):
        def law(t, q, v, ref):
            vj = [v[:, j] for j in J]
            e = [ref.q[j] - q[:, j] for j in J]
            a = [ref.a[j] + kv[j] * (ref.v[j] - vj[j]) + kp[j] * e[j] for j in J]
            if integral is not None:
                a = [a[j] + integral.term(j) for j in J]
            u = list(inverse(q, v, a))
            if friction is not None:
                friction(vj, ref.v, u)
            if integral is not None:
                integral.integrate(t, e, u)
            return np.stack(np.broadcast_arrays(*u), axis=1)
    elif isinstance(controller, C.FeedForward):
        def law(t, q, v, ref):
            shape = (len(q), len(J))
            base = list(inverse(np.broadcast_to(ref.q, shape), np.broadcast_to(ref.v, shape), ref.a))
            if friction is not None:
                friction(ref.v, ref.v, base)
            e = [ref.q[j] - q[:, j] for j in J]
            feedback = [kp[j] * e[j] + kv[j] * (ref.v[j] - v[:, j]) for j in J]
            if integral is not None:
                feedback = [feedback[j] + integral.term(j) for j in J]
            u = [base[j] + feedback[j] for j in J]
            if integral is not None:
                integral.integrate(t, e, u)
            return np.stack(u, axis=1)
    elif isinstance(controller, C.PDVelocityFeedForward):
        def law(t, q, v, ref):
            return np.stack([kp[j] * (ref.q[j] - q[:, j]) + kv[j] * (ref.v[j] - v[:, j]) for j in J], axis=1)
    elif isinstance(controller, C.IndependentJoint):
        def law(t, q, v, ref):
            return np.stack([kp[j] * (ref.q[j] - q[:, j]) - kv[j] * v[:, j] for j in J], axis=1)
    else:
        raise ValueError(f"controller {getattr(controller, 'name', controller)!r} has no batch law")

    def clamped(t, q, v, ref):
        return clamp(law(t, q, v, ref), v_max)
    return clamped
