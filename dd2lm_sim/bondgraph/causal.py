"""Causal-order programs: a bond graph's equations evaluated bond by bond, not expanded.

A program is a list of steps ``symbol = expression`` in evaluation order,
each over the states, inputs, parameters and earlier steps' symbols: the
junction structure computed as a block diagram would, every bond variable
kept as a common term. Its size grows with the number of bonds (linearly
in the links of an arm), where the expanded expressions grow about as n³.

Derivatives are taken in forward mode, step by step (:meth:`Program.tangent`):
the time derivative of the derivative-causality storage (the inverse form's
ż) costs one pass; a Jacobian column one pass per direction. A linear solve
is emitted as Gaussian elimination (:meth:`Program.solve`).
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import sympy as sp

Step = tuple[sp.Symbol, sp.Expr]


def _costless(expr: sp.Expr) -> bool:
    """An atom or minus an atom: used in place, never given a step of its own."""
    return expr.is_Atom or (expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1
                            and expr.args[1].is_Atom)


class Program:
    """Steps in evaluation order; new steps are named ``<prefix><count>``."""

    def __init__(self, steps: Iterable[Step] = (), prefix: str = "_v"):
        self.steps: list[Step] = list(steps)
        self.prefix = prefix
        self._count = 0
        self._defined = {s for s, _ in self.steps}
        self._partials: dict[tuple[sp.Symbol, sp.Symbol], sp.Expr] = {}   # ∂step/∂symbol

    def assign(self, expr: sp.Expr, name: str | None = None) -> sp.Expr:
        """Append ``expr`` as a step and return its symbol (or ``expr`` itself if it costs nothing)."""
        expr = sp.sympify(expr)
        if _costless(expr):
            return expr
        if name is None:
            name = f"{self.prefix}{self._count}"
            self._count += 1
        sym = sp.Symbol(name)
        if sym in self._defined:
            raise ValueError(f"program step {name} is defined twice")
        self._defined.add(sym)
        self.steps.append((sym, expr))
        return sym

    def needed(self, exprs: Iterable[sp.Basic]) -> tuple[Step, ...]:
        """The steps ``exprs`` depend on, in evaluation order."""
        want = set().union(*(sp.sympify(e).free_symbols for e in exprs)) & self._defined
        keep = []
        for sym, expr in reversed(self.steps):
            if sym in want:
                keep.append((sym, expr))
                want |= expr.free_symbols & self._defined
        return tuple(reversed(keep))

    def inputs_of(self, exprs: Sequence[sp.Basic]) -> set[sp.Symbol]:
        """The symbols ``exprs`` use that no step defines (states, inputs, parameters)."""
        free = set().union(*(sp.sympify(e).free_symbols for e in exprs))
        for _, expr in self.needed(exprs):
            free |= expr.free_symbols
        return free - self._defined

    def substitute(self, values: Mapping[sp.Symbol, sp.Expr],
                   over: Sequence[sp.Basic]) -> dict[sp.Symbol, sp.Expr]:
        """New steps for the steps ``over`` needs that depend on ``values`` (symbol → value).

        Returns the map to apply to an expression over the old steps
        (``expr.xreplace(map)``) to evaluate it with ``values`` substituted.
        """
        changed = dict(values)
        for sym, expr in self.needed(over):
            hit = expr.free_symbols & changed.keys()
            if hit:
                changed[sym] = self.assign(expr.xreplace({s: changed[s] for s in hit}))
        return changed

    def tangent(self, seeds: Mapping[sp.Symbol, sp.Expr], over: Sequence[sp.Basic],
                smooth: bool = False) -> list[sp.Expr]:
        """The derivatives of ``over`` along ``seeds`` (symbol → its derivative), forward mode.

        ``smooth`` drops the impulses that differentiating a jump (sign, Heaviside) leaves.
        """
        dot = {s: sp.sympify(v) for s, v in seeds.items() if v != 0}

        def partial(step, expr, s):
            if step is None:
                return sp.diff(expr, s)
            key = (step, s)
            if key not in self._partials:
                self._partials[key] = sp.diff(expr, s)
            return self._partials[key]

        def derivative(expr, step=None):
            terms = [partial(step, expr, s) * dot[s]
                     for s in sorted(expr.free_symbols & dot.keys(), key=str)]
            total = sp.Add(*terms)
            if smooth:
                total = total.replace(lambda e: isinstance(e, (sp.Derivative, sp.DiracDelta)),
                                      lambda e: 0)
            return total

        for sym, expr in self.needed(over):
            if expr.free_symbols & dot.keys():
                d = self.assign(derivative(expr, sym))
                if d != 0:
                    dot[sym] = d
        return [derivative(sp.sympify(e)) for e in over]

    def solve(self, A: sp.Matrix, b: sp.Matrix) -> list[sp.Expr]:
        """x with A·x = b by Gaussian elimination without pivoting, as steps.

        Structural zeros of A are skipped. For a mechanical model the block
        solved is a mass matrix scaled by positive inertias, whose leading
        minors are positive; a zero pivot raises ZeroDivisionError at run time.
        """
        n = A.rows
        a = [[A[i, j] for j in range(n)] for i in range(n)]
        r = [b[i] for i in range(n)]
        for k in range(n):
            inv = self.assign(1 / a[k][k])
            for i in range(k + 1, n):
                if a[i][k] == 0:
                    continue
                factor = self.assign(a[i][k] * inv)
                for j in range(k + 1, n):
                    if a[k][j] != 0:
                        a[i][j] = self.assign(a[i][j] - factor * a[k][j])
                r[i] = self.assign(r[i] - factor * r[k])
            a[k][k] = inv
        x = [sp.S.Zero] * n
        for k in reversed(range(n)):
            x[k] = self.assign((r[k] - sp.Add(*[a[k][j] * x[j] for j in range(k + 1, n)])) * a[k][k])
        return x


def share_angle_sums(steps: Sequence[Step]) -> list[Step]:
    """``steps`` with each sum that is the argument of a sine or cosine made a step of its
    own, built on the longest such sum it contains (th1 + th2 + th3 = (th1 + th2) + th3):
    the absolute angles of a chain cost one addition each, and so do their derivatives."""
    defined = {s for s, _ in steps}
    sums = {f.args[0] for _, e in steps for f in e.atoms(sp.sin, sp.cos)
            if f.args[0].is_Add and not f.args[0].free_symbols & defined}
    made: list[tuple[frozenset, sp.Symbol]] = []
    replace, angles = {}, []
    for i, total in enumerate(sorted(sums, key=lambda a: (len(a.args), sp.default_sort_key(a)))):
        terms = frozenset(total.args)
        inner = max((m for m in made if m[0] < terms), key=lambda m: len(m[0]), default=None)
        expr = inner[1] + sp.Add(*(terms - inner[0])) if inner else total
        sym = sp.Symbol(f"_a{i}")
        angles.append((sym, expr))
        made.append((terms, sym))
        replace[total] = sym
    return angles + [(s, e.xreplace(replace)) for s, e in steps]


def expand(steps: Sequence[Step], exprs: Sequence[sp.Basic]) -> list[sp.Expr]:
    """``exprs`` with every step substituted (the expanded expressions; use for small ones)."""
    program = Program(steps)
    values: dict[sp.Symbol, sp.Expr] = {}
    for sym, expr in program.needed(exprs):
        values[sym] = expr.xreplace({s: values[s] for s in expr.free_symbols if s in values})
    return [sp.sympify(e).xreplace(values) for e in exprs]


def operation_count(steps: Sequence[Step], exprs: Sequence[sp.Basic]) -> int:
    """Arithmetic operations to evaluate ``exprs`` over ``steps`` (sympy's count_ops)."""
    return sum(sp.count_ops(e) for _, e in Program(steps).needed(exprs)) + \
        sum(sp.count_ops(e) for e in exprs)
