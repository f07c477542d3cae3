"""Joint-space controllers of chapters 1, 5 and 6 behind one interface.

Every controller has ``reset()`` and ``update(t, state, ref) -> volts``: t [s],
``state`` a measured or observed :class:`~dd2lm_sim.signals.JointState`,
``ref`` a :class:`~dd2lm_sim.signals.Reference`; the result is the n
armature voltages [V] (n = the model's joints), clamped to the amplifier's
±v_max (one limit, or one per joint). The same object runs in the offline
simulation loop and inside the ROS node. Gains are per joint (one number
for every joint, or n); the defaults are the DD2lm's tables (n = 2).

- ``independent_joint``: V = kp(θd − θ) − kv·θ̇ (eq 1.3 / 5.27), volts.
- ``pd_velocity_ff``: V = kp(θd − θ) + kv(θ̇d − θ̇) (eq 1.4; the thesis
  prints the velocity term with a minus sign, a typo: it must damp the error).
- ``feedforward``: V = R̂⁻¹_V(θd, θ̇d, θ̈d) + kp(θd − θ) + kv(θ̇d − θ̇) (eq 1.10;
  the inverse model in volts by eq 6.36, feedback in volts as for the PD
  controllers, i.e. torque gains scaled by ra/k2).
- ``computed_torque``: θ̈* = θ̈d + kv(θ̇d − θ̇) + kp(θd − θ) (eq 6.4), τ =
  R̂⁻¹(θ, θ̇, θ̈*) (eq 6.3), V = ra/k2·τ + k2·θ̇ (eq 6.36); kp [1/s²], kv [1/s].

The two model-based laws may add friction compensation (the smooth Coulomb
levels on θ̇d's sign) and integral action with anti-windup (``_ModelBased``).

Every controller is made on an :class:`dd2lm_sim.arm_model.ArmModel` built
once (:func:`dd2lm_sim.arm_model.build_arm_model`) and shared: its
parameters give the default ±v_max, and the model-based laws run its
inverse model with the friction law they are given. The model's backend is
``bondgraph`` (the default: the generated eq 6.34-6.36 of the bond-graph
file, motors and viscous friction included) or ``pinocchio`` (RNEA, the
cross-check).
"""
from __future__ import annotations

import math
from itertools import repeat
from typing import Callable, Mapping

import numpy as np

from dd2lm_control import gains as G
from dd2lm_sim.signals import JointState, Reference


def _plain(v):
    """A joint vector as Python floats (the laws' per-sample arithmetic; ndarray.tolist is the
    fast way out of numpy, and the same IEEE doubles)."""
    return v.tolist() if type(v) is np.ndarray else v


def joint_count(model) -> int:
    """The number of joints of the arm ``model``: its ``n_joints`` (the model file's), else
    the number of its parameters' motors."""
    n = getattr(model, "n_joints", None)
    return int(n) if n is not None else len(model.params.motor.k2)


def voltage_limits(v_max, n: int) -> tuple[float, ...]:
    """±v_max [V] of each of ``n`` joints from one number or n, each finite and > 0."""
    try:
        limits = np.broadcast_to(np.asarray(v_max, float), (n,))
    except ValueError:
        raise ValueError(f"v_max = {v_max!r} must be one voltage or {n} (one per joint), in V") from None
    if np.any(~np.isfinite(limits)) or np.any(limits <= 0):
        raise ValueError(f"v_max = {v_max!r} must be finite voltages > 0 V")
    return tuple(float(x) for x in limits)


def clamp(u: np.ndarray, v_max) -> np.ndarray:
    """Limit the voltages to ±v_max [V] in place and return them; NaN becomes 0 V.

    ``v_max``: one limit for every joint (a float) or a sequence of one per joint.
    """
    for j, lim in enumerate(repeat(v_max, len(u)) if isinstance(v_max, float) else v_max):
        x = u[j]
        if x > lim:
            u[j] = lim
        elif x < -lim:
            u[j] = -lim
        elif x != x:
            u[j] = 0.0
    return u


class Controller:
    """Base: the arm model, gains kp, kv per joint, the ±v_max clamp, ``last`` output.

    ``v_max`` [V]: one limit or one per joint (default: the amplifiers'); the
    attribute is a float when every joint shares it, else an array of n.
    """

    name = "controller"
    #: the DD2lm's gains (joint1, joint2)
    defaults: Mapping[str, tuple[float, ...]] = {}
    #: gains of every joint of an arm with another number of joints (None: give them)
    defaults_per_joint: Mapping[str, float] | None = None
    gain_units = ("V/rad", "V*s/rad")  # of kp, kv

    def __init__(self, model, kp=None, kv=None, v_max=None):
        params = model.params
        self.model = model
        self.params = params
        self.backend = model.backend
        self.n_joints = n = joint_count(model)
        self.joints = range(n)
        self.kp = G.per_joint("kp", self._default("kp") if kp is None else kp, n)
        self.kv = G.per_joint("kv", self._default("kv") if kv is None else kv, n)
        limit = params.amplifier.v_max if v_max is None else v_max
        self._limits = voltage_limits(limit, n)
        shared = len(set(self._limits)) == 1
        self.v_max = self._limits[0] if shared else np.array(self._limits)
        self._clamp_to = self._limits[0] if shared else self._limits
        self.last = np.zeros(n)

    def _default(self, key: str) -> tuple[float, ...]:
        table = self.defaults[key]
        if len(table) == self.n_joints:
            return table
        if self.defaults_per_joint is None:
            raise ValueError(f"{self.name}: {key} has no default for a {self.n_joints}-joint arm "
                             f"(the defaults are the DD2lm's two joints); give {key} "
                             f"({self.gain_units[0 if key == 'kp' else 1]}), one number or "
                             f"{self.n_joints}")
        return self.defaults_per_joint[key]

    def reset(self) -> None:
        self.last = np.zeros(self.n_joints)

    def law(self, t: float, state: JointState, ref: Reference) -> np.ndarray:
        raise NotImplementedError

    def update(self, t: float, state: JointState, ref: Reference) -> np.ndarray:
        """Armature voltages [V] for this sample, clamped to ±v_max."""
        self.last = clamp(self.law(t, state, ref), self._clamp_to)
        return self.last

    def describe(self) -> dict:
        v_max = self.v_max if isinstance(self.v_max, float) else list(self._limits)
        return {"controller": self.name, "kp": list(self.kp), "kv": list(self.kv),
                "backend": self.backend, "v_max": v_max}


class IndependentJoint(Controller):
    """PD on each joint without velocity reference (eq 1.3, 5.27); gains of table 5.1."""

    name = "independent_joint"
    defaults = G.TABLE_5_1

    def law(self, t, state, ref):
        q, v, qd = _plain(state.q), _plain(state.v), _plain(ref.q)
        kp, kv = self.kp, self.kv
        return np.array([kp[j] * (qd[j] - q[j]) - kv[j] * v[j] for j in self.joints])


class PDVelocityFeedForward(Controller):
    """PD with the velocity reference (eq 1.4); independent-joint gains of table 6.1."""

    name = "pd_velocity_ff"
    defaults = G.TABLE_6_1_INDEPENDENT

    def law(self, t, state, ref):
        q, v, qd, vd = _plain(state.q), _plain(state.v), _plain(ref.q), _plain(ref.v)
        kp, kv = self.kp, self.kv
        return np.array([kp[j] * (qd[j] - q[j]) + kv[j] * (vd[j] - v[j]) for j in self.joints])


class _ModelBased(Controller):
    """A controller that runs the inverse model (eq 6.34-6.36), with optional friction
    compensation and integral action.

    ``coulomb``: add the smooth Coulomb levels f1/f2 of the model's parameters
    on the sign of the desired velocity θ̇d (zero crossing ``coulomb_width``
    [rad/s], :class:`dd2lm_sim.smooth_friction.SmoothCoulomb`) and replace the
    model's viscous slope b by the stiction law's B, as armature volts ra/k2·τ.
    ``ki`` (per joint) is integral action on the position error, its contribution
    bounded to ±``i_max`` (per joint; the law's units, see ``integral_units``).
    Anti-windup: the integral is clamped to ±i_max and, while a joint's output is
    at ±v_max, it does not integrate an error that drives that output further
    (conditional integration): no tracking gain to tune, and the integral never
    holds more than i_max.
    """

    integral_units = ("", "")  # of ki, i_max
    default_i_max = 0.0

    def __init__(self, model, kp=None, kv=None, v_max=None,
                 friction: str = "viscous", coulomb: bool = False, coulomb_width: float = 0.05,
                 ki=0.0, i_max=None):
        from dd2lm_sim.friction import check_model
        from dd2lm_sim.smooth_friction import SmoothCoulomb

        super().__init__(model, kp, kv, v_max)
        self.friction = check_model(friction)
        self.inverse_voltage = _inverse_voltage(model, self.friction)
        self.coulomb = bool(coulomb)
        if self.coulomb and self.friction == "stiction":
            raise ValueError("coulomb compensation with friction = 'stiction': the inverse model "
                             "already holds the Coulomb levels; use friction viscous or none")
        n = self.n_joints
        self.smooth = SmoothCoulomb(model.params, coulomb_width)
        self._slope = None
        if self.coulomb:
            b = model.params.friction.b if self.friction == "viscous" else (0.0,) * n
            B = model.params.friction.B
            # [N·m·s/rad] the model's viscous term -> B
            self._slope = tuple(B[j] - b[j] for j in self.joints)
        self.ki = G.per_joint("ki", ki, n)
        self.i_max = G.per_joint("i_max", self.default_i_max if i_max is None else i_max, n)
        self._z = [0.0] * n                        # ∫e dt [rad·s]
        self._t = None

    def reset(self) -> None:
        super().reset()
        self._z = [0.0] * self.n_joints
        self._t = None

    def friction_volts(self, v, vd, u) -> None:
        """Add to ``u`` [V] the compensation of joint velocities ``v`` (viscous) and ``vd`` (Coulomb)."""
        sm, sl = self.smooth, self._slope
        for j in self.joints:
            u[j] += sm.volts_per_torque[j] * (sl[j] * v[j] + sm.coulomb(j, vd[j]))

    def integral(self, j: int) -> float:
        """The integral term of joint ``j``: ki·∫e, within ±i_max."""
        x = self.ki[j] * self._z[j]
        return max(-self.i_max[j], min(self.i_max[j], x))

    def integrate(self, t: float, e, u) -> None:
        """Advance ∫e dt to ``t`` [s] after an output ``u`` [V] (conditional integration, clamp)."""
        dt = 0.0 if self._t is None or t <= self._t else t - self._t
        self._t = t
        for j in self.joints:
            if self.ki[j] == 0.0:
                continue
            if abs(u[j]) >= self._limits[j] and e[j] * u[j] > 0.0:
                continue   # at the limit and the error would drive it further: hold
            z = self._z[j] + e[j] * dt
            bound = self.i_max[j] / self.ki[j]
            self._z[j] = max(-bound, min(bound, z))

    def describe(self) -> dict:
        out = {**super().describe(), "friction": self.friction}
        if self.coulomb:
            out["coulomb"] = self.smooth.describe()
        if any(self.ki):
            out.update(ki=list(self.ki), i_max=list(self.i_max))
        return out


class FeedForward(_ModelBased):
    """Inverse model along the trajectory plus PD feedback in volts (eq 1.10)."""

    name = "feedforward"
    defaults = G.TABLE_6_1_INDEPENDENT
    integral_units = ("V/(rad*s)", "V")
    default_i_max = 2.4   # [V], a tenth of the amplifiers' 24 V

    def law(self, t, state, ref):
        u = self.inverse_voltage(ref.q, ref.v, ref.a)
        if self.coulomb:
            self.friction_volts(ref.v, ref.v, u)
        q, v, qd, vd = _plain(state.q), _plain(state.v), _plain(ref.q), _plain(ref.v)
        kp, kv = self.kp, self.kv
        e = [qd[j] - q[j] for j in self.joints]
        for j in self.joints:
            u[j] += kp[j] * e[j] + kv[j] * (vd[j] - v[j]) + self.integral(j)
        self.integrate(t, e, u)
        return u


class ComputedTorque(_ModelBased):
    """Computed torque (eq 6.2-6.4), volts by eq 6.36; default kp = 25, kv = 10 (§6.4.2)."""

    name = "computed_torque"
    defaults = G.SIMULATED_COMPUTED_TORQUE
    gain_units = ("1/s^2", "1/s")  # (on the acceleration)
    integral_units = ("1/s^3", "rad/s^2")
    #: §6.4.2's critically damped gains suit any arm: the error dynamics are the law's
    defaults_per_joint = {"kp": 25.0, "kv": 10.0}
    default_i_max = 5.0   # [rad/s²]

    def law(self, t, state, ref):
        q, v = _plain(state.q), _plain(state.v)
        qd, vd, ad = _plain(ref.q), _plain(ref.v), _plain(ref.a)
        kp, kv, J = self.kp, self.kv, self.joints
        e = [qd[j] - q[j] for j in J]
        a = [ad[j] + kv[j] * (vd[j] - v[j]) + kp[j] * e[j] + self.integral(j) for j in J]
        u = self.inverse_voltage(q, v, a)
        if self.coulomb:
            self.friction_volts(v, vd, u)
        self.integrate(t, e, u)
        return u


def _inverse_voltage(model, friction: str):
    """``model.inverse_voltage`` (eq 6.34-6.36) with ``friction``, in scalar arithmetic for viscous.

    For a rigid-body backend with viscous friction v = ra/k2·(τ + b·θ̇) + k2·θ̇
    is computed per joint without the generic array path, which costs more
    than the rigid-body model itself at 1 kHz.
    """
    if friction != "viscous":
        return lambda q, v, a: model.inverse_voltage(q, v, a, friction)
    if model.whole(friction):
        return model.rigid.inverse_voltage   # the whole model (bond graph: motors and R:b)
    inverse, joints = model.rigid.inverse, range(joint_count(model))
    b, k2, ra = model.params.friction.b, model.params.motor.k2, model.params.motor.ra
    g = [ra[j] / k2[j] for j in joints]

    def inverse_voltage(q, v, a):
        tau = inverse(q, v, a)
        return np.array([g[j] * (tau[j] + b[j] * v[j]) + k2[j] * v[j] for j in joints])
    return inverse_voltage


#: name -> (one-line description, class)
CONTROLLERS: dict[str, tuple[str, Callable[..., Controller]]] = {
    "independent_joint": ("PD, V = kp·e − kv·θ̇ (eq 1.3, 5.27; table 5.1)", IndependentJoint),
    "pd_velocity_ff": ("PD with velocity feed-forward (eq 1.4; table 6.1)", PDVelocityFeedForward),
    "feedforward": ("inverse model on the trajectory + PD (eq 1.10)", FeedForward),
    "computed_torque": ("computed torque (eq 6.2-6.4, 6.36)", ComputedTorque),
}


def make_controller(name: str, model, **gains) -> Controller:
    """Build the controller called ``name`` (see :data:`CONTROLLERS`) on the arm ``model``.

    ``model`` is an :class:`~dd2lm_sim.arm_model.ArmModel`, shared by every
    controller made on it. ``gains`` are ``kp``, ``kv`` (one number or one per
    joint), ``v_max`` [V] (one or one per joint) and, for the model-based ones, ``friction`` (none,
    viscous, stiction) of the inverse model, ``coulomb`` and ``coulomb_width``
    [rad/s] (friction compensation), ``ki`` and ``i_max`` (integral action; units
    in the class's ``integral_units``).
    """
    try:
        cls = CONTROLLERS[name][1]
    except KeyError:
        raise ValueError(f"unknown controller '{name}'; choose one of {', '.join(CONTROLLERS)}") from None
    return cls(model, **gains)


class BumplessSwitch:
    """Runs one of several controllers and changes law without a voltage step.

    At a switch the difference between the old law's last output and the new
    law's first output is held as an offset that decays with time constant
    ``blend`` [s], so the applied voltage is continuous across the switch.
    """

    def __init__(self, controllers: Mapping[str, Controller], active: str, blend: float = 0.2):
        if active not in controllers:
            raise ValueError(f"active controller '{active}' is not one of {', '.join(controllers)}")
        if not (math.isfinite(blend) and blend > 0):
            raise ValueError(f"blend = {blend} must be a time constant > 0 s")
        self.controllers = dict(controllers)
        self.active = active
        self.blend = float(blend)
        self.n_joints = self.controllers[active].n_joints
        self.last = np.zeros(self.n_joints)
        self._offset = np.zeros(self.n_joints)
        self._t_switch = 0.0
        self._pending = False

    @property
    def v_max(self):
        """The active law's ±v_max [V] (a float, or one per joint)."""
        return self.controllers[self.active].v_max

    def reset(self) -> None:
        for c in self.controllers.values():
            c.reset()
        self.last = np.zeros(self.n_joints)
        self._offset[:] = 0.0
        self._pending = False

    def describe(self) -> dict:
        return {"controller": "bumpless_switch", "active": self.active, "blend": self.blend,
                "laws": {n: c.describe() for n, c in self.controllers.items()}}

    def switch(self, name: str) -> None:
        """Change to controller ``name`` from the next update on."""
        if name not in self.controllers:
            raise ValueError(f"unknown controller '{name}'; choose one of {', '.join(self.controllers)}")
        if name != self.active:
            self.controllers[name].reset()
            self.active = name
            self._pending = True

    def update(self, t: float, state: JointState, ref: Reference) -> np.ndarray:
        u = self.controllers[self.active].law(t, state, ref)
        if self._pending:
            self._offset = self.last - u
            self._t_switch = t
            self._pending = False
        decay = math.exp(-(t - self._t_switch) / self.blend)
        if decay > 1e-9:
            u += self._offset * decay
        self.last = clamp(u, self.controllers[self.active]._clamp_to)
        return self.last
