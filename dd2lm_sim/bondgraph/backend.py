"""The bond-graph model as an :class:`dd2lm_sim.arm_model.ArmModel` backend.

``inverse``/``forward`` are the rigid body alone (actuators and friction cut
from the graph), as every backend provides. Because the DD2lm file also
holds the motors and the viscous friction R:b, the backend takes voltages
directly too (``forward_voltage``, ``inverse_voltage``) and gives the
torques of eq 6.34-6.35 with friction (``inverse_torque_viscous``);
``ArmModel`` uses these when its friction law is ``viscous``. The motor law
both ways (``motor_voltage``, ``motor_torque``; eq 6.36 for the DD2lm) is
derived from the file's actuator sub-graphs, so another file gets its own.
Everything is evaluated by the generated, cached modules (:mod:`numeric`).
"""
from __future__ import annotations

import numpy as np

from dd2lm_sim.bondgraph.numeric import JointMap, _floats, generated_form_module, load_form


class BondGraphArm:
    """Arm dynamics derived from a bond-graph file (default: the shipped DD2lm); ``model_values``
    (name -> number) replace numbers the file gives its parameters (:func:`numeric_values`).

    Vectors are per joint: q [rad], v [rad/s], a [rad/s²], tau [N·m], u [V].
    """
    friction = "viscous"   # the law of the file's R:b elements

    def __init__(self, params, model_path=None, model_values=None):
        if params.arm.rotor_inertia:
            raise ValueError("arm.rotor_inertia = true: the DD2lm bond graph neglects the "
                             "rotor inertias (thesis §2.4.2); use --backend pinocchio")
        if model_values:
            sources = generated_form_module("inverse", model_path).PARAMETER_SOURCES
            model_values = numeric_values(sources, model_values, model_path)
        self._fwd = load_form("forward", params, model_path, overrides=model_values)
        self._trq = load_form("torque", params, model_path, overrides=model_values)
        self._inv = load_form("inverse", params, model_path, overrides=model_values)
        self._rinv = load_form("rigid_inverse", params, model_path, overrides=model_values)
        self._fwd_map, self._trq_map = JointMap(self._fwd), JointMap(self._trq)
        #: mass_bias((q1, q2, v1, v2)) -> (M11, M12, M22, c1, c2): the generated
        #: ∂y/∂a and y(a = 0) of the rigid inverse model, the plant's hot path
        self.state_mass_bias = self._rinv.fns.mass_bias
        self._joints = len(self._inv.state_names) // 2       # inverse states: angles, then velocities
        #: the model file's joints: their number and names (``joints:`` entries)
        self.n_joints = self._joints
        self.joint_names = self._inv.joint_names or tuple(f"joint{j}" for j in range(1, self._joints + 1))
        #: the model file's parameters: name -> "group.key" (bound to the parameters) or a number
        #: (the file's, or its ``model_values`` entry)
        self.parameter_sources = {**self._inv.module.PARAMETER_SOURCES, **(model_values or {})}
        self._inv_y = self._inv.fns.y
        self._motor_voltages = self._inv.fns.motor_voltages
        self._motor_torques = self._inv.fns.motor_torques

    def inverse(self, q, v, a) -> np.ndarray:
        """Rigid-body joint torques for accelerations a [N·m]."""
        return self._rinv.y(_floats(q) + _floats(v), a)

    def mass_bias(self, q1, q2, v1, v2) -> tuple[float, float, float, float, float]:
        """(M11, M12, M22, c1, c2) of the rigid body [kg·m², N·m], floats in and out."""
        return self.state_mass_bias((q1, q2, v1, v2))

    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia matrix M(q) [kg·m²]."""
        n = self._joints
        return upper_to_matrix(self.state_mass_bias(tuple(_floats(q)) + (0.0,) * n), n)

    def bias(self, q, v) -> np.ndarray:
        """Coriolis and centrifugal torques c(q, q̇) [N·m]."""
        n = self._joints
        return np.array(self.state_mass_bias(tuple(_floats(q) + _floats(v)))[n * (n + 1) // 2:])

    def forward(self, q, v, tau) -> np.ndarray:
        """Rigid-body joint accelerations for torques tau [rad/s²]."""
        return self._trq.joint_acceleration(self._trq_map.state(q, v), tau)

    def inverse_torque_viscous(self, q, v, a) -> np.ndarray:
        """Joint torques with the file's viscous friction, eq 6.34-6.35 [N·m]."""
        return self._inv.y(_floats(q) + _floats(v), a)

    def forward_voltage(self, q, v, u) -> np.ndarray:
        """Joint accelerations for motor voltages u [V]: motors and friction included."""
        return self._fwd.joint_acceleration(self._fwd_map.state(q, v), u)

    def inverse_voltage(self, q, v, a) -> np.ndarray:
        """Motor voltages [V] for accelerations a: the file's motor law (eq 6.36 for the
        DD2lm, V = ra/k2·τ + k2·θ̇) on the derived torques of eq 6.34-6.35 (plain floats:
        the controllers' per-sample path)."""
        x = tuple(_plain(q)) + tuple(_plain(v))
        return np.array(self._motor_voltages(x, self._inv_y(x, a)))

    def motor_voltage(self, v, tau) -> np.ndarray:
        """The motor voltages [V] that give joint torques tau [N·m] at joint velocities v (the
        file's actuators, eq 6.36 for the DD2lm)."""
        return np.array(self._motor_voltages((0.0,) * self._joints + tuple(_floats(v)), _floats(tau)))

    def motor_torque(self, v, u) -> np.ndarray:
        """The joint torques [N·m] of the file's actuators for motor voltages u [V] at joint
        velocities v."""
        return np.array(self._motor_torques((0.0,) * self._joints + tuple(_floats(v)), _floats(u)))


def numeric_values(sources, values, model_path=None) -> dict[str, float]:
    """``values`` (model parameter name -> number) checked against the model file's parameters
    ``sources``: each names a parameter the file gives as a number (a ValueError names one that
    is not the file's, or that the file binds to the parameters: that one is set there)."""
    where = str(model_path) if model_path is not None else "config/models/dd2lm.yaml"
    numeric = sorted(k for k, v in sources.items() if not isinstance(v, str))
    out = {}
    for name, value in values.items():
        binding = sources.get(name)
        if isinstance(binding, str):
            raise ValueError(f"model value '{name}': {where} binds it to the parameter {binding}; "
                             f"set that parameter instead (its numbers: {', '.join(numeric) or 'none'})")
        if name not in sources:
            raise ValueError(f"model value '{name}' is not a parameter of {where}; its numbers: "
                             f"{', '.join(numeric) or 'none'}")
        out[name] = float(value)
    return out


def upper_to_matrix(values, n: int) -> np.ndarray:
    """The symmetric n×n matrix of the first n(n+1)/2 ``values``, its upper triangle by rows."""
    m = np.empty((n, n))
    k = 0
    for i in range(n):
        for j in range(i, n):
            m[i, j] = m[j, i] = values[k]
            k += 1
    return m


def _plain(v):
    """A short vector as Python floats (ndarray.tolist is the fast way out of numpy)."""
    return v.tolist() if type(v) is np.ndarray else v
