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

from dd2lm_sim.bondgraph.equations import derive, derive_causal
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
    #: causal mode (:data:`MODES`): E, rhs, y, z, dae and xdot are over these steps
    #: (:mod:`causal`); F and G are not formed; joint_angles/velocities are expanded
    steps: tuple[tuple[sp.Symbol, sp.Expr], ...] = ()
    xdot: sp.Matrix | None = None              # causal mode: ẋ = E⁻¹·rhs over the steps

    @property
    def mode(self) -> str:
        """``expanded`` (every entry one expression) or ``causal`` (over :attr:`steps`)."""
        return "causal" if self.steps else "expanded"


#: how a form's expressions are built: ``expanded`` substitutes every bond variable (one
#: expression per entry, reduced exactly: the DD2lm's code); ``causal`` keeps each bond
#: variable as a step, evaluated in causal order (cost linear in the bonds; :mod:`causal`)
MODES = ("expanded", "causal")


def _joint_outputs(model: BondGraph) -> BondGraph:
    outs = dict(model.outputs)
    for i, j in enumerate(model.joints, start=1):
        outs[f"_q{i}"] = sp.Symbol(j.angle)
        outs[f"_v{i}"] = sp.Symbol(j.velocity)
    return model.replace(outputs=outs)


def state_space_form(model: BondGraph, name: str, observer_inputs=(), mode: str = "expanded") -> Form:
    """Constrained-state form of ``model`` with its outputs and joint maps."""
    if _check_mode(mode) == "causal":
        return _causal_state_space_form(model, name, observer_inputs)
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


def _check_mode(mode: str) -> str:
    if mode not in MODES:
        raise ModelError(f"code mode '{mode}' is unknown; choose one of {', '.join(MODES)}")
    return mode


def _causal_state_space_form(model: BondGraph, name: str, observer_inputs) -> Form:
    """:func:`state_space_form` in causal order: E = I − F·G column by column, each
    column one forward pass (G·e_j, then F times it), the rest of ẋ by elimination."""
    from dd2lm_sim.bondgraph.causal import Program, expand

    dae = derive_causal(_joint_outputs(model))
    program = Program(dae.steps)
    if program.inputs_of(dae.y) & set(dae.dz):
        raise ModelError(f"{model.source}: outputs depend on ż; use the inverse form")
    n = len(dae.states)
    no_dz = program.substitute({d: 0 for d in dae.dz}, list(dae.dae))
    rhs = dae.dae.xreplace(no_dz)
    if dae.dz and program.inputs_of(dae.z) & set(dae.inputs):
        raise ModelError(f"{model.source}: a derivative-causality element depends on an input; "
                         "the causal code mode does not handle it (use the expanded mode)")

    def F_G(direction):
        """F·G·direction (direction: state → value), two forward passes: G = ∂z/∂x, F = ∂ẋ/∂ż."""
        if not dae.dz:
            return [sp.S.Zero] * n
        g = program.tangent(direction, list(dae.z))
        out = program.tangent(dict(zip(dae.dz, g)), list(dae.dae))
        if program.inputs_of(out) & set(dae.dz):
            raise ModelError("state derivatives are nonlinear in the constrained-state "
                             "derivatives ż; no constrained-state form exists")
        return out
    E = sp.eye(n)
    for j, s in enumerate(dae.states):
        column = F_G({s: 1})
        for i in range(n):
            E[i, j] = program.assign((1 if i == j else 0) - column[i])
    xdot = _causal_xdot(program, E, rhs, F_G, dae.states)
    nj = len(model.joints)
    row = {o: i for i, o in enumerate(dae.outputs)}

    def pick(names):
        return sp.Matrix([dae.y[row[o]] for o in names]) if names else sp.zeros(0, 1)
    qn, vn = [f"_q{i}" for i in range(1, nj + 1)], [f"_v{i}" for i in range(1, nj + 1)]
    q, v = (sp.Matrix(expand(program.steps, list(pick(o)))) if o else sp.zeros(0, 1) for o in (qn, vn))
    outputs = tuple(o for o in dae.outputs if o not in set(qn + vn))
    return Form(name, dae.states, dae.inputs, model.parameter_symbols(), outputs, E, rhs,
                pick(outputs), dae.nonstates, dae.z, sp.zeros(0, 0), sp.zeros(0, 0), dae.dae,
                tuple(sp.Symbol(s) for s in observer_inputs), q, v, tuple(program.steps), xdot)


def _causal_xdot(program, E: sp.Matrix, rhs: sp.Matrix, F_G, states) -> sp.Matrix:
    """ẋ = E⁻¹·rhs: unit rows of E directly, the rest by elimination (:meth:`Program.solve`)
    after the unit rows' part, −E[rest, unit]·rhs[unit] = F·G·rhs[unit], in one pass."""
    n = E.rows
    unit = [i for i in range(n) if all(E[i, j] == (1 if i == j else 0) for j in range(n))]
    rest = [i for i in range(n) if i not in unit]
    xdot = sp.zeros(n, 1)
    for i in unit:
        xdot[i] = rhs[i]
    if rest:
        coupled = F_G({states[j]: rhs[j] for j in unit})
        known = sp.Matrix([program.assign(rhs[i] + coupled[i]) for i in rest])
        for i, value in zip(rest, program.solve(E.extract(rest, rest), known)):
            xdot[i] = value
    return xdot


def forward_form(model: BondGraph, mode: str = "expanded") -> Form:
    """The model as given (for the DD2lm: motor voltages in, eq 2.46-2.55)."""
    return state_space_form(model, "forward", mode=mode)


def torque_form(model: BondGraph, friction: bool = True, mode: str = "expanded") -> Form:
    """Joint torques ``tau1..`` in place of the actuators (rigid body, optional friction)."""
    names = [f"tau{i}" for i in range(1, len(model.joints) + 1)]
    cut, _ = replace_actuators(model, "Se", names, friction)
    return state_space_form(cut, "torque", mode=mode)


def observer_form(model: BondGraph, mode: str = "expanded") -> Form:
    """Karnopp observer (§5.2.1, figure 5.3): one input ``l_<state>`` per state."""
    obs, names = add_observer_inputs(model)
    return state_space_form(obs, "observer", names, mode=mode)


def _causal_inverse_form(model, cut, bonds, ws) -> Form:
    """:func:`inverse_form` in causal order: ż in one forward pass along Ẋ, then the efforts."""
    from dd2lm_sim.bondgraph.causal import Program

    nj = len(model.joints)
    dae = derive_causal(cut, bond_outputs={f"tau{i + 1}": ("e", b) for i, b in enumerate(bonds)})
    wsyms = [sp.Symbol(w) for w in ws]
    if set(dae.inputs) != set(wsyms):
        raise ModelError(f"{model.source}: the inverse form allows no inputs besides the "
                         f"joints' actuators, found {', '.join(map(str, dae.inputs))}")
    program = Program(dae.steps)
    if program.inputs_of(dae.dae) & set(dae.dz):
        raise ModelError(f"{model.source}: joint angles depend on ż; no inverse form")
    acc = [sp.Symbol(f"a{i}") for i in range(1, nj + 1)]
    X = list(dae.states) + wsyms
    Xdot = sp.Matrix(list(dae.dae) + acc)
    zdot = program.tangent(dict(zip(X, Xdot)), list(dae.z))
    y = dae.y.xreplace(program.substitute(dict(zip(dae.dz, zdot)), list(dae.y)))
    angles = sp.Matrix([sp.Symbol(j.angle) for j in model.joints])
    return Form("inverse", tuple(X), tuple(acc), model.parameter_symbols(), dae.outputs,
                sp.eye(len(X)), Xdot, y, dae.nonstates, dae.z, sp.zeros(0, 0), sp.zeros(0, 0),
                Xdot, (), angles, sp.Matrix(wsyms), tuple(program.steps))


def inverse_form(model: BondGraph, friction: bool = True, mode: str = "expanded") -> Form:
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
    if _check_mode(mode) == "causal":
        return _causal_inverse_form(model, cut, bonds, ws)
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
#: (each builder takes the model and the code mode, :data:`MODES`)
FORM_BUILDERS = {
    "forward": lambda model, mode="expanded": forward_form(model, mode),
    "observer": lambda model, mode="expanded": observer_form(model, mode),
    "forward_frictionless": lambda model, mode="expanded": forward_form(remove_friction(model), mode),
    "observer_frictionless": lambda model, mode="expanded": observer_form(remove_friction(model), mode),
    "inverse": lambda model, mode="expanded": inverse_form(model, mode=mode),
    "torque": lambda model, mode="expanded": torque_form(model, friction=False, mode=mode),
    "rigid_inverse": lambda model, mode="expanded": inverse_form(model, friction=False, mode=mode),
}


@lru_cache(maxsize=32)
def _form_cached(path: str, digest: str, name: str, mode: str) -> Form:
    return FORM_BUILDERS[name](load_model(path), mode)


def model_form(name: str, model_path: str | Path | None = None, mode: str = "expanded") -> Form:
    """One form of a model file (default: the DD2lm) in code mode ``mode``, cached by the file's hash."""
    from dd2lm_sim.bondgraph.model import DEFAULT_MODEL_FILE
    if name not in FORM_BUILDERS:
        raise ModelError(f"unknown form '{name}'; choose one of {', '.join(FORM_BUILDERS)}")
    path = str(Path(model_path) if model_path is not None else DEFAULT_MODEL_FILE)
    return _form_cached(path, model_hash(path), name, _check_mode(mode))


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
