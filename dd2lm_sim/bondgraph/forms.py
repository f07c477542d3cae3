"""The models a controller needs, as plain sympy: forward, torque, observer, inverse.

A :class:`Form` is the interface to code generation: named symbols for
states, inputs and parameters, the constrained-state form E(x)·ẋ = rhs(x, u)
and the outputs y(x, u) with no ż left in them. Forms are evaluated only
through their generated code (:mod:`dd2lm_sim.bondgraph.numeric`).
"""
from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import sympy as sp

from dd2lm_sim.bondgraph.equations import derive
from dd2lm_sim.bondgraph.model import BondGraph, ModelError, load_model
from dd2lm_sim.bondgraph.transform import add_observer_inputs, isolate_actuators, remove_friction, replace_actuators


@dataclass(frozen=True)
class Form:
    """One derived model. Shapes: E (n, n), rhs (n, 1), y (len(outputs), 1)."""
    name: str                                  # forward | torque | observer | inverse
    states: tuple[sp.Symbol, ...]
    inputs: tuple[sp.Symbol, ...]
    parameters: tuple[sp.Symbol, ...]          # sorted by name
    outputs: tuple[str, ...]
    E: sp.Matrix
    rhs: sp.Matrix
    y: sp.Matrix
    nonstates: tuple[sp.Symbol, ...] = ()
    z: sp.Matrix = field(default_factory=lambda: sp.zeros(0, 1))
    F: sp.Matrix = field(default_factory=lambda: sp.zeros(0, 0))
    G: sp.Matrix = field(default_factory=lambda: sp.zeros(0, 0))
    dae: sp.Matrix = field(default_factory=lambda: sp.zeros(0, 1))
    observer_inputs: tuple[sp.Symbol, ...] = ()
    joint_angles: sp.Matrix = field(default_factory=lambda: sp.zeros(0, 1))      # q(x)
    joint_velocities: sp.Matrix = field(default_factory=lambda: sp.zeros(0, 1))  # v(x)


def _joint_outputs(model: BondGraph) -> BondGraph:
    outs = dict(model.outputs)
    for i, j in enumerate(model.joints, start=1):
        outs[f"_q{i}"] = sp.Symbol(j.angle)
        outs[f"_v{i}"] = sp.Symbol(j.velocity)
    return model.replace(outputs=outs)


def state_space_form(model: BondGraph, name: str, observer_inputs=()) -> Form:
    """Constrained-state form of ``model`` with its outputs and joint maps."""
    dae = derive(_joint_outputs(model))
    E, rhs, F, G = dae.constrained()
    if dae.y.free_symbols & set(dae.dz):
        raise ModelError(f"{model.source}: outputs depend on ż; use the inverse form")
    nj = len(model.joints)
    row = {n: i for i, n in enumerate(dae.outputs)}

    def pick(names):
        return sp.Matrix([dae.y[row[n]] for n in names]) if names else sp.zeros(0, 1)
    qn, vn = [f"_q{i}" for i in range(1, nj + 1)], [f"_v{i}" for i in range(1, nj + 1)]
    q, v = pick(qn), pick(vn)
    outputs = tuple(n for n in dae.outputs if n not in set(qn + vn))
    return Form(name, dae.states, dae.inputs, model.parameter_symbols(),
                outputs, E, rhs, pick(outputs), dae.nonstates, dae.z, F, G,
                dae.dae, tuple(sp.Symbol(s) for s in observer_inputs), q, v)


def forward_form(model: BondGraph) -> Form:
    """The model as given (for the DD2lm: motor voltages in, eq 2.46-2.55)."""
    return state_space_form(model, "forward")


def torque_form(model: BondGraph, friction: bool = True) -> Form:
    """Joint torques ``tau1..`` in place of the actuators (rigid body, optional friction)."""
    names = [f"tau{i}" for i in range(1, len(model.joints) + 1)]
    cut, _ = replace_actuators(model, "Se", names, friction)
    return state_space_form(cut, "torque")


def observer_form(model: BondGraph) -> Form:
    """Karnopp observer (§5.2.1, figure 5.3): one input ``l_<state>`` per state."""
    obs, names = add_observer_inputs(model)
    return state_space_form(obs, "observer", names)


def inverse_form(model: BondGraph, friction: bool = True) -> Form:
    """Joint accelerations ``a1..`` in, actuator torques ``tau1..`` out (§6.3, figure 6.2).

    Each actuator is replaced by a flow source w_i (the joint velocity,
    promoted to a state whose derivative is the input a_i, the unit I of
    figure 6.2); every link inertia falls into derivative causality and the
    torque is the effort on the source bond. ż is eliminated by
    differentiating z (appendix F): ż = ∂z/∂x·ẋ.
    """
    nj = len(model.joints)
    ws = [f"w{i}" for i in range(1, nj + 1)]
    cut, bonds = replace_actuators(model, "Sf", ws, friction)
    cut = cut.replace(outputs={})
    dae = derive(cut, bond_outputs={f"tau{i + 1}": ("e", b) for i, b in enumerate(bonds)})
    wsyms = [sp.Symbol(w) for w in ws]
    if set(dae.inputs) != set(wsyms):
        raise ModelError(f"{model.source}: the inverse form allows no inputs besides the "
                         f"joints' actuators, found {', '.join(map(str, dae.inputs))}")
    if dae.dae.free_symbols & set(dae.dz):
        raise ModelError(f"{model.source}: joint angles depend on ż; no inverse form")
    acc = [sp.Symbol(f"a{i}") for i in range(1, nj + 1)]
    X = list(dae.states) + wsyms
    Xdot = sp.Matrix(list(dae.dae) + acc)
    G = dae.z.jacobian(X)
    zdot = G * Xdot
    y = dae.y.xreplace(dict(zip(dae.dz, zdot)))
    angles = sp.Matrix([sp.Symbol(j.angle) for j in model.joints])
    return Form("inverse", tuple(X), tuple(acc), model.parameter_symbols(), dae.outputs,
                sp.eye(len(X)), Xdot, y, dae.nonstates, dae.z, sp.zeros(len(X), len(dae.dz)),
                G, Xdot, (), angles, sp.Matrix(wsyms))


@dataclass(frozen=True)
class MotorLaw:
    """The joints' actuators of a model file, both ways, as derived from their sub-graphs.

    For joint i: torque ``torques[i]`` (tau_i, the effort on the actuator's bond into the
    joint's velocity junction) [N·m], joint velocity ``velocities[i]`` (w_i) [rad/s] and the
    actuator's input ``inputs[i]`` (for the DD2lm the motor voltage v_i [V]).
    ``torque`` (n, 1) is tau(w, input), ``input`` (n, 1) its inverse: the input that gives
    torque tau at velocity w (for the DD2lm eq 6.36, v = ra/k2·τ + k2·θ̇).
    """
    torques: tuple[sp.Symbol, ...]
    velocities: tuple[sp.Symbol, ...]
    inputs: tuple[sp.Symbol, ...]
    torque: sp.Matrix
    input: sp.Matrix


def torque_driven(model: BondGraph) -> bool:
    """Whether every joint's actuator is a bare effort source (a joint torque input ``tau_i``):
    no motor, so no motor law."""
    return bool(model.joints) and all(
        j.actuator is not None and model.elements[j.actuator].kind == "Se"
        and model.elements[j.actuator].input is not None for j in model.joints)


def motor_law(model: BondGraph) -> MotorLaw:
    """Derive each joint's actuator law from its sub-graph (:func:`isolate_actuators`) and
    invert it for the actuator's input.

    The sub-graph must be algebraic (an inductance would make the voltage depend on
    dτ/dt) with one input, and its torque must be invertible for that input uniquely.
    """
    nj = len(model.joints)
    ws = tuple(sp.Symbol(f"w{i}") for i in range(1, nj + 1))
    taus = tuple(sp.Symbol(f"tau{i}") for i in range(1, nj + 1))
    alone, bonds = isolate_actuators(model, [w.name for w in ws])
    dae = derive(alone, bond_outputs={t.name: ("e", b) for t, b in zip(taus, bonds)})
    if dae.states or dae.nonstates:
        stores = ", ".join(s.name for s in dae.states + dae.nonstates)
        raise ModelError(f"{model.source}: the actuators hold storage ({stores}): their input would "
                         "depend on the torque's derivative; no algebraic motor law")
    inputs, torque, solved = [], [], []
    for i, (tau, w, y) in enumerate(zip(taus, ws, dae.y)):
        own = sorted((s for s in y.free_symbols if s in set(dae.inputs) - set(ws)), key=lambda s: s.name)
        joint = model.joints[i]
        if len(own) != 1:
            raise ModelError(f"{model.source}: actuator '{joint.actuator}' of joint angle '{joint.angle}' "
                             f"has {len(own)} inputs ({', '.join(s.name for s in own) or 'none'}); the "
                             "motor law needs exactly one")
        sols = sp.solve(sp.Eq(y, tau), own[0], dict=False)
        if len(sols) != 1:
            raise ModelError(f"{model.source}: the torque {y} of actuator '{joint.actuator}' has "
                             f"{len(sols)} solutions for {own[0]}; the motor law needs one")
        inputs.append(own[0])
        torque.append(y)
        solved.append(sp.expand(sols[0]))
    return MotorLaw(taus, ws, tuple(inputs), sp.Matrix(torque), sp.Matrix(solved))


def model_hash(model_path: str | Path | None) -> str:
    from dd2lm_sim.bondgraph.model import DEFAULT_MODEL_FILE
    path = Path(model_path) if model_path is not None else DEFAULT_MODEL_FILE
    return hashlib.sha256(path.read_bytes()).hexdigest()


#: every form a model file gives (torque and rigid_inverse: actuators and friction cut;
#: *_frictionless: the joints' friction elements cut, the model getgains.m linearises)
FORM_BUILDERS = {
    "forward": forward_form,
    "observer": observer_form,
    "forward_frictionless": lambda model: forward_form(remove_friction(model)),
    "observer_frictionless": lambda model: observer_form(remove_friction(model)),
    "inverse": inverse_form,
    "torque": lambda model: torque_form(model, friction=False),
    "rigid_inverse": lambda model: inverse_form(model, friction=False),
}


@lru_cache(maxsize=32)
def _form_cached(path: str, digest: str, name: str) -> Form:
    return FORM_BUILDERS[name](load_model(path))


def model_form(name: str, model_path: str | Path | None = None) -> Form:
    """One form of a model file (default: the DD2lm), cached by the file's hash."""
    from dd2lm_sim.bondgraph.model import DEFAULT_MODEL_FILE
    if name not in FORM_BUILDERS:
        raise ModelError(f"unknown form '{name}'; choose one of {', '.join(FORM_BUILDERS)}")
    path = str(Path(model_path) if model_path is not None else DEFAULT_MODEL_FILE)
    return _form_cached(path, model_hash(path), name)


class _Forms(Mapping):
    """The forms of one model file, each derived on first access."""

    def __init__(self, model_path):
        self.model_path = model_path

    def __getitem__(self, name: str) -> Form:
        if name not in FORM_BUILDERS:
            raise KeyError(name)
        return model_form(name, self.model_path)

    def __iter__(self):
        return iter(FORM_BUILDERS)

    def __len__(self) -> int:
        return len(FORM_BUILDERS)


def dd2lm_forms(model_path: str | Path | None = None) -> Mapping[str, Form]:
    """The forms of a model file (default: the DD2lm), derived on access and cached by hash.

    Keys: forward, observer, inverse (with the file's friction), torque and
    rigid_inverse (actuators and friction cut: the rigid body alone).
    """
    return _Forms(model_path)
