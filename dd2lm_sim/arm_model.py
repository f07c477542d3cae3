"""Joint-space model of the whole arm: rigid body + d.c. motors + friction.

The rigid-body part comes from a backend with ``inverse(q, v, a) -> tau`` and
``forward(q, v, tau) -> a`` (friction-free, motor-free, N·m and rad/s²).
:data:`BACKENDS` maps backend names to factories; ``pinocchio`` is always
available; ``bondgraph`` derives the model from config/models/dd2lm.yaml;
``closed_form`` is the hand derivation in plain scalar Python
(:mod:`dd2lm_sim.closed_form`). A backend whose ``friction`` attribute names
the law in use and that offers ``inverse_torque_viscous``/``forward_voltage``
(the bond graph holds the motors and R:b) is used whole for that friction law.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .friction import check_model, friction_torque
from .motor import torque_from_voltage, voltage_from_torque
from .params import Params


def _pinocchio(params: Params):
    from .rigid_body import PinocchioArm
    return PinocchioArm(params)


def _bondgraph(params: Params):
    from .bondgraph.backend import BondGraphArm
    return BondGraphArm(params)


def _closed_form(params: Params):
    from .closed_form import ClosedFormArm
    return ClosedFormArm(params)


BACKENDS: dict[str, Callable[[Params], object]] = {"pinocchio": _pinocchio,
                                                   "bondgraph": _bondgraph,
                                                   "closed_form": _closed_form}


def rigid_backend(name: str, params: Params):
    """Instantiate the rigid-body backend called ``name``."""
    try:
        factory = BACKENDS[name]
    except KeyError:
        raise ValueError(f"unknown dynamics backend '{name}'; choose one of "
                         f"{', '.join(sorted(BACKENDS))}") from None
    return factory(params)


class ArmModel:
    """Inverse and forward dynamics of the arm with motors (eq 6.34–6.36)."""

    def __init__(self, params: Params, backend: str = "pinocchio", friction: str = "viscous"):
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
