"""Joint friction laws acting on the relative joint velocity ω [rad/s].

``none``; ``viscous`` τf = b·ω; ``stiction`` (eq 4.3, Canudas de Wit) τf =
B·ω + f1·[ω > 0] − f2·[ω < 0], asymmetric Coulomb levels f1, f2 [N·m].
These are the kinetic (sliding) laws; holding a link at rest below
break-away is the simulator's job.
"""
from __future__ import annotations

import numpy as np

from .params import Params

FRICTION_MODELS = ("none", "viscous", "stiction")


def check_model(name: str) -> str:
    if name not in FRICTION_MODELS:
        raise ValueError(f"friction model '{name}' is not one of {', '.join(FRICTION_MODELS)}")
    return name


def friction_torque(model: str, omega, params: Params) -> np.ndarray:
    """Friction torque [N·m] opposing the joints' relative velocities ω."""
    omega = np.asarray(omega, float)
    f = params.friction
    if check_model(model) == "none":
        return np.zeros_like(omega)
    if model == "viscous":
        return np.asarray(f.b) * omega
    return (np.asarray(f.B) * omega + np.asarray(f.f1) * (omega > 0)
            - np.asarray(f.f2) * (omega < 0))
