"""Cheap, exact trigonometric reduction of derived expressions before code generation.

Bond-graph derivations leave terms such as sin(θ1)·sin(θ1+θ2) + cos(θ1)·cos(θ1+θ2)
that are cos(θ2) in disguise. :func:`reduce_trig` expands sines and cosines of
sums of angles into products of sin/cos of single angles, expands to a
polynomial in those, and reduces it modulo sin² + cos² = 1 (every sinᵏ with
k ≥ 2 becomes sin^(k mod 2)·(1 − cos²)^(k // 2)). The result is canonical, so
terms that cancel do; unlike ``trigsimp`` the cost is that of one expansion.
That expansion grows as 2^k for the sine of a sum of k angles, so entries
whose sines and cosines involve more than ``MAX_ANGLES`` angles, or with more
than ``MAX_OPS`` operations, are left as derived (a planar arm of up to three
links is reduced; the DD2lm's inverse model drops from 353 to 78 operations).
"""
from __future__ import annotations

import sympy as sp

MAX_ANGLES = 3
MAX_OPS = 1500


def reduce_trig(expr: sp.Expr) -> sp.Expr:
    """``expr`` with sin/cos of sums expanded and sin² + cos² = 1 applied, or ``expr`` if that is not shorter."""
    trig = expr.atoms(sp.sin, sp.cos)
    if not trig:
        return expr
    if len(set().union(*(f.args[0].free_symbols for f in trig))) > MAX_ANGLES or sp.count_ops(expr) > MAX_OPS:
        return expr
    expanded = sp.expand(sp.expand_trig(expr))
    angles = {f.args[0] for f in expanded.atoms(sp.sin, sp.cos)}
    if any(not a.is_Symbol for a in angles):
        return expr
    sines = {a: sp.Dummy(f"s_{a}") for a in angles}
    cosines = {a: sp.Dummy(f"c_{a}") for a in angles}
    poly = expanded.xreplace({sp.sin(a): sines[a] for a in angles} | {sp.cos(a): cosines[a] for a in angles})
    back = {cosines[a]: c for a, c in zip(sines, (1 - cosines[a] ** 2 for a in sines))}

    def reduce_power(p):
        k = int(p.exp)
        (angle,) = [a for a, s in sines.items() if s == p.base]
        return p.base ** (k % 2) * back[cosines[angle]] ** (k // 2)

    is_sine_power = lambda p: p.is_Pow and p.base in sines.values() and p.exp.is_Integer and p.exp >= 2  # noqa: E731
    reduced = sp.expand(poly.replace(is_sine_power, reduce_power))
    result = reduced.xreplace({s: sp.sin(a) for a, s in sines.items()} | {c: sp.cos(a) for a, c in cosines.items()})
    result = sp.factor_terms(result)
    return result if sp.count_ops(result) < sp.count_ops(expr) else expr
