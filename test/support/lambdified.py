"""The tests' oracle for derived forms: sympy.lambdify straight from the symbolic matrices.

The package evaluates forms only through their generated code
(:mod:`dd2lm_sim.bondgraph.numeric`); tests compare that code, and forms of
arbitrary model files, with this independent numpy evaluation.
``lambdify(form)`` gives a :class:`CompiledForm` (parameters ``p`` ordered as
``form.parameters``), ``bind(p)`` a :class:`BoundForm` with the interface of
:class:`dd2lm_sim.bondgraph.numeric.NumericForm`.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from dd2lm_sim.bondgraph.model import ModelError


def lambdify(form) -> "CompiledForm":
    """Numpy functions of ``form`` (a :class:`dd2lm_sim.bondgraph.forms.Form`)."""
    return CompiledForm(form)


class CompiledForm:
    """Numpy evaluation of a Form; ``p`` is ordered as ``form.parameters``."""

    def __init__(self, form):
        self.form = form
        args = (list(form.states), list(form.inputs), list(form.parameters))
        xs = list(form.states)

        def fn(expr, a=args):
            return sp.lambdify(a, expr, modules="numpy", cse=True)
        self._E = fn(form.E, (xs, list(form.parameters)))
        self._rhs = fn(form.rhs)
        self._y = fn(form.y)
        self._v = fn(form.joint_velocities, (xs, list(form.parameters)))
        self._Jv = fn(form.joint_velocities.jacobian(form.states), (xs, list(form.parameters)))

    def params(self, values: dict[str, float]) -> np.ndarray:
        try:
            return np.array([values[s.name] for s in self.form.parameters], float)
        except KeyError as exc:
            raise ModelError(f"no value for model parameter {exc.args[0]}") from None

    def E(self, x, p) -> np.ndarray:
        return np.asarray(self._E(x, p), float).reshape(len(x), len(x))

    def rhs(self, x, u, p) -> np.ndarray:
        return np.asarray(self._rhs(x, u, p), float).reshape(-1)

    def y(self, x, u, p) -> np.ndarray:
        return np.asarray(self._y(x, u, p), float).reshape(-1)

    def xdot(self, x, u, p) -> np.ndarray:
        """State derivative ẋ = E⁻¹·rhs."""
        return np.linalg.solve(self.E(x, p), self.rhs(x, u, p))

    def joint_velocity(self, x, p) -> np.ndarray:
        return np.asarray(self._v(x, p), float).reshape(-1)

    def joint_velocity_jacobian(self, x, p) -> np.ndarray:
        return np.asarray(self._Jv(x, p), float).reshape(-1, len(x))

    def joint_acceleration(self, x, u, p) -> np.ndarray:
        """d/dt of the joint velocities along the solution [rad/s²]."""
        return self.joint_velocity_jacobian(x, p) @ self.xdot(x, u, p)

    def bind(self, p) -> "BoundForm":
        """The same functions with the parameter vector ``p`` fixed."""
        return BoundForm(self, np.asarray(p, float))


class BoundForm:
    """A :class:`CompiledForm` with its parameters bound (NumericForm's interface)."""

    def __init__(self, compiled: CompiledForm, p: np.ndarray):
        self.c, self.p = compiled, p
        form = compiled.form
        self.name = form.name
        self.state_names = tuple(s.name for s in form.states)
        self.input_names = tuple(s.name for s in form.inputs)
        self.output_names = form.outputs
        self.angle_index = tuple(self.state_names.index(str(a)) for a in form.joint_angles)

    def E(self, x, u=None):
        return self.c.E(x, self.p)

    def rhs(self, x, u):
        return self.c.rhs(x, u, self.p)

    def y(self, x, u):
        return self.c.y(x, u, self.p)

    def xdot(self, x, u):
        return self.c.xdot(x, u, self.p)

    def joint_velocity(self, x):
        return self.c.joint_velocity(x, self.p)

    def joint_velocity_jacobian(self, x):
        return self.c.joint_velocity_jacobian(x, self.p)

    def joint_acceleration(self, x, u):
        return self.c.joint_acceleration(x, u, self.p)
