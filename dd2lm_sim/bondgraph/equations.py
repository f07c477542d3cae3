"""Equations of a causally complete bond graph (eq 2.31-2.55, 5.11-5.15).

Every bond has an effort and a flow; causality says which end computes
each. The assignments are ordered by dependency (strongly connected
components); a component with more than one variable is an algebraic loop
and is solved jointly with sympy. Results:

* the differential-algebraic form ẋ = dae(x, u, ż), z = Z(x), y = h(x, u, ż);
* the constrained-state form E(x)·ẋ = rhs(x, u), E = I − F·G with
  F = ∂ẋ/∂ż and G = ∂z/∂x (MTT's rda2rcs).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.utilities.iterables import strongly_connected_components

from dd2lm_sim.bondgraph.causality import Causality, assign_causality
from dd2lm_sim.bondgraph.model import JUNCTIONS, BondGraph, ModelError


@dataclass(frozen=True)
class Dae:
    """Differential-algebraic equations of a bond graph."""
    states: tuple[sp.Symbol, ...]        # x: integral-causality C/I (q or p)
    nonstates: tuple[sp.Symbol, ...]     # z: derivative-causality C/I
    dz: tuple[sp.Symbol, ...]            # symbols standing for ż
    inputs: tuple[sp.Symbol, ...]        # u: source inputs
    dae: sp.Matrix                       # ẋ in x, u, ż
    z: sp.Matrix                         # z in x, u
    outputs: tuple[str, ...]
    y: sp.Matrix                         # outputs in x, u, ż
    loops: tuple[tuple[str, ...], ...]   # algebraic loops (bond variables solved jointly)
    causality: Causality

    def constrained(self) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
        """(E, rhs, F, G) with E·ẋ = rhs (eq 2.46, 5.15)."""
        n = len(self.states)
        if not self.dz:
            return sp.eye(n), self.dae, sp.zeros(n, 0), sp.zeros(0, n)
        F = self.dae.jacobian(self.dz)
        if F.free_symbols & set(self.dz):
            raise ModelError("state derivatives are nonlinear in the constrained-state "
                             "derivatives ż; no constrained-state form exists")
        if self.z.free_symbols & set(self.inputs) and not (
                F * self.z.jacobian(self.inputs)).is_zero_matrix:
            raise ModelError("a derivative-causality element depends on an input and feeds "
                             "back into the states; this needs input derivatives")
        G = self.z.jacobian(self.states)
        rhs = self.dae.xreplace({d: 0 for d in self.dz})
        return sp.eye(n) - F * G, rhs, F, G


def _solve_law(law: sp.Eq, target: sp.Symbol, given: dict, where: str, linear: bool = False) -> sp.Expr:
    """``target`` from the law ``lhs = rhs`` with ``given`` substituted; sympy inverts if needed.

    ``linear``: a law linear in ``target`` is inverted directly (no ``solve``).
    """
    if law.lhs == target and not law.rhs.has(target):
        return law.rhs.xreplace(given)
    eq = law.lhs.xreplace(given) - law.rhs.xreplace(given)
    if linear:
        slope = sp.diff(eq, target)
        if slope != 0 and not slope.has(target):
            return -eq.xreplace({target: 0}) / slope
    sols = sp.solve(eq, target, dict=False)
    if len(sols) != 1:
        raise ModelError(f"{where}: cannot invert its constitutive law {law} for "
                         f"{target} (this causality needs it; {len(sols)} solutions)")
    return sols[0]


@dataclass
class _Definitions:
    """Each bond variable's assignment from its element's law, before any substitution."""
    cz: Causality
    e: list
    f: list
    defs: dict
    xdot: dict
    zexpr: dict
    states: list
    nonstates: list
    dzs: dict
    inputs: list
    sensed: dict


def _definitions(model: BondGraph, causality: Causality | None, linear: bool = False) -> _Definitions:
    cz = causality or assign_causality(model)
    cause = cz.effort_from
    nb = len(model.bonds)
    e = [sp.Symbol(f"_e{i}") for i in range(nb)]
    f = [sp.Symbol(f"_f{i}") for i in range(nb)]
    defs: dict[sp.Symbol, sp.Expr] = {}
    xdot: dict[str, sp.Expr] = {}
    zexpr: dict[str, sp.Expr] = {}
    states = [sp.Symbol(n) for n in cz.integral]
    nonstates = [sp.Symbol(n) for n in cz.derivative]
    dzs = {n: sp.Symbol(f"dz_{n}") for n in cz.derivative}
    inputs = []
    sym_e, sym_f = sp.Symbol("e"), sp.Symbol("f")
    sensed: dict[str, sp.Expr] = {}

    def define(var, expr):
        defs[var] = expr

    for name, el in model.elements.items():
        ports = model.bonds_of(name)
        where = f"{model.source}: element '{name}'"
        if el.kind in ("Se", "Sf", "SS", "C", "I", "R"):
            (b,) = ports
            i = b.index
            s = 1 if b.head == name else -1           # +1: power flows into the element
            if el.kind == "SS":                       # source-sensor (figure 5.3)
                if el.input is not None:
                    value = sp.Symbol(el.input)
                    inputs.append(value)
                else:
                    value = el.expr
                if cause[i] == name:                   # imposes effort, measures flow in
                    define(e[i], value)
                    sensed[el.output] = s * f[i]
                else:                                  # imposes flow in, measures effort
                    define(f[i], s * value)
                    sensed[el.output] = e[i]
            elif el.kind in ("Se", "Sf"):
                if el.input is not None:
                    value = sp.Symbol(el.input)
                    inputs.append(value)
                else:
                    value = el.expr
                define(e[i] if el.kind == "Se" else f[i], value)
            elif el.kind == "C":
                q = sp.Symbol(name)
                law = el.law if el.law is not None else sp.Eq(sym_e, sp.Symbol("q") / el.expr)
                law = law.xreplace({sp.Symbol("q"): q})
                if cause[i] == name:                   # integral: e = law(q), q̇ = f_in
                    define(e[i], _solve_law(law, sym_e, {}, where, linear))
                    xdot[name] = s * f[i]
                else:                                  # derivative: q = law⁻¹(e), f_in = ż
                    zexpr[name] = _solve_law(law, q, {sym_e: e[i]}, where, linear)
                    define(f[i], s * dzs[name])
            elif el.kind == "I":
                p = sp.Symbol(name)
                law = el.law if el.law is not None else sp.Eq(sym_f, sp.Symbol("p") / el.expr)
                law = law.xreplace({sp.Symbol("p"): p})
                if cause[i] != name:                   # integral: f_in = law(p), ṗ = e
                    define(f[i], s * _solve_law(law, sym_f, {}, where, linear))
                    xdot[name] = e[i]
                else:                                  # derivative: p = law⁻¹(f_in), e = ż
                    zexpr[name] = _solve_law(law, p, {sym_f: s * f[i]}, where, linear)
                    define(e[i], dzs[name])
            else:
                law = el.law if el.law is not None else sp.Eq(sym_e, el.expr * sym_f)
                if cause[i] == name:                   # flow in, effort out
                    define(e[i], _solve_law(law, sym_e, {sym_f: s * f[i]}, where, linear))
                else:
                    define(f[i], s * _solve_law(law, sym_f, {sym_e: e[i]}, where, linear))
        elif el.kind in ("TF", "MTF", "GY", "MGY"):
            a = next(b for b in ports if b.head == name)
            b = next(b for b in ports if b.tail == name)
            n = el.expr
            if el.kind in ("TF", "MTF"):               # f_out = n·f_in, e_in = n·e_out
                if cause[a.index] == name:
                    define(e[a.index], n * e[b.index])
                    define(f[b.index], n * f[a.index])
                else:
                    define(e[b.index], e[a.index] / n)
                    define(f[a.index], f[b.index] / n)
            else:                                      # e_in = n·f_out, e_out = n·f_in
                if cause[a.index] == name:
                    define(e[a.index], n * f[b.index])
                    define(e[b.index], n * f[a.index])
                else:
                    define(f[b.index], e[a.index] / n)
                    define(f[a.index], e[b.index] / n)
        else:
            taps = [b for b in ports if b.active and b.tail == name]
            power = [b for b in ports if b not in taps]
            sign = {b.index: (1 if b.head == name else -1) for b in power}
            if el.kind == "0":
                (k,) = [b for b in power if cause[b.index] != name]
                for b in power:
                    if b is not k:
                        define(e[b.index], e[k.index])
                define(f[k.index], -sp.Add(*[sign[b.index] * f[b.index] for b in power
                                              if b is not k]) / sign[k.index])
                if taps:
                    raise ModelError(f"{where}: active bonds must start at a 1 junction")
            else:
                (k,) = [b for b in power if cause[b.index] == name]
                for b in power + taps:
                    if b is not k:
                        define(f[b.index], f[k.index])
                define(e[k.index], -sp.Add(*[sign[b.index] * e[b.index] for b in power
                                              if b is not k]) / sign[k.index])
    return _Definitions(cz, e, f, defs, xdot, zexpr, states, nonstates, dzs, inputs, sensed)


def derive(model: BondGraph, causality: Causality | None = None,
           bond_outputs: dict[str, tuple[str, int]] | None = None) -> Dae:
    """Derive the DAE of ``model`` (causality from SCAP unless given).

    ``bond_outputs`` adds outputs ``name: ('e' | 'f', bond index)``.
    """
    d = _definitions(model, causality)
    cz, e, f, xdot, zexpr, states, nonstates, dzs, inputs, sensed = (
        d.cz, d.e, d.f, d.xdot, d.zexpr, d.states, d.nonstates, d.dzs, d.inputs, d.sensed)
    resolved, loops = _resolve(d.defs)

    def sub(expr):
        return expr.xreplace({s: resolved[s] for s in expr.free_symbols if s in resolved})

    common = {}
    for name, el in model.elements.items():
        if el.kind in JUNCTIONS:
            b = model.bonds_of(name)[0]
            common[sp.Symbol(name)] = resolved[f[b.index]] if el.kind == "1" else \
                resolved[e[b.index]]
    y = [sub(expr).xreplace(common) for expr in model.outputs.values()]
    y += [sub(expr) for expr in sensed.values()]
    extra = bond_outputs or {}
    y += [resolved[(e if kind == "e" else f)[i]] for kind, i in extra.values()]
    return Dae(tuple(states), tuple(nonstates), tuple(dzs[n] for n in cz.derivative),
               tuple(inputs),
               sp.Matrix([sub(xdot[s.name]) for s in states]),
               sp.Matrix([sub(zexpr[s.name]) for s in nonstates]),
               tuple(model.outputs) + tuple(sensed) + tuple(extra), sp.Matrix(y), loops, cz)


def _resolve(defs: dict[sp.Symbol, sp.Expr]):
    """Substitute definitions in dependency order; solve loops jointly."""
    deps = {v: [s for s in ex.free_symbols if s in defs] for v, ex in defs.items()}
    edges = [(v, w) for v, ws in deps.items() for w in ws]
    resolved: dict[sp.Symbol, sp.Expr] = {}
    loops = []
    for comp in strongly_connected_components((list(defs), edges)):
        if len(comp) == 1 and comp[0] not in deps[comp[0]]:
            v = comp[0]
            ex = defs[v]
            resolved[v] = ex.xreplace({s: resolved[s] for s in ex.free_symbols
                                       if s in resolved})
            continue
        eqs = [v - defs[v].xreplace({s: resolved[s] for s in defs[v].free_symbols
                                     if s in resolved}) for v in comp]
        sol = sp.solve(eqs, comp, dict=True)
        if len(sol) != 1:
            raise ModelError(f"algebraic loop through {', '.join(map(str, comp))} has "
                             f"{len(sol)} solutions")
        resolved.update(sol[0])
        loops.append(tuple(str(v) for v in comp))
    return resolved, tuple(loops)


@dataclass(frozen=True)
class CausalDae:
    """The DAE of :class:`Dae` in causal order: ``dae``, ``z`` and ``y`` are over ``steps``.

    ``steps`` assigns every bond variable (``_e<i>``, ``_f<i>``) from the ones
    its element's law and causality take it from, in evaluation order.
    """
    states: tuple[sp.Symbol, ...]
    nonstates: tuple[sp.Symbol, ...]
    dz: tuple[sp.Symbol, ...]
    inputs: tuple[sp.Symbol, ...]
    steps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    dae: sp.Matrix
    z: sp.Matrix
    outputs: tuple[str, ...]
    y: sp.Matrix
    loops: tuple[tuple[str, ...], ...]
    causality: Causality


def derive_causal(model: BondGraph, causality: Causality | None = None,
                  bond_outputs: dict[str, tuple[str, int]] | None = None) -> CausalDae:
    """The equations of :func:`derive`, each bond variable a step instead of substituted."""
    from dd2lm_sim.bondgraph.causal import Program, share_angle_sums

    d = _definitions(model, causality, linear=True)
    program = Program()
    value, loops = _order(d.defs, program)

    def sub(expr):
        return expr.xreplace({s: value[s] for s in expr.free_symbols if s in value})

    common = {}
    for name, el in model.elements.items():
        if el.kind in JUNCTIONS:
            b = model.bonds_of(name)[0]
            common[sp.Symbol(name)] = value[d.f[b.index]] if el.kind == "1" else value[d.e[b.index]]
    y = [sub(expr).xreplace(common) for expr in model.outputs.values()]
    y += [sub(expr) for expr in d.sensed.values()]
    extra = bond_outputs or {}
    y += [value[(d.e if kind == "e" else d.f)[i]] for kind, i in extra.values()]
    return CausalDae(tuple(d.states), tuple(d.nonstates), tuple(d.dzs[n] for n in d.cz.derivative),
                     tuple(d.inputs), tuple(share_angle_sums(program.steps)),
                     sp.Matrix([sub(d.xdot[s.name]) for s in d.states]),
                     sp.Matrix([sub(d.zexpr[s.name]) for s in d.nonstates]),
                     tuple(model.outputs) + tuple(d.sensed) + tuple(extra), sp.Matrix(y),
                     loops, d.cz)


def _order(defs: dict[sp.Symbol, sp.Expr], program):
    """Assign the definitions to ``program`` in dependency order; solve loops jointly.

    Returns each variable's value (its step symbol, or the atom it equals) and
    the algebraic loops solved.
    """
    deps = {v: [s for s in ex.free_symbols if s in defs] for v, ex in defs.items()}
    edges = [(v, w) for v, ws in deps.items() for w in ws]
    value: dict = {}
    loops = []

    def known(ex):
        return ex.xreplace({s: value[s] for s in ex.free_symbols if s in value})

    for comp in strongly_connected_components((list(defs), edges)):
        if len(comp) == 1 and comp[0] not in deps[comp[0]]:
            value[comp[0]] = program.assign(known(defs[comp[0]]), comp[0].name)
            continue
        sol = sp.solve([v - known(defs[v]) for v in comp], comp, dict=True)
        if len(sol) != 1:
            raise ModelError(f"algebraic loop through {', '.join(map(str, comp))} has "
                             f"{len(sol)} solutions")
        for v in comp:
            value[v] = program.assign(sol[0][v], v.name)
        loops.append(tuple(str(v) for v in comp))
    return value, tuple(loops)
