"""Linearisation of a constrained-state form at an operating point (eq 5.16-5.20).

As MTT does: A = ∂rhs/∂x, B = ∂rhs/∂u, C = ∂y/∂x, D = ∂y/∂u and E = E(x0),
so that E·δẋ ≈ A·δx + B·δu near a point of rest. The eigenvalues of the
linear model are those of E⁻¹A.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from .forms import Form

_CACHE: dict[int, tuple[Form, dict]] = {}


def _jacobians(form: Form) -> dict:
    hit = _CACHE.get(id(form))
    if hit is not None and hit[0] is form:
        return hit[1]
    args = (list(form.states), list(form.inputs), list(form.parameters))
    fns = {k: sp.lambdify(args, m, modules="numpy", cse=True) for k, m in {
        "A": form.rhs.jacobian(form.states), "B": form.rhs.jacobian(form.inputs),
        "C": form.y.jacobian(form.states), "D": form.y.jacobian(form.inputs),
        "E": form.E}.items()}
    _CACHE[id(form)] = (form, fns)
    return fns


def linearise(form: Form, x0, u0, p) -> dict[str, np.ndarray]:
    """Numeric A, B, C, D, E at states x0, inputs u0, parameters p (form order)."""
    x0, u0, p = (np.asarray(a, float) for a in (x0, u0, p))
    shapes = {"A": (len(form.states), len(form.states)),
              "B": (len(form.states), len(form.inputs)),
              "C": (len(form.outputs), len(form.states)),
              "D": (len(form.outputs), len(form.inputs)),
              "E": (len(form.states), len(form.states))}
    return {k: np.asarray(fn(x0, u0, p), float).reshape(shapes[k])
            for k, fn in _jacobians(form).items()}


def eigenvalues(lin: dict[str, np.ndarray]) -> np.ndarray:
    """Eigenvalues of E⁻¹A, sorted by real part then imaginary part."""
    ev = np.linalg.eigvals(np.linalg.solve(lin["E"], lin["A"]))
    return ev[np.lexsort((ev.imag, ev.real))]
