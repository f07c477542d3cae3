"""Joint-space model of the whole arm: rigid body + d.c. motors + friction.

:func:`build_arm_model` builds it once from the parameters, a rigid-body
backend and (for the bond graph) a model file; every user — controllers,
plant, validation, the command line — is handed the same object. The
rigid-body part comes from a backend with ``inverse(q, v, a) -> tau`` and
``forward(q, v, tau) -> a`` (friction-free, motor-free, N·m and rad/s²).
:data:`BACKENDS` maps backend names to factories: ``bondgraph`` (the
default everywhere) is the generated code of config/models/dd2lm.yaml;
``pinocchio`` (RNEA/ABA) is the independent cross-check. A backend whose
``friction`` attribute names the law in use and that offers
``inverse_torque_viscous``/``forward_voltage`` (the bond graph holds the
motors and R:b) is used whole for that friction law; one that offers
``motor_voltage``/``motor_torque`` gives the motor law (the bond graph's,
derived from its file's actuators), else it is eq 6.36 with the parameters'
k2 and ra.
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from dd2lm_sim.friction import check_model, friction_torque
from dd2lm_sim.motor import torque_from_voltage, voltage_from_torque
from dd2lm_sim.params import ParamError, Params


def _pinocchio(params: Params, model_file, model_values=None):
    if model_values:
        raise ValueError(f"model_values {sorted(model_values)}: the pinocchio backend has no model "
                         "file to set them in (its arm is the parameters')")
    if model_file is not None:
        raise ValueError(f"model_file = {str(model_file)!r}: the pinocchio backend builds its URDF "
                         "from the parameters; a bond-graph file needs backend 'bondgraph'")
    from dd2lm_sim.rigid_body import PinocchioArm
    return PinocchioArm(params)


def _bondgraph(params: Params, model_file, model_values=None):
    from dd2lm_sim.bondgraph.backend import BondGraphArm
    return BondGraphArm(params, model_file, model_values)


#: backend name -> factory(params, model_file, model_values) of the rigid body
BACKENDS: dict[str, Callable[..., object]] = {"bondgraph": _bondgraph, "pinocchio": _pinocchio}


def build_arm_model(params: Params, backend: str = "bondgraph",
                    model_file: str | Path | None = None,
                    model_values: Mapping[str, float] | None = None) -> "ArmModel":
    """The arm model of ``params`` on the rigid-body ``backend`` (a :data:`BACKENDS` name).

    ``model_file``: the bond-graph file of the ``bondgraph`` backend
    (default: config/models/dd2lm.yaml). ``model_values``: numbers for the model file's
    parameters that it gives as numbers (name -> value, e.g. ``{"m2": 0.5}``; one bound to a
    parameter, ``mm: arm.mm``, is set through ``params``), e.g. a Monte-Carlo sample's (see
    :mod:`dd2lm_sim.arm_variant`). Build it once and pass it on.
    """
    try:
        factory = BACKENDS[backend]
    except KeyError:
        raise ValueError(f"unknown dynamics backend '{backend}'; choose one of "
                         f"{', '.join(sorted(BACKENDS))}") from None
    return ArmModel(params, factory(params, model_file, model_values), backend, model_file)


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


#: model-file parameter names (``k2_3``, ``ra_3``, ``b_3``: from-urdf's, and the DD2lm's ``b1``)
#: that must equal a per-joint parameter when the file gives them as numbers
_MOTOR_NAMES = re.compile(r"^(k2|ra|b)_?([1-9][0-9]*)$")
_MOTOR_KEYS = {"k2": ("motor", "k2", "N*m/A"), "ra": ("motor", "ra", "ohm"), "b": ("friction", "b", "N*m*s/rad")}


def check_parameters(params: Params, n: int, names, sources, model_file=None) -> None:
    """The parameters fit the model: one value per joint of every per-joint key, and the model
    file's numeric motor constants and viscous friction (``k2_j``, ``ra_j``, ``b_j``) equal the
    parameters' (one source of truth: a file that binds them, ``k2_1: motor.k2_1``, agrees by
    construction). A mismatch is a ParamError naming both values."""
    source = str(model_file) if model_file is not None else "the model"
    if params.n_joints != n:
        raise ParamError(f"{source} has {n} joints ({', '.join(names)}) but the parameters have "
                         f"{params.n_joints} values per joint (motor.k2 has {params.n_joints}): give "
                         f"the arm's own parameter file (--params, e.g. config/three_link.yaml for "
                         f"config/models/three_link.yaml)")
    for name, value in sources.items():
        hit = _MOTOR_NAMES.match(name)
        if isinstance(value, str) or value is None or hit is None or int(hit.group(2)) > n:
            continue
        group, key, unit = _MOTOR_KEYS[hit.group(1)]
        j = int(hit.group(2))
        ours = getattr(getattr(params, group), key)[j - 1]
        if not math.isclose(float(value), ours, rel_tol=1e-12, abs_tol=0.0):
            raise ParamError(f"{source}: model parameter '{name}' = {float(value):g} {unit} but the "
                             f"parameters' {group}.{key} of joint {j} ({names[j - 1]}) = {ours:g} "
                             f"{unit}: the model file and the parameter file must agree (give the "
                             f"same value, or bind it in the model file: '{name}: {group}.{key}_{j}')")


class ArmModel:
    """Inverse and forward dynamics of the arm with motors (eq 6.34–6.36).

    ``params`` are the parameters it was built with, ``rigid`` the rigid-body
    backend object, ``backend`` its name, ``model_file`` the bond-graph file
    (None: the default). ``friction`` of each method is the joint friction
    law (``none``, ``viscous``, ``stiction``). Made by :func:`build_arm_model`.
    """

    def __init__(self, params: Params, rigid, backend: str, model_file: str | Path | None = None):
        self.params = params
        self.rigid = rigid
        self.backend = backend
        self.model_file = model_file
        #: number of joints and their names (the model file's ``joints:``; the DD2lm's joint1, joint2)
        self.n_joints = int(getattr(rigid, "n_joints", 2))
        self.joint_names = tuple(getattr(rigid, "joint_names", ("joint1", "joint2")))
        check_parameters(params, self.n_joints, self.joint_names,
                         getattr(rigid, "parameter_sources", {}), model_file)
        self.k2 = np.asarray(params.motor.k2)
        self.ra = np.asarray(params.motor.ra)

    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia matrix M(q) [kg·m²], n×n."""
        own = getattr(self.rigid, "mass_matrix", None)
        if own is not None:
            return np.asarray(own(q), float)
        m11, m12, m22, _, _ = scalar_mass_bias(self.rigid)(float(q[0]), float(q[1]), 0.0, 0.0)
        return np.array([[m11, m12], [m12, m22]])

    def whole(self, friction: str) -> bool:
        """Whether the backend models the motors and ``friction`` itself (the bond graph's R:b)."""
        return getattr(self.rigid, "friction", None) == check_model(friction)

    def inverse_torque(self, q, v, a, friction: str = "viscous") -> np.ndarray:
        """Motor torques [N·m] that give accelerations a, friction included."""
        if self.whole(friction):
            return self.rigid.inverse_torque_viscous(q, v, a)
        return self.rigid.inverse(q, v, a) + friction_torque(friction, v, self.params)

    def motor_voltage(self, v, tau) -> np.ndarray:
        """Motor voltages [V] that give joint torques tau [N·m] at joint velocities v (eq 6.36,
        or the backend's own motor law)."""
        own = getattr(self.rigid, "motor_voltage", None)
        return own(v, tau) if own is not None else voltage_from_torque(tau, v, self.k2, self.ra)

    def motor_torque(self, v, u) -> np.ndarray:
        """Joint torques [N·m] of the motors for voltages u [V] at joint velocities v."""
        own = getattr(self.rigid, "motor_torque", None)
        return own(v, u) if own is not None else torque_from_voltage(u, v, self.k2, self.ra)

    def inverse_voltage(self, q, v, a, friction: str = "viscous") -> np.ndarray:
        """Motor voltages [V] that give accelerations a (eq 6.34-6.36)."""
        if self.whole(friction):
            return self.rigid.inverse_voltage(q, v, a)
        return self.motor_voltage(v, self.inverse_torque(q, v, a, friction))

    def forward_from_torque(self, q, v, tau, friction: str = "viscous") -> np.ndarray:
        """Accelerations [rad/s²] for motor torques tau [N·m], friction included."""
        return self.rigid.forward(q, v, np.asarray(tau, float)
                                  - friction_torque(friction, v, self.params))

    def forward_from_voltage(self, q, v, u, friction: str = "viscous") -> np.ndarray:
        """Accelerations [rad/s²] for motor voltages u [V]."""
        if self.whole(friction):
            return self.rigid.forward_voltage(q, v, u)
        return self.forward_from_torque(q, v, self.motor_torque(v, u), friction)
