"""Observer form of the arm for ``dd2lm_control.observer`` (§5.2, appendix B).

Karnopp's bond-graph observer: the model with one observer input l_i per
state, so that E(x)·ẋ = f(x, u) + l. The gain T of eq 5.23 enters as
l = T·(y − ŷ) for the selected outputs. Everything is evaluated by the
generated, cached modules (:func:`dd2lm_sim.bondgraph.numeric.load_form`):
no sympy at run time. Built by :func:`dd2lm_control.observer.observer_form`.

Friction: ``viscous`` is the file as written (the DD2lm's R:b on the joint
velocities, eq 2.15); ``none`` the file with every joint's ``friction:``
elements cut (forms ``observer_frictionless``, ``forward_frictionless``), the
model getgains.m linearises (appendix E: A has no b terms; its open-loop
poles at rest are 0, 0, −0.2067, −0.0239, §5.3.2). ``smooth`` is the file's
graph plus the stiction law's friction with a smooth zero crossing
(:class:`dd2lm_sim.smooth_friction.SmoothCoulomb`: B·ω + f1/f2 through
tanh(ω/width) in place of b·ω), entered as a known input: the friction acts
on each joint's relative velocity at the junction where the motor's gyrator
puts its torque, so the torque (B − b)·ω̂ + τc(ω̂) of the estimated velocity is
exactly an armature voltage ra/k2 times it taken off that motor's input
(eq 6.36; the graph has no inductance). The generated equations stay the
file's; the gain is designed on the viscous form's linearisation (τc's slope
at rest, f/width, is the stick it models, not a small-signal model). Stiction
itself is refused: its Coulomb term is discontinuous at rest, so neither the
Euler step nor the linearisation the gain is designed on holds it. The file's graph has no
rotor inertia and no armature inductance (§2.4.2), so parameters that ask
for them are refused too, as the appendix-B form does.
"""
from __future__ import annotations

import numpy as np

from dd2lm_sim.bondgraph.numeric import JointMap, load_form


#: friction law the bond-graph observer form holds -> suffix of its generated forms
_SUFFIX = {"none": "_frictionless", "viscous": "", "smooth": ""}
#: default zero-crossing width of the ``smooth`` law [rad/s]
SMOOTH_WIDTH = 0.01
#: the friction laws an observer form holds
FRICTIONS = tuple(_SUFFIX)


def check_friction(friction: str) -> str:
    """``friction`` if the bond-graph observer form can hold it, else a ValueError naming it."""
    if friction not in _SUFFIX:
        raise ValueError(f"observer friction = {friction!r}: the bond-graph observer form holds "
                         f"{', '.join(FRICTIONS)} (stiction is discontinuous at rest: no "
                         "linearisation for the gain, no Euler step across it; 'smooth' is its "
                         "continuous stand-in)")
    return friction


def check_params(params) -> None:
    """Refuse parameters the file's graph does not model (rotor inertia, inductance; §2.4.2)."""
    if params.arm.rotor_inertia or params.motor.inductance:
        raise ValueError(f"arm.rotor_inertia = {params.arm.rotor_inertia} and motor.inductance = "
                         f"{params.motor.inductance}: the bond-graph observer form neglects rotor "
                         "inertia and armature inductance (§2.4.2); both must be false")


class ObserverForm:
    """Numeric observer equations; x states, u motor volts [V], l observer inputs.

    ``model_file``: the bond-graph file (default: the DD2lm); ``outputs``: a
    subset of the form's outputs (default: all, appendix B's order);
    ``friction``: ``viscous`` (the file's friction elements), ``none``, or
    ``smooth`` (the file's plus the smooth Coulomb law of zero-crossing
    ``width`` [rad/s], as a known input; see the module's text).
    """

    def __init__(self, params, model_file=None, outputs=None, friction: str = "viscous",
                 width: float = SMOOTH_WIDTH):
        suffix = _SUFFIX[check_friction(friction)]
        check_params(params)
        self.friction = friction
        self.model_file = model_file
        self.smooth = None
        if friction == "smooth":
            from dd2lm_sim.smooth_friction import SmoothCoulomb
            self.smooth = SmoothCoulomb(params, width)
        self._obs = load_form("observer" + suffix, params, model_file)
        self._fwd = load_form("forward" + suffix, params, model_file)
        self.state_names = self._obs.state_names
        self.input_names = self._fwd.input_names
        self._n_l = len(self._obs.input_names) - len(self.input_names)
        every = self._obs.output_names
        chosen = tuple(outputs) if outputs is not None else every
        unknown = [o for o in chosen if o not in every]
        if unknown:
            raise ValueError(f"unknown observer output '{unknown[0]}'; choose from "
                             f"{', '.join(every)}")
        self.output_names = chosen
        self._rows = [every.index(o) for o in chosen]
        self._map = JointMap(self._fwd)
        fns = self._obs.fns
        self._xdot = getattr(fns, "xdot", None)
        self._y = fns.y
        self._zeros = (0.0,) * self._n_l
        self._angles = tuple(self._fwd.angle_index)
        self.n_joints = len(self._angles)
        self._velocities = self._fwd.fns.joint_velocities

    def E(self, x) -> np.ndarray:
        return self._obs.E(x)

    def motor_input(self, x, u):
        """The armature volts the generated equations see: ``u`` less ra/k2 times the smooth
        law's extra friction torque at the estimated joint velocities (``smooth``), else ``u``."""
        sm = self.smooth
        if sm is None:
            return u
        w = self._velocities(_plain(x))
        u, g = _plain(u), sm.volts_per_torque
        return tuple([u[j] - g[j] * sm.extra(j, w[j]) for j in range(self.n_joints)])

    def rhs(self, x, u, l) -> np.ndarray:
        """Right-hand side of E(x)·ẋ = f(x, u) + l."""
        return self._obs.rhs(x, np.r_[self.motor_input(x, u), l])

    def xdot(self, x, u, l) -> np.ndarray:
        """ẋ of E(x)·ẋ = f(x, u) + l: the generated explicit ẋ when the form has one."""
        if self._xdot is None:
            return np.linalg.solve(self.E(x), self.rhs(x, u, l))
        return np.array(self._xdot(_plain(x), (*self.motor_input(x, u), *_plain(l))))

    def outputs(self, x, u) -> np.ndarray:
        """The selected outputs ŷ(x, u)."""
        y = self._y(_plain(x), (*_plain(u), *self._zeros))
        return np.array([y[i] for i in self._rows])

    def plain_step(self, index, T_rows, integrator: str):
        """The observer's step in plain floats for the gain rows ``T_rows`` on the chosen
        outputs ``index`` (into ``output_names``) and ``integrator``, written out around
        the generated functions (:func:`dd2lm_control.observer.plain_step.plain_step`); None
        when the form has no explicit ẋ."""
        if self._xdot is None:
            return None
        from dd2lm_control.observer.plain_step import plain_step

        return plain_step(self._xdot, self._y, [self._rows[i] for i in index], T_rows, integrator,
                          len(self.input_names), self.motor_input if self.smooth is not None else None)

    def array_functions(self):
        """``(xdot(x, u, l), outputs(x, u), joint_velocities(x))`` over arrays: the generated
        array code of the same form and parameters, each vector element an array of N arms
        (:class:`dd2lm_control.observer.batch.BatchObserver`'s path); None without an explicit ẋ."""
        if self._xdot is None:
            return None
        from dd2lm_sim.bondgraph.numeric import generated_form_module

        suffix = _SUFFIX[self.friction]
        obs = generated_form_module("observer" + suffix, self.model_file, arrays=True).bind(self._obs.values)
        fwd = generated_form_module("forward" + suffix, self.model_file, arrays=True).bind(self._fwd.values)
        zeros, rows, every = self._zeros, self._rows, len(self._obs.output_names)
        sm, joints = self.smooth, range(self.n_joints)

        def xdot(x, u, l):
            if sm is not None:  # motor_input over arrays: the smooth law's extra friction
                w, g = fwd.joint_velocities(x), sm.volts_per_torque
                u = tuple(u[j] - g[j] * sm.extra_array(j, w[j]) for j in joints)
            return obs.xdot(x, (*u, *l))

        def outputs(x, u):
            y = obs.y(x, (*u, *zeros))
            return y if rows == list(range(every)) else tuple(y[i] for i in rows)
        return xdot, outputs, fwd.joint_velocities

    def linearize(self, x0, u0) -> dict[str, np.ndarray]:
        """A, B, C, D, E of the forward model at (x0, u0); C, D for the chosen outputs.

        From the generated Jacobians of the forward module (the same matrices
        as :func:`~dd2lm_sim.bondgraph.linearise.linearise`; no sympy).
        """
        fns = self._fwd.fns
        x0, u0 = np.asarray(x0, float), np.asarray(u0, float)
        lin = {k: np.array(getattr(fns, f"jacobian_{k}")(x0, u0), float) for k in "ABCD"}
        lin["E"] = self._fwd.E(x0, u0) if self._fwd._E_needs_u else self._fwd.E(x0)
        lin["C"], lin["D"] = lin["C"][self._rows], lin["D"][self._rows]
        return lin

    def state_from_joint(self, q, v) -> np.ndarray:
        return self._map.state(q, v)

    def joint_from_state(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles [rad] and velocities [rad/s] of the states x."""
        x = _plain(x)
        return np.array([x[i] for i in self._angles]), np.array(self._velocities(x))


def _plain(v):
    """A short vector as Python floats (ndarray.tolist is the fast way out of numpy)."""
    return v.tolist() if type(v) is np.ndarray else v
