"""Full-order nonlinear bond-graph observer (chapter 5, eq 5.23-5.25).

The observer runs the arm's constrained-state model with the fed-back output
error as the observer inputs:

    E(x̂)·dx̂/dt = χ̇(x̂, u) + T·(y − ŷ),   ŷ = selected outputs of x̂

integrated once per sample by Euler (as on the real arm, §5.4.1) or RK4,
with u and y held over the sample. T is designed by pole placement on the
model linearised at a chosen state (eq 5.26): place the eigenvalues of
E⁻¹A − L·C with :func:`scipy.signal.place_poles`, then T = E·L, as
``getgains.m`` does (appendix E). By default the fed-back outputs are θ1,
θ2 and ω1 (§5.3.2): the second tachometer is too noisy to use; an arm of
another number of joints feeds back every joint angle by default
(:func:`default_outputs`). Outputs are named per joint j = 1..n: ``thj``
(angle), ``wj`` (joint velocity), ``waj`` (absolute velocity of link j, the
sum of the joint velocities up to j).

The model is an "observer form" object (contract in docs/architecture.md),
built once by :func:`observer_form` and handed to :class:`Observer`: the
generated bond-graph form (:class:`dd2lm_control.observer.form.ObserverForm`,
the default; its ``plain_step`` lets ``update`` run in plain floats) or
the hand transcription of appendix B (:mod:`dd2lm_control.observer.appendix_b`,
the tests' cross-check).
"""
from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from dd2lm_sim.signals import JointState

DEFAULT_OUTPUTS = ("th1", "th2", "w1")
#: the DD2lm's observer poles [1/s]; any arm: -10 for each of its 2n states
DEFAULT_POLES = (-10.0, -10.0, -10.0, -10.0)
INTEGRATORS = ("euler", "rk4")
FORMS = ("bondgraph", "appendix-b")

#: an observer output: joint angle thj, joint velocity wj, absolute velocity waj (j from 1)
_OUTPUT = re.compile(r"(th|w|wa)([1-9][0-9]*)")
def _canonical(name: str) -> str:
    """``wj`` for the alias ``dthj`` (θ̇j), else ``name``."""
    match = re.fullmatch(r"dth([1-9][0-9]*)", name)
    return f"w{match.group(1)}" if match else name


def measured_output(name: str):
    """``read(q, v)``: the observer output ``name`` from measured joint angles q [rad] and
    velocities v [rad/s] (sequences or arrays indexed by joint)."""
    match = _OUTPUT.fullmatch(name)
    if match is None:
        raise ValueError(f"observer output {name!r}: must be thj, wj or waj (j = 1, 2, ...)")
    kind, j = match.group(1), int(match.group(2)) - 1
    if kind == "th":
        return lambda q, v: q[j]
    if kind == "w" or j == 0:
        return lambda q, v: v[j]

    def absolute(q, v):          # v[0] + v[1] + ... + v[j], summed from the base
        total = v[0]
        for k in range(1, j + 1):
            total = total + v[k]
        return total
    return absolute


def default_outputs(n_joints: int) -> tuple[str, ...]:
    """The fed-back outputs by default: the DD2lm's θ1, θ2, ω1 (§5.3.2) for two joints, every
    joint angle otherwise."""
    return DEFAULT_OUTPUTS if n_joints == 2 else tuple(f"th{j}" for j in range(1, n_joints + 1))


def _joints(form) -> int:
    """The observer form's number of joints (an angle and a momentum state per joint)."""
    return len(form.state_names) // 2


def observer_form(params, form: str = "bondgraph", friction: str = "viscous", model_file=None,
                  width: float | None = None):
    """The observer form called ``form`` (one of :data:`FORMS`) for the arm parameters ``params``.

    ``friction``: ``viscous``, ``none`` (the frictionless model of getgains.m)
    or, for ``bondgraph``, ``smooth`` (the stiction law's levels with a tanh
    zero crossing ``width`` [rad/s], default ``form.SMOOTH_WIDTH``); any other
    law is refused with a ValueError. ``bondgraph``:
    generated from ``model_file`` (default: the DD2lm file), ``viscous`` its
    friction elements as written, ``none`` with them cut; ``appendix-b``:
    appendix B by hand (the DD2lm only: no model file).
    """
    if form == "appendix-b":
        if model_file is not None:
            raise ValueError(f"model_file = {str(model_file)!r}: the appendix-b form is the DD2lm "
                             "by hand; a bond-graph file needs form 'bondgraph'")
        from dd2lm_control.observer.appendix_b import AppendixBObserverForm
        return AppendixBObserverForm(params, friction)
    if form == "bondgraph":
        from dd2lm_control.observer.form import SMOOTH_WIDTH, ObserverForm
        return ObserverForm(params, model_file, friction=friction,
                            width=SMOOTH_WIDTH if width is None else width)
    raise ValueError(f"unknown observer form '{form}'; choose one of {', '.join(FORMS)}")


def parse_outputs(outputs: str | Sequence[str]) -> tuple[str, ...]:
    """Observer output names from ``"th1,th2,w1"`` or a sequence (dthj is an alias of wj)."""
    names = tuple(o.strip() for o in (outputs.split(",") if isinstance(outputs, str) else outputs))
    names = tuple(_canonical(n) for n in names)
    bad = [n for n in names if _OUTPUT.fullmatch(n) is None]
    if not names or bad:
        raise ValueError(f"outputs {list(names)}: each must be thj (angle), wj (joint velocity) "
                         "or waj (absolute velocity) of a joint j = 1, 2, ...")
    if len(set(names)) != len(names):
        raise ValueError(f"outputs {list(names)} repeat a name")
    return names


def parse_poles(poles: str | float | Sequence[float], n_states: int | None = None) -> np.ndarray:
    """Observer poles [1/s] from ``"-10,-10,-10,-10"`` or a sequence; one number (with
    ``n_states``; also a sequence of one) is that pole for every state."""
    if n_states is not None and not isinstance(poles, str) and np.ndim(poles) == 1 and len(poles) == 1:
        poles = poles[0]
    if n_states is not None and (np.ndim(poles) == 0 and not isinstance(poles, str)
                                 or isinstance(poles, str) and "," not in poles):
        poles = [poles] * n_states
    try:
        values = [complex(p) for p in (poles.split(",") if isinstance(poles, str) else poles)]
    except ValueError:
        raise ValueError(f"poles {poles!r} must be numbers, e.g. -10,-10,-10,-10") from None
    arr = np.array(values)
    if np.all(arr.imag == 0):
        arr = arr.real
    if np.any(~np.isfinite(arr)) or np.any(np.real(arr) >= 0):
        raise ValueError(f"poles {np.asarray(values).tolist()} must all have negative real parts (1/s)")
    return arr


def _separate_repeats(poles: np.ndarray, rank: int) -> np.ndarray:
    """Nudge copies of a pole beyond multiplicity ``rank`` by 1e-5 relative (as getgains.m)."""
    out = np.array(poles, dtype=poles.dtype)
    for i in range(len(out)):
        same = [j for j in range(i) if out[j] == out[i]]
        if len(same) >= rank:
            out[i] = out[i] * (1.0 + 1e-5 * (len(same) - rank + 1))
    return out


@dataclass(frozen=True)
class ObserverGain:
    """T (n × p) for the outputs, L = E⁻¹T, and the achieved poles of E⁻¹A − L·C."""
    T: np.ndarray
    L: np.ndarray
    outputs: tuple[str, ...]
    output_index: tuple[int, ...]
    requested: np.ndarray
    achieved: np.ndarray
    open_loop: np.ndarray


def design_gain(form, poles=DEFAULT_POLES, outputs=DEFAULT_OUTPUTS, x0=None, u0=None) -> ObserverGain:
    """Pole placement on the form linearised at x0 (default: at rest, every angle 0; eq 5.26).

    ``poles`` [1/s]: one per state, or one number for every state; ``outputs``
    the fed-back output names (None: :func:`default_outputs`); u0 [V] default 0.
    """
    n = len(form.state_names)
    names = parse_outputs(default_outputs(_joints(form)) if outputs is None else outputs)
    poles = parse_poles(poles, n)
    if len(poles) != n:
        raise ValueError(f"poles: {len(poles)} given, the observer has {n} states")
    missing = [o for o in names if o not in form.output_names]
    if missing:
        raise ValueError(f"outputs {missing} are not outputs of the observer form "
                         f"({', '.join(form.output_names)})")
    index = tuple(form.output_names.index(o) for o in names)
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, float)
    u0 = np.zeros(_joints(form)) if u0 is None else np.asarray(u0, float)
    lin = form.linearize(x0, u0)
    E = lin["E"]
    a = np.linalg.solve(E, lin["A"])
    c = lin["C"][list(index), :]
    if np.linalg.matrix_rank(np.vstack([c @ np.linalg.matrix_power(a, k) for k in range(n)])) < n:
        raise ValueError(f"outputs {list(names)} do not make the linearised model observable")
    from scipy.signal import place_poles   # here: the command line reads the defaults above fast

    with warnings.catch_warnings():
        # the YT method's robustness iterations may stop short for repeated poles; the poles
        # are placed all the same, and ``achieved`` reports them
        warnings.filterwarnings("ignore", "Convergence was not reached", UserWarning)
        placed = place_poles(a.T, c.T, _separate_repeats(poles, len(names)))
    L = placed.gain_matrix.T
    achieved = np.linalg.eigvals(a - L @ c)
    return ObserverGain(T=E @ L, L=L, outputs=names, output_index=index, requested=poles,
                        achieved=np.sort_complex(achieved), open_loop=np.sort_complex(np.linalg.eigvals(a)))


class Observer:
    """The nonlinear observer of eq 5.23-5.25 on an observer ``form`` (see module doc).

    ``form`` is built once by :func:`observer_form`; ``poles`` [1/s] (one per
    state, or one number for all) and the fed-back ``outputs`` (None: every
    joint angle of an arm of n ≠ 2 joints, see :func:`default_outputs`) set the gain, designed at the state ``x_lin`` (default:
    at rest) on ``design_form`` (default: ``form`` itself; the thesis designed T
    on the frictionless model, getgains.m, and ran the viscous one, §5.3.2).
    ``reset(q, v)`` sets the estimate; ``update(dt, measured, applied_volts)``
    advances it by one sample of dt [s] with the measured joint state and the
    armature voltages [V] applied over that sample, and returns the estimate.
    """

    def __init__(self, form, poles=None, outputs=None,
                 integrator: str = "euler", x_lin=None, design_form=None):
        for name, value in (("form", form), ("design_form", design_form)):
            if isinstance(value, str):
                raise TypeError(f"{name} = {value!r}: pass an observer form object, e.g. "
                                f"observer_form(params, {value!r})")
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator '{integrator}' is not one of {', '.join(INTEGRATORS)}")
        self.form = form
        if design_form is not None and tuple(design_form.state_names) != tuple(form.state_names):
            raise ValueError(f"design_form states {design_form.state_names} are not the observer "
                             f"form's {form.state_names}")
        n = self.n_joints = _joints(form)
        if poles is None:
            poles = DEFAULT_POLES if n == 2 else DEFAULT_POLES[0]
        self.gain = design_gain(design_form if design_form is not None else form, poles,
                                default_outputs(n) if outputs is None else outputs, x_lin)
        self.integrator = integrator
        self._T = self.gain.T
        self._index = list(self.gain.output_index)
        self._read = [measured_output(o) for o in self.gain.outputs]
        self._y = np.zeros(len(self._index))
        self.x = np.zeros(len(self.form.state_names))
        solve = getattr(self.form, "xdot", None)
        self._xdot = solve if solve is not None else (
            lambda x, u, l: np.linalg.solve(self.form.E(x), self.form.rhs(x, u, l)))
        self._T_rows = tuple(tuple(float(t) for t in row) for row in np.real(self._T))
        plain = getattr(self.form, "plain_step", None)
        self._plain_step = plain(self._index, self._T_rows, integrator) if plain is not None else None

    def reset(self, q, v) -> None:
        """Start the estimate at joint angles q [rad] and velocities v [rad/s]."""
        self.x = np.asarray(self.form.state_from_joint(np.asarray(q, float), np.asarray(v, float)), float)

    def derivative(self, x: np.ndarray, u: np.ndarray, y: np.ndarray) -> np.ndarray:
        """dx̂/dt from E(x̂)·dx̂/dt = χ̇(x̂, u) + T·(y − ŷ) (the form's ``xdot`` if it has one)."""
        error = y - self.form.outputs(x, u)[self._index]
        return self._xdot(x, u, self._T @ error)

    def update(self, dt: float, measured: JointState, applied_volts) -> JointState:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt} must be a sample time > 0 s")
        if self._plain_step is not None:
            self._update_plain(dt, measured, applied_volts)
            return self.estimate()
        q, v = measured.q, measured.v
        y = self._y
        for k, read in enumerate(self._read):
            y[k] = read(q, v)
        u = np.asarray(applied_volts, float)
        x, f = self.x, self.derivative
        if self.integrator == "euler":
            self.x = x + dt * f(x, u, y)
        else:
            k1 = f(x, u, y)
            k2 = f(x + 0.5 * dt * k1, u, y)
            k3 = f(x + 0.5 * dt * k2, u, y)
            k4 = f(x + dt * k3, u, y)
            self.x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return self.estimate()

    def _update_plain(self, dt: float, measured: JointState, applied_volts) -> None:
        """:meth:`update` in plain floats, for forms with a ``plain_step`` (the same equations,
        the step written out once: :func:`~dd2lm_control.observer.plain_step.plain_step`)."""
        q, v = measured.q.tolist(), measured.v.tolist()
        y = [read(q, v) for read in self._read]
        u = np.asarray(applied_volts, float).tolist()
        self.x = np.array(self._plain_step(self.x.tolist(), u, y, dt))

    def estimate(self) -> JointState:
        q, v = self.form.joint_from_state(self.x)
        return JointState(np.asarray(q, float), np.asarray(v, float))
