"""Joint friction laws acting on the relative joint velocity ω [rad/s].

``none``; ``viscous`` τf = b·ω; ``stiction`` (eq 4.3, Canudas de Wit) τf =
B·ω + f1·[ω > 0] − f2·[ω < 0], asymmetric Coulomb levels f1, f2 [N·m].
These are the kinetic (sliding) laws; holding a link at rest below
break-away is the simulator's job.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dd2lm_sim.params import Params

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


@dataclass(frozen=True)
class JointFriction:
    """One joint's friction law for the simulator.

    ``slope`` is the viscous coefficient [N·m·s/rad] (b for ``viscous``, B for
    ``stiction``); ``f_pos``/``f_neg`` [N·m] are the Coulomb levels f1 (ω > 0)
    and f2 (ω < 0) of eq 4.3, which are also the break-away levels: a joint at
    rest stays stuck while the friction torque needed to hold it lies in
    [−f_neg, f_pos].
    """
    model: str
    slope: float
    f_pos: float = 0.0
    f_neg: float = 0.0

    @property
    def sticks(self) -> bool:
        return self.model == "stiction"

    def coulomb(self, direction: int) -> float:
        """Coulomb term [N·m] while sliding in ``direction`` (+1 or −1)."""
        if not self.sticks:
            return 0.0
        return self.f_pos if direction > 0 else -self.f_neg


def joint_frictions(models, params: Params, n: int | None = None) -> tuple[JointFriction, ...]:
    """Per-joint friction laws from one model name or one per joint, e.g. ("stiction",
    "viscous"), for ``n`` joints (default: the parameters' number)."""
    n = params.n_joints if n is None else n
    if isinstance(models, str):
        models = (models,) * n
    models = tuple(models)
    if len(models) != n:
        what = "a pair" if n == 2 else f"{n} names, one per joint"
        raise ValueError(f"friction must be one model name or {what}, got {models!r}")
    f = params.friction
    out = []
    for j, name in enumerate(models):
        check_model(name)
        if name == "none":
            out.append(JointFriction("none", 0.0))
        elif name == "viscous":
            out.append(JointFriction("viscous", f.b[j]))
        else:
            out.append(JointFriction("stiction", f.B[j], f.f1[j], f.f2[j]))
    return tuple(out)
