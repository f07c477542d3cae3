"""The observer of :class:`~dd2lm_control.observer.Observer` for N arms at once (Monte-Carlo).

Every arm's observer has the same form, gain and parameters (the nominal
ones: an observer keeps its own model whatever the arm is); only the
estimates differ. ``BatchObserver(observer, n)`` takes a built scalar
observer and runs its equations — the same sums, the same RK4 or Euler
step — on the generated array code of its form, each state an array of n.
"""
from __future__ import annotations

import math

import numpy as np

from dd2lm_control.observer.estimator import measured_output


class BatchObserver:
    """n estimates of one observer (a :class:`~dd2lm_control.observer.Observer` of the
    bond-graph form) of an arm of J joints. ``reset(q, v)`` with (n, J) arrays [rad, rad/s];
    ``update(dt, q, v, applied)`` with (n, J) measured angles, velocities and applied
    voltages [V]; ``estimate() -> (q, v)``, (n, J) each."""

    def __init__(self, observer, n: int):
        functions = getattr(observer.form, "array_functions", lambda: None)()
        if functions is None:
            raise ValueError("the batch observer needs the bond-graph form with an explicit xdot "
                             "(form 'bondgraph')")
        self.observer, self.n = observer, int(n)
        self._xdot, self._outputs, self._velocities = functions
        self._index = list(observer.gain.output_index)
        self._T = observer._T_rows
        self._readers = [measured_output(o) for o in observer.gain.outputs]
        self._angles = tuple(observer.form._angles)
        self.joints = len(self._angles)
        self.x = np.zeros((len(observer.form.state_names), self.n))

    def reset(self, q, v) -> None:
        """Start every estimate at its joint angles q [rad] and velocities v [rad/s] ((n, J))."""
        q = np.broadcast_to(np.asarray(q, float), (self.n, self.joints))
        v = np.broadcast_to(np.asarray(v, float), (self.n, self.joints))
        self.x = np.array([self.observer.form.state_from_joint(q[i], v[i]) for i in range(self.n)]).T

    def _read(self, q, v):
        qt, vt = q.T, v.T          # one row of n arms per joint
        return [read(qt, vt) for read in self._readers]

    def update(self, dt: float, q, v, applied) -> None:
        """Advance every estimate by one sample of dt [s] (see class doc)."""
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt} must be a sample time > 0 s")
        y = self._read(np.asarray(q, float), np.asarray(v, float))
        applied = np.asarray(applied, float)
        u = tuple(applied.T)
        index, T, xdot, outputs = self._index, self._T, self._xdot, self._outputs

        def f(x):
            yh = outputs(x, u)
            e = [yk - yh[i] for yk, i in zip(y, index)]
            l = []
            for row in T:
                acc = row[0] * e[0]
                for r, ek in zip(row[1:], e[1:]):
                    acc = acc + r * ek
                l.append(acc)
            return np.array(np.broadcast_arrays(*xdot(x, u, l)))

        x = self.x
        if self.observer.integrator == "euler":
            self.x = x + dt * f(x)
            return
        h = 0.5 * dt
        k1 = f(x)
        k2 = f(x + h * k1)
        k3 = f(x + h * k2)
        k4 = f(x + dt * k3)
        self.x = x + dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)

    def estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """Estimated joint angles [rad] and velocities [rad/s], (n, J) each."""
        x = self.x
        q = np.stack([x[i] for i in self._angles], axis=1)
        v = np.stack(np.broadcast_arrays(*self._velocities(x)), axis=1)
        return q, v
