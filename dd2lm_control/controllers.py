"""Joint-space controllers of chapters 1, 5 and 6 behind one interface.

Every controller has ``reset()`` and ``update(t, state, ref) -> volts``: t [s],
``state`` a measured or observed :class:`~dd2lm_sim.signals.JointState`,
``ref`` a :class:`~dd2lm_sim.signals.Reference`; the result is the two
armature voltages [V], clamped to the amplifier's ±v_max. The same object
runs in the offline simulation loop and inside the ROS node.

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
from typing import Callable, Mapping

import numpy as np

from dd2lm_control import gains as G
from dd2lm_sim.signals import JointState, Reference


def clamp(u: np.ndarray, v_max: float) -> np.ndarray:
    """Limit the two voltages to ±v_max [V] in place and return them; NaN becomes 0 V."""
    for j in (0, 1):
        x = u[j]
        if x > v_max:
            u[j] = v_max
        elif x < -v_max:
            u[j] = -v_max
        elif x != x:
            u[j] = 0.0
    return u


class Controller:
    """Base: the arm model, gains kp, kv as (joint1, joint2), the ±v_max clamp, ``last`` output."""

    name = "controller"
    defaults: Mapping[str, tuple[float, float]] = {}
    gain_units = ("V/rad", "V*s/rad")  # of kp, kv

    def __init__(self, model, kp=None, kv=None, v_max: float | None = None):
        params = model.params
        self.model = model
        self.params = params
        self.backend = model.backend
        self.kp = G.pair("kp", self.defaults["kp"] if kp is None else kp)
        self.kv = G.pair("kv", self.defaults["kv"] if kv is None else kv)
        self.v_max = float(params.amplifier.v_max if v_max is None else v_max)
        if not (math.isfinite(self.v_max) and self.v_max > 0):
            raise ValueError(f"v_max = {v_max} must be a finite voltage > 0 V")
        self.last = np.zeros(2)

    def reset(self) -> None:
        self.last = np.zeros(2)

    def law(self, t: float, state: JointState, ref: Reference) -> np.ndarray:
        raise NotImplementedError

    def update(self, t: float, state: JointState, ref: Reference) -> np.ndarray:
        """Armature voltages [V] for this sample, clamped to ±v_max."""
        self.last = clamp(self.law(t, state, ref), self.v_max)
        return self.last

    def describe(self) -> dict:
        return {"controller": self.name, "kp": list(self.kp), "kv": list(self.kv),
                "backend": self.backend, "v_max": self.v_max}


class IndependentJoint(Controller):
    """PD on each joint without velocity reference (eq 1.3, 5.27); gains of table 5.1."""

    name = "independent_joint"
    defaults = G.TABLE_5_1

    def law(self, t, state, ref):
        q, v, qd = state.q, state.v, ref.q
        kp, kv = self.kp, self.kv
        return np.array((kp[0] * (qd[0] - q[0]) - kv[0] * v[0],
                         kp[1] * (qd[1] - q[1]) - kv[1] * v[1]))


class PDVelocityFeedForward(Controller):
    """PD with the velocity reference (eq 1.4); independent-joint gains of table 6.1."""

    name = "pd_velocity_ff"
    defaults = G.TABLE_6_1_INDEPENDENT

    def law(self, t, state, ref):
        q, v, qd, vd = state.q, state.v, ref.q, ref.v
        kp, kv = self.kp, self.kv
        return np.array((kp[0] * (qd[0] - q[0]) + kv[0] * (vd[0] - v[0]),
                         kp[1] * (qd[1] - q[1]) + kv[1] * (vd[1] - v[1])))


class _ModelBased(Controller):
    """A controller that runs the inverse model (eq 6.34-6.36), with optional friction
    compensation and integral action.

    ``coulomb``: add the smooth Coulomb levels f1/f2 of the model's parameters
    on the sign of the desired velocity θ̇d (zero crossing ``coulomb_width``
    [rad/s], :class:`dd2lm_sim.smooth_friction.SmoothCoulomb`) and replace the
    model's viscous slope b by the stiction law's B, as armature volts ra/k2·τ.
    ``ki`` (pair) is integral action on the position error, its contribution
    bounded to ±``i_max`` (pair; the law's units, see ``integral_units``).
    Anti-windup: the integral is clamped to ±i_max and, while a joint's output is
    at ±v_max, it does not integrate an error that drives that output further
    (conditional integration): no tracking gain to tune, and the integral never
    holds more than i_max.
    """

    integral_units = ("", "")  # of ki, i_max
    default_i_max = 0.0

    def __init__(self, model, kp=None, kv=None, v_max: float | None = None,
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
        self.smooth = SmoothCoulomb(model.params, coulomb_width)
        b = model.params.friction.b if self.friction == "viscous" else (0.0, 0.0)
        B = model.params.friction.B
        self._slope = (B[0] - b[0], B[1] - b[1])   # [N·m·s/rad] the model's viscous term -> B
        self.ki = G.pair("ki", ki)
        self.i_max = G.pair("i_max", self.default_i_max if i_max is None else i_max)
        self._z = [0.0, 0.0]                       # ∫e dt [rad·s]
        self._t = None

    def reset(self) -> None:
        super().reset()
        self._z = [0.0, 0.0]
        self._t = None

    def friction_volts(self, v, vd, u) -> None:
        """Add to ``u`` [V] the compensation of joint velocities ``v`` (viscous) and ``vd`` (Coulomb)."""
        sm, sl = self.smooth, self._slope
        for j in (0, 1):
            u[j] += sm.volts_per_torque[j] * (sl[j] * v[j] + sm.coulomb(j, vd[j]))

    def integral(self, j: int) -> float:
        """The integral term of joint ``j``: ki·∫e, within ±i_max."""
        x = self.ki[j] * self._z[j]
        return max(-self.i_max[j], min(self.i_max[j], x))

    def integrate(self, t: float, e, u) -> None:
        """Advance ∫e dt to ``t`` [s] after an output ``u`` [V] (conditional integration, clamp)."""
        dt = 0.0 if self._t is None or t <= self._t else t - self._t
        self._t = t
        for j in (0, 1):
            if self.ki[j] == 0.0:
                continue
            if abs(u[j]) >= self.v_max and e[j] * u[j] > 0.0:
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
        q, v = state.q, state.v
        kp, kv = self.kp, self.kv
        e = (ref.q[0] - q[0], ref.q[1] - q[1])
        u[0] += kp[0] * e[0] + kv[0] * (ref.v[0] - v[0]) + self.integral(0)
        u[1] += kp[1] * e[1] + kv[1] * (ref.v[1] - v[1]) + self.integral(1)
        self.integrate(t, e, u)
        return u


class ComputedTorque(_ModelBased):
    """Computed torque (eq 6.2-6.4), volts by eq 6.36; default kp = 25, kv = 10 (§6.4.2)."""

    name = "computed_torque"
    defaults = G.SIMULATED_COMPUTED_TORQUE
    gain_units = ("1/s^2", "1/s")  # (on the acceleration)
    integral_units = ("1/s^3", "rad/s^2")
    default_i_max = 5.0   # [rad/s²]

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._a = np.zeros(2)

    def law(self, t, state, ref):
        q, v = state.q, state.v
        kp, kv, a = self.kp, self.kv, self._a
        e = (ref.q[0] - q[0], ref.q[1] - q[1])
        a[0] = ref.a[0] + kv[0] * (ref.v[0] - v[0]) + kp[0] * e[0] + self.integral(0)
        a[1] = ref.a[1] + kv[1] * (ref.v[1] - v[1]) + kp[1] * e[1] + self.integral(1)
        u = self.inverse_voltage(q, v, a)
        if self.coulomb:
            self.friction_volts(v, ref.v, u)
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
    inverse = model.rigid.inverse
    (b1, b2), (k1, k2) = model.params.friction.b, model.params.motor.k2
    g1, g2 = model.params.motor.ra_1 / k1, model.params.motor.ra_2 / k2

    def inverse_voltage(q, v, a):
        tau = inverse(q, v, a)
        return np.array((g1 * (tau[0] + b1 * v[0]) + k1 * v[0], g2 * (tau[1] + b2 * v[1]) + k2 * v[1]))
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
    controller made on it. ``gains`` are ``kp``, ``kv`` (one number or a joint
    pair), ``v_max`` [V] and, for the model-based ones, ``friction`` (none,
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
        self.last = np.zeros(2)
        self._offset = np.zeros(2)
        self._t_switch = 0.0
        self._pending = False

    @property
    def v_max(self) -> float:
        return self.controllers[self.active].v_max

    def reset(self) -> None:
        for c in self.controllers.values():
            c.reset()
        self.last = np.zeros(2)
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
        self.last = clamp(u, self.v_max)
        return self.last
