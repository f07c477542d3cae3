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

#: observer output name -> (index into (q1, q2, v1, v2), or "sum" for the absolute velocity wa2)
_READ = {"th1": 0, "th2": 1, "w1": 2, "w2": 3, "wa1": 2}


class BatchObserver:
    """n estimates of one observer (a :class:`~dd2lm_control.observer.Observer` of the
    bond-graph form). ``reset(q, v)`` with (n, 2) arrays [rad, rad/s]; ``update(dt, q, v,
    applied)`` with (n, 2) measured angles, velocities and applied voltages [V];
    ``estimate() -> (q, v)``, (n, 2) each."""

    def __init__(self, observer, n: int):
        functions = getattr(observer.form, "array_functions", lambda: None)()
        if functions is None:
            raise ValueError("the batch observer needs the bond-graph form with an explicit xdot "
                             "(form 'bondgraph')")
        self.observer, self.n = observer, int(n)
        self._xdot, self._outputs, self._velocities = functions
        self._index = list(observer.gain.output_index)
        self._T = observer._T_rows
        names = observer.gain.outputs
        unknown = [o for o in names if o not in _READ and o != "wa2"]
        if unknown:
            raise ValueError(f"observer outputs {unknown}: not readable from joint states")
        self._names = names
        self._angles = tuple(observer.form._angles)
        self.x = np.zeros((len(observer.form.state_names), self.n))

    def reset(self, q, v) -> None:
        """Start every estimate at its joint angles q [rad] and velocities v [rad/s] ((n, 2))."""
        q = np.broadcast_to(np.asarray(q, float), (self.n, 2))
        v = np.broadcast_to(np.asarray(v, float), (self.n, 2))
        self.x = np.array([self.observer.form.state_from_joint(q[i], v[i]) for i in range(self.n)]).T

    def _read(self, q, v):
        qv = (q[:, 0], q[:, 1], v[:, 0], v[:, 1])
        return [qv[2] + qv[3] if name == "wa2" else qv[_READ[name]] for name in self._names]

    def update(self, dt: float, q, v, applied) -> None:
        """Advance every estimate by one sample of dt [s] (see class doc)."""
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt} must be a sample time > 0 s")
        y = self._read(np.asarray(q, float), np.asarray(v, float))
        applied = np.asarray(applied, float)
        u = (applied[:, 0], applied[:, 1])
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
        """Estimated joint angles [rad] and velocities [rad/s], (n, 2) each."""
        x = self.x
        q = np.stack([x[i] for i in self._angles], axis=1)
        v = np.stack(np.broadcast_arrays(*self._velocities(x)), axis=1)
        return q, v
