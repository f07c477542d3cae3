"""The one way forms are evaluated: their generated, cached modules (no sympy once cached).

:func:`load_form` returns a :class:`NumericForm` of one form of a model file
with the parameters bound: numpy-friendly ``E``, ``rhs``, ``y``, ``xdot``,
joint velocities and accelerations, and the generated plain-float functions
themselves (``fns``, the hot loops' path). The module is the code
generator's (:mod:`codegen_python`) for the form plus the Jacobian ∂v/∂x of
the joint velocities, x(q, v), the rigid inverse model's ``mass_bias``, the
inverse model's motor law (``motor_voltages``, ``motor_torques``, derived
from the file's actuator sub-graphs) and the forward model's linearisation,
cached like every generated module
(:mod:`cache`). The first call for a model file derives the form (sympy);
later calls, in any process, only load the stored module.
"""
from __future__ import annotations

import dataclasses
import types
from functools import lru_cache
from pathlib import Path
from typing import Mapping

import numpy as np

from dd2lm_sim.bondgraph import cache
from dd2lm_sim.params import bind_values
from dd2lm_sim.paths import config_dir

#: same file as model.DEFAULT_MODEL_FILE (not imported from there: model.py needs sympy)
DEFAULT_MODEL_FILE = config_dir() / "models" / "dd2lm.yaml"


def model_bytes(model: str | Path | None) -> tuple[Path, bytes]:
    """The model file's path and content; a missing file is a clear ValueError."""
    path = Path(model) if model is not None else DEFAULT_MODEL_FILE
    try:
        return path, path.read_bytes()
    except OSError as exc:
        raise ValueError(f"cannot read bond-graph model file {path}: {exc.strerror}") from None


def parameter_values(module: types.ModuleType, params=None,
                     overrides: Mapping[str, float] | None = None) -> dict[str, float]:
    """Values of the module's PARAMETERS from a :class:`dd2lm_sim.params.Params` and overrides.

    A parameter bound to ``group.key`` reads that field of ``params``
    (default: ``load_params()``); a number in the model file is used as is;
    ``overrides`` (model parameter name -> value) apply last.
    """
    return bind_values({name: module.PARAMETER_SOURCES.get(name) for name in module.PARAMETERS},
                       params, overrides)

VARIANT = ("numeric: + joint_velocity_jacobian, state_from_joint, rigid_inverse mass_bias, "
           "inverse motor_voltages/motor_torques, forward jacobians")


#: models with more joints than this get the causal-order code (:data:`forms.MODES`) unless a
#: mode is asked for: the DD2lm and arms of up to three links keep the expanded code
CAUSAL_ABOVE_JOINTS = 3


def joint_names(content: bytes) -> tuple[str, ...]:
    """The joints' names of a model file's content: each ``joints:`` entry's ``name``, else
    ``joint1``, ``joint2``, ... (read without sympy; the model loader checks the file)."""
    return tuple(str(j.get("name") or f"joint{i}") if isinstance(j, dict) else f"joint{i}"
                 for i, j in enumerate(_joint_entries(content), 1))


def code_mode(content: bytes, mode: str | None = None) -> str:
    """The code mode of a model file's forms: ``mode`` if given, else by its number of joints."""
    if mode is not None:
        if mode not in ("expanded", "causal"):
            raise ValueError(f"code mode '{mode}' is unknown; choose expanded or causal")
        return mode
    return "causal" if len(_joint_entries(content)) > CAUSAL_ABOVE_JOINTS else "expanded"


@lru_cache(maxsize=16)
def _joint_entries(content: bytes) -> tuple:
    """The ``joints:`` entries of a model file's content, parsed once per content (empty
    for a malformed file: the model loader reports it)."""
    import yaml

    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    try:
        joints = (yaml.load(content, Loader=loader) or {}).get("joints") or ()
    except (yaml.YAMLError, AttributeError):
        joints = ()
    return tuple(joints)


def _source(form_name: str, path: Path, key: str, mode: str = "expanded", arrays: bool = False) -> str:
    from dd2lm_sim.bondgraph.codegen_forms import expression_set
    from dd2lm_sim.bondgraph.codegen_python import generate_module
    from dd2lm_sim.bondgraph.exprset import Function
    from dd2lm_sim.bondgraph.forms import model_form, torque_driven
    from dd2lm_sim.bondgraph.model import load_model

    form = model_form(form_name, path, mode)
    model = load_model(path)
    exprs = expression_set(form, model.parameters, model.name)
    if form.joint_velocities.rows:
        extra = [Function("joint_velocity_jacobian", ("x",),
                          form.joint_velocities.jacobian(form.states),
                          "Jacobian of the joint velocities with respect to the states")]
        vectors = dict(exprs.vectors)
        inverse_map = _state_from_joint(form)
        if inverse_map is not None:
            (qs, vs), X = inverse_map
            vectors.update(q=qs, v=vs)
            extra.append(Function("state_from_joint", ("q", "v"), X,
                                  "states x for joint angles q [rad] and velocities v [rad/s]"))
        if form_name == "rigid_inverse":
            extra.append(_causal_mass_bias(form) if form.mode == "causal" else _mass_bias(form))
        if form_name == "inverse" and not torque_driven(model):   # torque inputs: no motor law
            law_vectors, law_functions = _motor_law(model, form)
            vectors.update(law_vectors)
            extra += law_functions
        if form.name == "forward":
            extra += _causal_jacobians(form) if form.mode == "causal" else _jacobians(form)
        exprs = dataclasses.replace(exprs, vectors=vectors, functions=exprs.functions + tuple(extra))
    return generate_module(exprs, key, arrays=arrays)


def _jacobians(form):
    """``jacobian_A/B/C/D(x, u)``: ∂rhs/∂x, ∂rhs/∂u, ∂y/∂x, ∂y/∂u, exactly as
    :func:`dd2lm_sim.bondgraph.linearise.linearise` forms them (eq 5.16-5.20),
    so a linearisation needs no sympy at run time."""
    from dd2lm_sim.bondgraph.exprset import Function
    from dd2lm_sim.bondgraph.linearise import _smooth_part

    parts = {"A": (form.rhs, form.states), "B": (form.rhs, form.inputs),
             "C": (form.y, form.states), "D": (form.y, form.inputs)}
    return [Function(f"jacobian_{k}", ("x", "u"), _smooth_part(f.jacobian(v)),
                     f"linearisation matrix {k} (eq 5.16-5.20)") for k, (f, v) in parts.items()]


def _causal_jacobians(form):
    """:func:`_jacobians` of a causal-mode form: one forward pass over its steps per column."""
    import sympy as sp

    from dd2lm_sim.bondgraph.causal import Program
    from dd2lm_sim.bondgraph.exprset import Function

    program = Program(form.steps, prefix="_j")
    parts = {"A": (form.rhs, form.states), "B": (form.rhs, form.inputs),
             "C": (form.y, form.states), "D": (form.y, form.inputs)}
    out = []
    for k, (f, v) in parts.items():
        columns = [program.tangent({s: 1}, list(f), smooth=True) for s in v]
        J = sp.Matrix([[col[i] for col in columns] for i in range(f.rows)]) if v else sp.zeros(f.rows, 0)
        out.append(Function(f"jacobian_{k}", ("x", "u"), J, f"linearisation matrix {k} (eq 5.16-5.20)",
                            steps=program.needed(J)))
    return out


def _causal_mass_bias(form):
    """:func:`_mass_bias` of a causal-mode form: M column by column (one forward pass along
    each acceleration) and c = y(a = 0), over the form's steps."""
    import sympy as sp

    from dd2lm_sim.bondgraph.causal import Program
    from dd2lm_sim.bondgraph.exprset import Function

    program = Program(form.steps, prefix="_m")
    columns = [program.tangent({a: 1}, list(form.y)) for a in form.inputs]
    n = len(form.inputs)
    upper = [columns[j][i] for i in range(n) for j in range(i, n)]
    if program.inputs_of(upper) & set(form.inputs):
        raise ValueError(f"{form.name}: outputs are not linear in the accelerations")
    c = form.y.xreplace(program.substitute({a: 0 for a in form.inputs}, list(form.y)))
    out = sp.Matrix(upper + list(c))
    return Function("mass_bias", ("x",), out,
                    "upper triangle of M(q) by rows, then c(q, v) [kg*m^2, N*m]", steps=program.needed(out))


def _motor_law(model, form):
    """``motor_voltages(x, tau)``: the actuators' inputs (motor volts) for joint torques tau
    at the inverse form's state x (its joint velocities w), and ``motor_torques(x, volts)``,
    the other way, both from the file's actuator sub-graphs (:func:`forms.motor_law`)."""
    from dd2lm_sim.bondgraph.exprset import Function
    from dd2lm_sim.bondgraph.forms import motor_law

    law = motor_law(model)
    missing = set(law.velocities) - set(form.states)
    if missing:
        raise ValueError(f"{form.name}: joint velocities {sorted(map(str, missing))} are not states")
    return ({"tau": law.torques, "volts": law.inputs},
            [Function("motor_voltages", ("x", "tau"), law.input,
                      "actuator inputs (motor voltages [V]) for joint torques tau [N*m]", labels=tuple(
                          s.name for s in law.inputs)),
             Function("motor_torques", ("x", "volts"), law.torque,
                      "joint torques [N*m] of the actuators for their inputs (motor voltages [V])")])


def _mass_bias(form):
    """``mass_bias(x)``: M(q)'s upper triangle row by row, then c(q, v), of y = M(q)·a + c(q, v).

    The rigid inverse model is linear in the accelerations a (its inputs), so
    M = ∂y/∂a and c = y(a = 0) exactly; for two joints the result is
    (M11, M12, M22, c1, c2) [kg·m², N·m], what the plant's hot path needs in one call.
    """
    import sympy as sp

    from dd2lm_sim.bondgraph.exprset import Function
    from dd2lm_sim.bondgraph.trig_reduce import reduce_trig

    M = form.y.jacobian(form.inputs).applyfunc(reduce_trig)
    if M.free_symbols & set(form.inputs):
        raise ValueError(f"{form.name}: outputs are not linear in the accelerations")
    c = form.y.xreplace({a: 0 for a in form.inputs}).applyfunc(reduce_trig)
    n = M.rows
    upper = [M[i, j] for i in range(n) for j in range(i, n)]
    return Function("mass_bias", ("x",), sp.Matrix(upper + list(c)),
                    "upper triangle of M(q) by rows, then c(q, v) [kg*m^2, N*m]")


def _state_from_joint(form):
    """x(q, v) solved symbolically, if the joint velocities are linear in the other states."""
    import sympy as sp

    nj = form.joint_velocities.rows
    qs = tuple(sp.Symbol(f"q_joint{i}") for i in range(1, nj + 1))
    vs = tuple(sp.Symbol(f"v_joint{i}") for i in range(1, nj + 1))
    angles = list(form.joint_angles)
    others = [s for s in form.states if s not in angles]
    if len(others) != nj:
        return None
    V = form.joint_velocities.xreplace(dict(zip(angles, qs)))
    J = V.jacobian(others)
    if J.free_symbols & set(others) or J.det() == 0:
        return None
    V0 = V.xreplace({s: 0 for s in others})
    solved = dict(zip(others, J.LUsolve(sp.Matrix(vs) - V0)))
    solved.update(zip(angles, qs))
    return (qs, vs), sp.Matrix([solved[s] for s in form.states])


def generated_form_module(form_name: str, model_path=None, directory: Path | None = None,
                          mode: str | None = None, arrays: bool = False):
    """The cached module of ``form_name`` (a key of :data:`~dd2lm_sim.bondgraph.forms.FORM_BUILDERS`)
    in code mode ``mode`` (default: :func:`code_mode` of the file); ``arrays``: its numpy
    variant (the same expressions over arrays, one call for N arms)."""
    path, content = model_bytes(model_path)
    mode = code_mode(content, mode)
    variant = VARIANT if mode == "expanded" else f"{VARIANT}; mode {mode}"
    entry = f"{form_name}-arrays" if arrays else form_name
    return cache.cached_module(content, entry, lambda key: _source(form_name, path, key, mode, arrays),
                               variant=variant, directory=directory)


def _floats(v) -> list:
    """A vector as a list of Python floats (the generated code's fast input)."""
    return np.asarray(v, float).tolist()


class NumericForm:
    """A bound generated form; x states, u inputs as in ``state_names``/``input_names``."""

    def __init__(self, module, values: dict[str, float], joint_names: tuple[str, ...] = ()):
        self.module = module
        self.name = module.FORM
        self.values = values
        self.fns = module.bind(values)
        self.state_names = tuple(module.VECTORS["x"])
        self.input_names = tuple(module.VECTORS.get("u", ()))
        self.output_names = tuple(module.LABELS.get("y", ()))
        #: the model file's joints (names from its ``joints:`` entries)
        self.joint_names = tuple(joint_names)
        self.n_joints = len(self.joint_names)
        self._E_needs_u = module.FUNCTIONS["E"] == ("x", "u")
        self._explicit = "xdot" in module.FUNCTIONS
        n = len(self.state_names)
        if "joint_angles" in module.FUNCTIONS:   # joint angles are states: find which
            probe = self.fns.joint_angles(tuple(float(i) for i in range(1, n + 1)))
            self.angle_index = tuple(int(round(a)) - 1 for a in probe)
        else:
            self.angle_index = ()

    def E(self, x, u=None) -> np.ndarray:
        if self._E_needs_u:
            return np.array(self.fns.E(_floats(x), _floats(u)))
        return np.array(self.fns.E(_floats(x)))

    def rhs(self, x, u) -> np.ndarray:
        return np.array(self.fns.rhs(_floats(x), _floats(u)))

    def y(self, x, u) -> np.ndarray:
        return np.array(self.fns.y(_floats(x), _floats(u)))

    def xdot(self, x, u) -> np.ndarray:
        """ẋ = E(x)⁻¹·rhs(x, u) (generated explicitly when E allows, else solved)."""
        x, u = _floats(x), _floats(u)
        if self._explicit:
            return np.array(self.fns.xdot(x, u))
        E = self.fns.E(x, u) if self._E_needs_u else self.fns.E(x)
        return np.linalg.solve(E, self.fns.rhs(x, u))

    def joint_velocity(self, x) -> np.ndarray:
        return np.array(self.fns.joint_velocities(_floats(x)))

    def joint_velocity_jacobian(self, x) -> np.ndarray:
        return np.array(self.fns.joint_velocity_jacobian(_floats(x)))

    def joint_acceleration(self, x, u) -> np.ndarray:
        """Joint accelerations [rad/s²]: the joint velocities differentiated along ẋ."""
        return self.joint_velocity_jacobian(x) @ self.xdot(x, u)


class JointMap:
    """Between joint angles/velocities (q, v) and the states x of a form.

    ``form`` is a :class:`NumericForm` (or anything with its ``state_names``,
    ``angle_index``, ``joint_velocity`` and ``joint_velocity_jacobian``).
    """

    def __init__(self, form):
        self.form = form
        self.angle_idx = list(form.angle_index)
        self.other_idx = [i for i in range(len(form.state_names)) if i not in self.angle_idx]
        if len(self.other_idx) != len(self.angle_idx):
            raise ValueError(f"{form.name}: need one momentum state per joint to map "
                             f"joint velocities to states, have {len(self.other_idx)}")

    def state(self, q, v) -> np.ndarray:
        """States x for joint angles q [rad] and velocities v [rad/s]."""
        direct = getattr(getattr(self.form, "fns", None), "state_from_joint", None)
        if direct is not None:
            return np.array(direct(_floats(q), _floats(v)))
        x = np.zeros(len(self.form.state_names))
        x[self.angle_idx] = q
        J = self.form.joint_velocity_jacobian(x)[:, self.other_idx]
        x[self.other_idx] = np.linalg.solve(J, np.asarray(v, float) - self.form.joint_velocity(x))
        return x

    def joint(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles [rad] and velocities [rad/s] of states x."""
        x = np.asarray(x, float)
        return x[self.angle_idx].copy(), self.form.joint_velocity(x)


def load_form(form_name: str, params=None, model_path=None, overrides=None,
              directory: Path | None = None, mode: str | None = None) -> NumericForm:
    """``form_name`` (forward, torque, observer, inverse, rigid_inverse, forward_frictionless,
    observer_frictionless) of a model file
    (default: the DD2lm) with ``params`` bound (default: ``load_params()``), then
    ``overrides`` by model parameter name; ``directory``: the cache (default: cache_dir());
    ``mode``: ``expanded`` or ``causal`` code (default: causal above
    :data:`CAUSAL_ABOVE_JOINTS` joints)."""
    module = generated_form_module(form_name, model_path, directory, mode)
    return NumericForm(module, parameter_values(module, params, overrides),
                       joint_names(model_bytes(model_path)[1]))


def load_array_functions(form_name: str, params_list, model_path=None, directory: Path | None = None):
    """The array functions (``Bound`` of the numpy module) of ``form_name`` for N arms at once:
    parameter ``j`` of the generated code is the array of arm ``i``'s value ``i`` from
    ``params_list`` (a sequence of :class:`~dd2lm_sim.params.Params`; one entry binds plain
    floats, broadcast over any N states). Every input vector element is an array of N values."""
    module = generated_form_module(form_name, model_path, directory, arrays=True)
    per_arm = [parameter_values(module, p) for p in params_list]
    if not per_arm:
        raise ValueError("params_list is empty: give the parameters of at least one arm")
    if len(per_arm) == 1:
        return module.bind(per_arm[0])
    return module.bind({n: np.array([v[n] for v in per_arm]) for n in module.PARAMETERS})
