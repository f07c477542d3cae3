"""The bond-graph model as an :class:`dd2lm_sim.arm_model.ArmModel` backend.

``inverse``/``forward`` are the rigid body alone (actuators and friction cut
from the graph), as every backend provides. Because the DD2lm file also
holds the motors and the viscous friction R:b, the backend takes voltages
directly too (``forward_voltage``, ``inverse_voltage``) and gives the
torques of eq 6.34-6.35 with friction (``inverse_torque_viscous``);
``ArmModel`` uses these when its friction law is ``viscous``.
"""
from __future__ import annotations

import numpy as np

from .forms import dd2lm_forms
from .model import bind_parameters, load_model


class JointMap:
    """Between joint (q, v) and the states of a forward-type form."""

    def __init__(self, compiled, p):
        self.c, self.p = compiled, p
        form = compiled.form
        names = [s.name for s in form.states]
        self.angle_idx = [names.index(str(a)) for a in form.joint_angles]
        self.other_idx = [i for i in range(len(names)) if i not in self.angle_idx]
        if len(self.other_idx) != len(self.angle_idx):
            raise ValueError(f"{form.name} form: need one momentum state per joint to map "
                             f"joint velocities to states, have {len(self.other_idx)}")

    def state(self, q, v) -> np.ndarray:
        """States x for joint angles q [rad] and velocities v [rad/s]."""
        x = np.zeros(len(self.angle_idx) * 2)
        x[self.angle_idx] = q
        J = np.asarray(self.c._Jv(x, self.p), float).reshape(len(q), -1)[:, self.other_idx]
        x[self.other_idx] = np.linalg.solve(J, np.asarray(v, float)
                                            - self.c.joint_velocity(x, self.p))
        return x

    def joint(self, x) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, float)
        return x[self.angle_idx].copy(), self.c.joint_velocity(x, self.p)


class BondGraphArm:
    """Arm dynamics derived from a bond-graph file (default: the shipped DD2lm).

    Vectors are per joint: q [rad], v [rad/s], a [rad/s²], tau [N·m], u [V].
    """
    friction = "viscous"   # the law of the file's R:b elements

    def __init__(self, params, model_path=None):
        if params.arm.rotor_inertia:
            raise ValueError("arm.rotor_inertia = true: the DD2lm bond graph neglects the "
                             "rotor inertias (thesis §2.4.2); use --backend pinocchio")
        self.model = load_model(model_path)
        self.values = bind_parameters(self.model, params)
        forms = dd2lm_forms(model_path)
        self._fwd = forms["forward"].lambdify()
        self._trq = forms["torque"].lambdify()
        self._inv = forms["inverse"].lambdify()
        self._rinv = forms["rigid_inverse"].lambdify()
        self.p = self._fwd.params(self.values)
        self._fwd_map = JointMap(self._fwd, self.p)
        self._trq_map = JointMap(self._trq, self.p)

    def inverse(self, q, v, a) -> np.ndarray:
        """Rigid-body joint torques for accelerations a [N·m]."""
        return self._rinv.y(np.r_[q, v], np.asarray(a, float), self.p)

    def forward(self, q, v, tau) -> np.ndarray:
        """Rigid-body joint accelerations for torques tau [rad/s²]."""
        x = self._trq_map.state(q, v)
        return self._trq.joint_acceleration(x, np.asarray(tau, float), self.p)

    def inverse_torque_viscous(self, q, v, a) -> np.ndarray:
        """Joint torques with the file's viscous friction, eq 6.34-6.35 [N·m]."""
        return self._inv.y(np.r_[q, v], np.asarray(a, float), self.p)

    def forward_voltage(self, q, v, u) -> np.ndarray:
        """Joint accelerations for motor voltages u [V]: motors and friction included."""
        x = self._fwd_map.state(q, v)
        return self._fwd.joint_acceleration(x, np.asarray(u, float), self.p)

    def inverse_voltage(self, q, v, a) -> np.ndarray:
        """Motor voltages [V] for accelerations a (eq 6.36 on the derived torques)."""
        from dd2lm_sim.motor import voltage_from_torque
        k2 = (self.values["k2_1"], self.values["k2_2"])
        ra = (self.values["ra_1"], self.values["ra_2"])
        return voltage_from_torque(self.inverse_torque_viscous(q, v, a), v, k2, ra)
