"""Observer form of the arm for ``dd2lm_control.observer`` (§5.2, appendix B).

Karnopp's bond-graph observer: the model with one observer input l_i per
state, so that E(x)·ẋ = f(x, u) + l. The gain T of eq 5.23 enters as
l = T·(y − ŷ) for the selected outputs.
"""
from __future__ import annotations

import numpy as np

from .backend import JointMap
from .forms import dd2lm_forms
from .linearise import linearise
from .model import ModelError, bind_parameters, load_model


class ObserverForm:
    """Numeric observer equations; x states, u motor volts [V], l observer inputs."""

    def __init__(self, params, model_path=None, outputs=None):
        forms = dd2lm_forms(model_path)
        self._obs = forms["observer"].lambdify()
        self._fwd_form = forms["forward"]
        self._fwd = self._fwd_form.lambdify()
        model = load_model(model_path)
        self.p = self._obs.params(bind_parameters(model, params))
        form = self._obs.form
        self.state_names = tuple(s.name for s in form.states)
        self.input_names = tuple(s.name for s in form.inputs
                                 if s not in form.observer_inputs)
        every = form.outputs
        chosen = tuple(outputs) if outputs is not None else every
        unknown = [o for o in chosen if o not in every]
        if unknown:
            raise ModelError(f"unknown observer output '{unknown[0]}'; choose from "
                             f"{', '.join(every)}")
        self.output_names = chosen
        self._rows = [every.index(o) for o in chosen]
        self._map = JointMap(self._fwd, self.p)

    def E(self, x) -> np.ndarray:
        return self._obs.E(np.asarray(x, float), self.p)

    def rhs(self, x, u, l) -> np.ndarray:
        """Right-hand side of E(x)·ẋ = f(x, u) + l."""
        return self._obs.rhs(np.asarray(x, float), np.r_[u, l], self.p)

    def xdot(self, x, u, l) -> np.ndarray:
        return np.linalg.solve(self.E(x), self.rhs(x, u, l))

    def outputs(self, x, u) -> np.ndarray:
        n = len(self._obs.form.observer_inputs)
        return self._obs.y(np.asarray(x, float), np.r_[u, np.zeros(n)], self.p)[self._rows]

    def linearize(self, x0, u0) -> dict[str, np.ndarray]:
        """A, B, C, D, E of the forward model at (x0, u0); C, D for the chosen outputs."""
        lin = linearise(self._fwd_form, x0, u0, self.p)
        lin["C"], lin["D"] = lin["C"][self._rows], lin["D"][self._rows]
        return lin

    def state_from_joint(self, q, v) -> np.ndarray:
        return self._map.state(q, v)

    def joint_from_state(self, x) -> tuple[np.ndarray, np.ndarray]:
        return self._map.joint(x)


def observer_model(params, model=None, outputs=None) -> ObserverForm:
    """Observer form of ``model`` (default: the DD2lm file) for ``params``."""
    return ObserverForm(params, model, outputs)
