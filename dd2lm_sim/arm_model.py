"""Joint-space model of the whole arm: rigid body + d.c. motors + friction.

The rigid-body part comes from a backend with ``inverse(q, v, a) -> tau`` and
``forward(q, v, tau) -> a`` (friction-free, motor-free, N·m and rad/s²).
:data:`BACKENDS` maps backend names to factories: ``bondgraph`` (the
default everywhere) is the generated code of config/models/dd2lm.yaml;
``pinocchio`` (RNEA/ABA) is the independent cross-check. A backend whose ``friction`` attribute names
the law in use and that offers ``inverse_torque_viscous``/``forward_voltage``
(the bond graph holds the motors and R:b) is used whole for that friction law.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from dd2lm_sim.friction import check_model, friction_torque
from dd2lm_sim.motor import torque_from_voltage, voltage_from_torque
from dd2lm_sim.params import Params


def _pinocchio(params: Params):
    from dd2lm_sim.rigid_body import PinocchioArm
    return PinocchioArm(params)


def _bondgraph(params: Params):
    from dd2lm_sim.bondgraph.backend import BondGraphArm
    return BondGraphArm(params)


BACKENDS: dict[str, Callable[[Params], object]] = {"bondgraph": _bondgraph,
                                                   "pinocchio": _pinocchio}


def rigid_backend(name: str, params: Params):
    """Instantiate the rigid-body backend called ``name``."""
    try:
        factory = BACKENDS[name]
    except KeyError:
        raise ValueError(f"unknown dynamics backend '{name}'; choose one of "
                         f"{', '.join(sorted(BACKENDS))}") from None
    return factory(params)


def scalar_mass_bias(backend):
    """A ``mass_bias(q1, q2, v1, v2) -> (M11, M12, M22, c1, c2)`` for any backend [kg·m², N·m].

    Uses the backend's own scalar ``mass_bias`` if it has one, else
    ``mass_matrix``/``bias``, else three ``inverse`` calls (M·e_j with q̇ = 0,
    and c with q̈ = 0; valid because the arm moves in a horizontal plane).
    """
    own = getattr(backend, "mass_bias", None)
    if callable(own):
        return own
    from dd2lm_sim.rigid_body import PinocchioArm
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


def state_mass_bias(backend):
    """``mass_bias(s)`` of the state tuple s = (q1, q2, v1, v2), for the plant's hot path.

    The backend's ``state_mass_bias`` (the bond graph's generated function,
    one call of plain floats) if it has one, else :func:`scalar_mass_bias` unpacked.
    """
    own = getattr(backend, "state_mass_bias", None)
    if callable(own):
        return own
    scalar = scalar_mass_bias(backend)
    return lambda s: scalar(*s)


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


class ArmModel:
    """Inverse and forward dynamics of the arm with motors (eq 6.34–6.36)."""

    def __init__(self, params: Params, backend: str = "bondgraph", friction: str = "viscous"):
        self.params = params
        self.friction = check_model(friction)
        self.rigid = rigid_backend(backend, params)
        self.k2 = np.asarray(params.motor.k2)
        self.ra = np.asarray(params.motor.ra)

    @property
    def _whole(self) -> bool:
        return getattr(self.rigid, "friction", None) == self.friction

    def inverse_torque(self, q, v, a) -> np.ndarray:
        """Motor torques [N·m] that give accelerations a, friction included."""
        if self._whole:
            return self.rigid.inverse_torque_viscous(q, v, a)
        return self.rigid.inverse(q, v, a) + friction_torque(self.friction, v, self.params)

    def inverse_voltage(self, q, v, a) -> np.ndarray:
        """Motor voltages [V] that give accelerations a (eq 6.36)."""
        return voltage_from_torque(self.inverse_torque(q, v, a), v, self.k2, self.ra)

    def forward_from_torque(self, q, v, tau) -> np.ndarray:
        """Accelerations [rad/s²] for motor torques tau [N·m], friction included."""
        return self.rigid.forward(q, v, np.asarray(tau, float)
                                  - friction_torque(self.friction, v, self.params))

    def forward_from_voltage(self, q, v, u) -> np.ndarray:
        """Accelerations [rad/s²] for motor voltages u [V]."""
        if self._whole:
            return self.rigid.forward_voltage(q, v, u)
        return self.forward_from_torque(q, v, torque_from_voltage(u, v, self.k2, self.ra))
