"""Turn a derived :class:`~dd2lm_sim.bondgraph.forms.Form` into an :class:`ExpressionSet`.

Every form becomes the same functions over the state ``x`` and input ``u``:
``E(x)`` and ``rhs(x, u)`` with E(x)·ẋ = rhs(x, u) (constrained-state form),
``y(x, u)`` the outputs in ``form.outputs`` order, ``z(x)`` the storage
variables in derivative causality (``form.nonstates``), and, when the model
has joints, ``joint_angles(x)`` and ``joint_velocities(x)``. When E(x) is the
identity except for at most :data:`MAX_SOLVED_BLOCK` rows, ``xdot(x, u)``
gives ẋ = E⁻¹·rhs explicitly (the unit rows directly, the rest by a
symbolic LU solve of that block), so a simulation step needs no matrix solve.
A form in causal mode (``form.steps``) gives the same functions, each with the
causal-order steps it needs and its own ``xdot`` (any size of E's block).
"""
from __future__ import annotations

from typing import Mapping

import sympy as sp

from dd2lm_sim.bondgraph.causal import Program
from dd2lm_sim.bondgraph.exprset import ExpressionSet, Function
from dd2lm_sim.bondgraph.trig_reduce import reduce_trig

MAX_SOLVED_BLOCK = 3

#: what each form's input vector holds (for documentation)
INPUT_DOCS = {
    "forward": "motor voltages [V]",
    "torque": "joint torques [N*m]",
    "observer": "motor voltages [V], then one observer input per state",
    "inverse": "joint accelerations [rad/s^2]",
    "rigid_inverse": "joint accelerations [rad/s^2]",
}


def expression_set(form, parameter_sources: Mapping[str, str | float] | None = None,
                   model_name: str = "", simplify: bool = True, xdot: bool = True) -> ExpressionSet:
    """The functions of ``form``; ``parameter_sources`` is the model file's ``parameters:`` map.

    ``simplify`` applies :func:`reduce_trig` to every entry (exact; keeps an
    entry as derived unless the reduced one is shorter); ``xdot=False``
    leaves out the explicit ẋ (long, so documents omit it).
    """
    causal = form.mode == "causal"
    tidy = (lambda m: m.applyfunc(reduce_trig)) if simplify and not causal else (lambda m: m)
    steps = (lambda m: program.needed(m)) if causal else (lambda m: ())
    program = Program(form.steps)
    state_args = ("x", "u") if program.inputs_of(form.E) & set(form.inputs) else ("x",)
    functions = [
        Function("E", state_args, tidy(form.E), "E(x) of the constrained-state form E(x)*xdot = rhs(x, u)",
                 latex="E", steps=steps(form.E)),
        Function("rhs", ("x", "u"), tidy(form.rhs), "right-hand side rhs(x, u) of E(x)*xdot = rhs",
                 latex=r"\left(E\dot{x}\right)", steps=steps(form.rhs)),
        Function("y", ("x", "u"), tidy(form.y), "outputs " + ", ".join(form.outputs),
                 labels=tuple(form.outputs), latex="y", steps=steps(form.y)),
    ]
    if not xdot:
        explicit = None
    elif form.xdot is not None:
        explicit = form.xdot
    else:
        explicit = explicit_xdot(functions[0].expr, functions[1].expr)
    if explicit is not None:
        functions.append(Function("xdot", ("x", "u"), explicit, "state derivative xdot = E(x)^-1 rhs(x, u)",
                                  latex=r"\dot{x}", steps=steps(explicit)))
    if form.z.rows:
        z_args = ("x", "u") if program.inputs_of(form.z) & set(form.inputs) else ("x",)
        functions.append(Function("z", z_args, tidy(form.z), "storage in derivative causality z(x)",
                                  labels=tuple(s.name for s in form.nonstates), latex="z",
                                  steps=steps(form.z)))
    if form.joint_angles.rows:
        functions.append(Function("joint_angles", ("x",), tidy(form.joint_angles),
                                  "joint angles q(x) [rad]", latex="q"))
    if form.joint_velocities.rows:
        functions.append(Function("joint_velocities", ("x",), tidy(form.joint_velocities),
                                  "joint velocities v(x) [rad/s]", latex=r"\dot{q}"))
    title = f"{model_name} {form.name} form".strip()
    doc = (f"States x = ({', '.join(s.name for s in form.states)}); "
           f"inputs u = ({', '.join(s.name for s in form.inputs)}): {INPUT_DOCS.get(form.name, 'inputs')}.")
    sources = {k: v for k, v in (parameter_sources or {}).items()
               if k in {s.name for s in form.parameters}}
    return ExpressionSet(title, {"x": form.states, "u": form.inputs}, form.parameters,
                         tuple(functions), doc=doc, parameter_sources=sources)


def explicit_xdot(E: sp.Matrix, rhs: sp.Matrix) -> sp.Matrix | None:
    """E⁻¹·rhs by block elimination, or None if more than MAX_SOLVED_BLOCK rows are not unit rows."""
    n = E.rows
    unit = [i for i in range(n) if all(E[i, j] == (1 if i == j else 0) for j in range(n))]
    rest = [i for i in range(n) if i not in unit]
    if len(rest) > MAX_SOLVED_BLOCK:
        return None
    xdot = sp.zeros(n, 1)
    for i in unit:
        xdot[i] = rhs[i]
    if rest:
        block = E.extract(rest, rest)
        known = rhs.extract(rest, [0]) - E.extract(rest, unit) * rhs.extract(unit, [0])
        for i, value in zip(rest, block.LUsolve(known)):
            xdot[i] = value
    return xdot


def derive_expression_set(form: str, path=None, simplify: bool = True, xdot: bool = True) -> ExpressionSet:
    """The :class:`ExpressionSet` of ``form`` of a model file (default: the DD2lm), as
    ``dd2lm derive`` emits it; see :func:`expression_set`."""
    from dd2lm_sim.bondgraph.forms import model_form
    from dd2lm_sim.bondgraph.model import DEFAULT_MODEL_FILE, load_model

    path = path if path is not None else DEFAULT_MODEL_FILE
    derived = model_form(form, path)
    model = load_model(path)
    return expression_set(derived, model.parameters, model.name, simplify=simplify, xdot=xdot)
