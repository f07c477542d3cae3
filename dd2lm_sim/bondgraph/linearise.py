"""Linearisation of a constrained-state form at an operating point (eq 5.16-5.20).

As MTT does: A = ∂rhs/∂x, B = ∂rhs/∂u, C = ∂y/∂x, D = ∂y/∂u and E = E(x0),
so that E·δẋ ≈ A·δx + B·δu near a point of rest. The eigenvalues of the
linear model are those of E⁻¹A. Away from rest E(x) varies along the motion;
``exact=True`` subtracts ∂(E·ẋ0)/∂x (ẋ0 the state derivative at the
point, held fixed), giving the true first-order model about a moving point. Discontinuous laws (sign, Heaviside:
Coulomb friction) are linearised by their slope away from the jump (zero).
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from dd2lm_sim.bondgraph.forms import Form

_CACHE: dict[int, tuple[Form, dict]] = {}


def _smooth_part(m: sp.Matrix) -> sp.Matrix:
    """Drop the impulses that differentiating a jump (sign, Heaviside) leaves."""
    return m.replace(lambda e: isinstance(e, (sp.Derivative, sp.DiracDelta)), lambda e: 0)


def _jacobians(form: Form) -> dict:
    hit = _CACHE.get(id(form))
    if hit is not None and hit[0] is form:
        return hit[1]
    args = (list(form.states), list(form.inputs), list(form.parameters))
    fns = {k: sp.lambdify(args, _smooth_part(m), modules="numpy", cse=True) for k, m in {
        "A": form.rhs.jacobian(form.states), "B": form.rhs.jacobian(form.inputs),
        "C": form.y.jacobian(form.states), "D": form.y.jacobian(form.inputs),
        "E": form.E}.items()}
    fns["rhs"] = sp.lambdify(args, form.rhs, modules="numpy", cse=True)
    xd = [sp.Dummy(f"xd_{s.name}") for s in form.states]
    fns["dE"] = sp.lambdify(args + (xd,), (form.E * sp.Matrix(xd)).jacobian(form.states),
                            modules="numpy", cse=True)
    _CACHE[id(form)] = (form, fns)
    return fns


def linearise(form: Form, x0, u0, p, exact: bool = False) -> dict[str, np.ndarray]:
    """Numeric A, B, C, D, E at states x0, inputs u0, parameters p (form order).

    ``exact``: include the variation of E along the motion (see the module doc).
    """
    x0, u0, p = (np.asarray(a, float) for a in (x0, u0, p))
    shapes = {"A": (len(form.states), len(form.states)),
              "B": (len(form.states), len(form.inputs)),
              "C": (len(form.outputs), len(form.states)),
              "D": (len(form.outputs), len(form.inputs)),
              "E": (len(form.states), len(form.states))}
    fns = _jacobians(form)
    out = {k: np.asarray(fns[k](x0, u0, p), float).reshape(shapes[k]) for k in shapes}
    if exact:
        rhs = np.asarray(fns["rhs"](x0, u0, p), float).reshape(-1)
        xd0 = np.linalg.solve(out["E"], rhs)
        out["A"] = out["A"] - np.asarray(fns["dE"](x0, u0, p, xd0), float).reshape(shapes["A"])
    return out


def eigenvalues(lin: dict[str, np.ndarray]) -> np.ndarray:
    """Eigenvalues of E⁻¹A, sorted by real part then imaginary part."""
    ev = np.linalg.eigvals(np.linalg.solve(lin["E"], lin["A"]))
    return ev[np.lexsort((ev.imag, ev.real))]
