"""Observer form of the arm for ``dd2lm_control.observer`` (§5.2, appendix B).

Karnopp's bond-graph observer: the model with one observer input l_i per
state, so that E(x)·ẋ = f(x, u) + l. The gain T of eq 5.23 enters as
l = T·(y − ŷ) for the selected outputs. Evaluation uses the generated,
cached modules; only :meth:`ObserverForm.linearize` runs sympy (once).
"""
from __future__ import annotations

import numpy as np

from .numeric import JointMap, load_form


class ObserverForm:
    """Numeric observer equations; x states, u motor volts [V], l observer inputs."""

    def __init__(self, params, model_path=None, outputs=None):
        self._obs = load_form("observer", params, model_path)
        self._fwd = load_form("forward", params, model_path)
        self._model_path = model_path
        self.state_names = self._obs.state_names
        self.input_names = self._fwd.input_names
        self._n_l = len(self._obs.input_names) - len(self.input_names)
        every = self._obs.output_names
        chosen = tuple(outputs) if outputs is not None else every
        unknown = [o for o in chosen if o not in every]
        if unknown:
            raise ValueError(f"unknown observer output '{unknown[0]}'; choose from "
                             f"{', '.join(every)}")
        self.output_names = chosen
        self._rows = [every.index(o) for o in chosen]
        self._map = JointMap(self._fwd)
        self._lin = None

    def E(self, x) -> np.ndarray:
        return self._obs.E(x)

    def rhs(self, x, u, l) -> np.ndarray:
        """Right-hand side of E(x)·ẋ = f(x, u) + l."""
        return self._obs.rhs(x, np.r_[u, l])

    def xdot(self, x, u, l) -> np.ndarray:
        return np.linalg.solve(self.E(x), self.rhs(x, u, l))

    def outputs(self, x, u) -> np.ndarray:
        return self._obs.y(x, np.r_[u, np.zeros(self._n_l)])[self._rows]

    def linearize(self, x0, u0) -> dict[str, np.ndarray]:
        """A, B, C, D, E of the forward model at (x0, u0); C, D for the chosen outputs."""
        from .forms import dd2lm_forms
        from .linearise import linearise

        form = dd2lm_forms(self._model_path)["forward"]
        p = [self._fwd.values[s.name] for s in form.parameters]
        lin = linearise(form, x0, u0, p)
        lin["C"], lin["D"] = lin["C"][self._rows], lin["D"][self._rows]
        return lin

    def state_from_joint(self, q, v) -> np.ndarray:
        return self._map.state(q, v)

    def joint_from_state(self, x) -> tuple[np.ndarray, np.ndarray]:
        return self._map.joint(x)


def observer_model(params, model=None, outputs=None) -> ObserverForm:
    """Observer form of ``model`` (default: the DD2lm file) for ``params``."""
    return ObserverForm(params, model, outputs)
