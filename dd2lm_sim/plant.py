"""The simulated arm: links, d.c. motors, EM100B amplifiers and joint friction.

``Plant.step(dt, demand)`` holds the amplifier demand [V] constant for dt [s]
(zero-order hold, as a DAC does) and integrates the state equations of
:mod:`dd2lm_sim.plant_equations`. Friction per joint is ``none``,
``viscous`` or ``stiction`` (eq 4.3); a stiction joint sticks when its
velocity reaches zero and the friction torque needed to hold it — computed
from the coupled dynamics with that joint's acceleration zero — lies within
its break-away levels [−f2, f1], and is released, sliding towards the side
it is pushed, when that torque leaves the band. Stick/slip transitions are
located inside the step (fixed-step integrators: regula falsi on the step
size; ``solve_ivp``: terminal events), so the velocity never chatters about
zero and friction never feeds energy in. The rigid body is that of an
:class:`~dd2lm_sim.arm_model.ArmModel` built once and passed in; the motors,
amplifier and friction are the model's parameters.
"""
from __future__ import annotations

import itertools
import math

import numpy as np

from dd2lm_sim.amplifier import CurrentReserve, NoCurrentLimit
from dd2lm_sim.arm_model import ArmModel, state_mass_bias
from dd2lm_sim.friction import joint_frictions
from dd2lm_sim.integrators import check_integrator, fixed_step, ivp_segment
from dd2lm_sim.plant_equations import Layout, make_equations, make_equations_n

_MAX_EVENTS_PER_STEP = 50
_VELOCITY_TOL = 1e-10  # rad/s: a located velocity zero is this close


class Plant:
    """State (q, q̇) of the n links driven by the amplifiers' demanded voltages.

    ``model``: the :class:`~dd2lm_sim.arm_model.ArmModel` (its rigid body, joints
    and parameters; the bond-graph backend is the fast path, pinocchio the
    cross-check); ``friction``: one model name or one per joint;
    ``integrator``: ``euler``, ``rk4`` or ``solve_ivp``; ``substeps``: fixed
    steps per ``step`` call (raised automatically to keep h ≤ ``max_step``
    [s], and h ≤ la/(4·ra) when inductance is modelled; solve_ivp picks its
    own); ``track_energy``: integrate the energy terms (see :attr:`energy`);
    ``ivp_options``: keyword arguments for scipy's ``solve_ivp``;
    ``amplifier``: False drives the armature with the demand itself, no
    voltage or current limit (a recorded armature voltage, as validation does);
    ``generic``: use the n-joint equations for two joints too (the DD2lm's
    unrolled two-joint equations are the default there; this is their cross-check).
    Vectors (q, v, demands) have one value per joint, joint 1 first.
    """

    def __init__(self, model: ArmModel, friction="viscous", integrator: str = "rk4",
                 substeps: int = 1, track_energy: bool = False, ivp_options: dict | None = None,
                 max_step: float | None = None, amplifier: bool = True, generic: bool = False):
        if not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"substeps = {substeps!r} must be an integer >= 1")
        if max_step is not None and not 0.0 < max_step < math.inf:
            raise ValueError(f"max_step = {max_step!r} must be a finite time > 0 s")
        params = model.params
        self.model = model
        self.params = params
        self.n_joints = n = model.n_joints
        self.joint_names = model.joint_names
        self.frictions = joint_frictions(friction, params, n)
        self.integrator = check_integrator(integrator)
        self.substeps = substeps
        self.amplifier = bool(amplifier)
        self.layout = Layout(params.motor.inductance, track_energy, n)
        self._reserve = self.layout.reserve
        self._mass_bias = state_mass_bias(model.rigid)
        amp = params.amplifier
        shared = all(isinstance(getattr(amp, k), float) for k in ("v_max", "i_cont", "i_peak", "t_peak"))
        equations = make_equations if n == 2 and shared and not generic else make_equations_n
        self._rhs, self._electrical, self._holding = equations(
            params, self.frictions, self._mass_bias, self.layout,
            v_max=amp.v_max if self.amplifier else math.inf)
        self._last_dt, self._n = None, 1
        self._step = (fixed_step(integrator, self.layout.size)
                      if integrator != "solve_ivp" else None)
        self._sticky = tuple(j for j in range(n) if self.frictions[j].sticks)
        self._diag = [j * n - j * (j - 1) // 2 for j in range(n)]   # M[j][j] in mass_bias's order
        m = params.motor
        # the electrical time constants la/ra (0.26 ms for motor 2) are stiff for
        # explicit steps: keep h ≤ τe/4 (RK4 error per step ~ (h/τe)⁵/120)
        self._h_max = 0.25 * min(la / ra for la, ra in zip(m.la, m.ra)) if m.inductance else math.inf
        if max_step is not None:
            self._h_max = min(self._h_max, float(max_step))
        self.ivp_options = {"method": "RK45", "rtol": 1e-9, "atol": 1e-12, **(ivp_options or {})}
        self.reserves = tuple(CurrentReserve(params, j) if self.amplifier else NoCurrentLimit()
                              for j in range(n))
        self.reset()

    # ----------------------------------------------------------------- state
    def reset(self, q=None, v=None, t: float = 0.0) -> None:
        """Put the links at q [rad] with velocities v [rad/s] (default: zeros), motors unpowered."""
        n = self.n_joints
        q = (0.0,) * n if q is None else _vector(q, "q", n)
        v = (0.0,) * n if v is None else _vector(v, "v", n)
        x = [0.0] * self.layout.size
        x[0:2 * n] = [*q, *v]
        for r in self.reserves:
            r.reset()
        x[self.layout.reserve:self.layout.reserve + n] = [r.charge for r in self.reserves]
        self._x = x
        self._t = float(t)
        self._u = (0.0,) * n
        self._stuck = [f.sticks and v[j] == 0.0 for j, f in enumerate(self.frictions)]
        self._dir = [0 if v[j] == 0.0 else (1 if v[j] > 0 else -1) for j in range(n)]
        self._energy0 = self._stored_energy()
        self._update_mode()

    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return self._t

    @property
    def q(self) -> np.ndarray:
        """Joint angles [rad] (each relative to the previous link)."""
        return np.array(self._x[0:self.n_joints])

    @property
    def v(self) -> np.ndarray:
        """Joint velocities [rad/s]."""
        return np.array(self._x[self.n_joints:2 * self.n_joints])

    @property
    def state(self) -> list:
        """A copy of the full state list (see :class:`~dd2lm_sim.plant_equations.Layout`)."""
        return list(self._x)

    @property
    def current(self) -> np.ndarray:
        """Armature currents [A]."""
        return np.array(self._electrical(self._x, self._m)[self.n_joints:])

    @property
    def applied_voltage(self) -> np.ndarray:
        """Armature voltages the amplifiers apply now [V] (after both limits)."""
        return np.array(self._electrical(self._x, self._m)[0:self.n_joints])

    def applied_voltage_for(self, demand) -> np.ndarray:
        """Armature voltages [V] the amplifiers apply at the present state under ``demand``
        [V] (both limits): what the voltage monitors show as soon as a new demand is
        output, before the arm has moved (:attr:`applied_voltage` is under the demand of
        the last :meth:`step`, at its end)."""
        demand = _vector(demand, "demand", self.n_joints)
        return np.array(self._electrical(self._x, demand + self._m_rest)[0:self.n_joints])

    def acceleration_for(self, demand) -> np.ndarray:
        """Joint accelerations [rad/s²] at the present state under ``demand`` [V] (the joints
        stuck now held)."""
        n = self.n_joints
        return np.array(self._rhs(self._x, _vector(demand, "demand", n) + self._m_rest)[n:2 * n])

    @property
    def current_limit(self) -> np.ndarray:
        """Present current limit of each amplifier [A]."""
        return np.array([r.limit for r in self.reserves])

    @property
    def stuck(self) -> tuple[bool, ...]:
        """Whether each joint is held at rest by stiction."""
        return tuple(self._stuck)

    @property
    def holding_torque(self) -> np.ndarray:
        """Friction torque [N·m] now holding each stuck joint at rest (0 if sliding)."""
        return np.array(self._holding(self._x, self._m))

    def kinetic_energy(self) -> float:
        """Kinetic energy of the links [J], ½·q̇ᵀM(q)q̇."""
        n, x = self.n_joints, self._x
        mb = self._mass_bias(tuple(x[0:n]) + (0.0,) * n)
        v = x[n:2 * n]
        total, k = 0.0, 0
        for i in range(n):
            for j in range(i, n):
                total += mb[k] * v[i] * v[j] if i == j else 2.0 * mb[k] * v[i] * v[j]
                k += 1
        return 0.5 * total

    def _stored_energy(self) -> float:
        e = self.kinetic_energy()
        if self.layout.inductance:
            ic = self.layout.current
            e += 0.5 * sum(la * self._x[ic + j] ** 2 for j, la in enumerate(self.params.motor.la))
        return e

    @property
    def energy(self) -> dict:
        """Energy terms since reset [J]: ``input`` ∫u·i, ``resistive`` ∫ra·i²,
        ``friction`` ∫τf·ω, and ``stored`` change of kinetic (+ magnetic) energy.
        Needs ``track_energy=True``."""
        if not self.layout.track_energy:
            raise RuntimeError("construct the Plant with track_energy=True to read energy")
        e = self.layout.energy
        return {"input": self._x[e], "resistive": self._x[e + 1], "friction": self._x[e + 2],
                "stored": self._stored_energy() - self._energy0}

    # ------------------------------------------------------------------ step
    def step(self, dt: float, demand) -> None:
        """Advance dt [s] with the amplifiers' demanded motor voltages [V] held."""
        try:
            good = 0.0 < dt < math.inf
        except TypeError:
            good = False
        if not good:
            raise ValueError(f"dt = {dt!r} must be a finite time > 0 s")
        self._u = _vector(demand, "demand", self.n_joints)
        self._m = self._u + self._m_rest
        t_end = self._t + dt
        if self.integrator == "solve_ivp":
            self._advance_ivp(dt)
        else:
            if dt != self._last_dt:
                self._last_dt = dt
                self._n = max(self.substeps, math.ceil(dt / self._h_max - 1e-9))
            h = dt / self._n
            for _ in range(self._n):
                self._advance_fixed(h)
        self._t = t_end

    def _mode(self, stuck, direction) -> tuple:
        """The mode tuple for stuck flags and sliding directions (see plant_equations)."""
        f = self.frictions
        return (self._u + tuple(stuck)
                + tuple(0.0 if s else fj.coulomb(d) for s, fj, d in zip(stuck, f, direction))
                + tuple(r.limit for r in self.reserves) + tuple(r.ready for r in self.reserves))

    def _update_mode(self) -> None:
        self._m = self._mode(self._stuck, self._dir)
        self._m_rest = self._m[self.n_joints:]

    def _release(self, must_move: int | None = None) -> None:
        """Choose which joints at rest stay stuck and which way the others slide.

        The joints at rest (the stuck ones, and ``must_move`` whose holding
        torque has just crossed break-away) obey the stick–slip complementarity
        of eq 4.3 all together: a stuck joint's holding torque lies in
        [−f2, f1]; a released joint slides in direction d with Coulomb term
        f(d) and does not accelerate the other way, d·q̈j ≥ 0. Releasing one joint changes
        the torque on the others through M(q), so the joints are not decided one
        at a time: every combination (stuck, +, −) of the k joints at rest (3^k)
        is tried, the most stuck first, and the consistent one — unique, since M
        is positive definite — taken; round-off at a boundary takes the least
        inconsistent.
        """
        at_rest = [j for j in self._sticky if self._stuck[j] or j == must_move]
        if not at_rest:
            return
        if must_move is None:  # the usual case, all held: the present mode is consistent
            hold = self._holding(self._x, self._m)
            f = self.frictions
            if all(-f[j].f_neg <= hold[j] <= f[j].f_pos for j in at_rest):
                return
        x, best, best_bad = self._x, None, math.inf
        n = self.n_joints
        forced = at_rest.index(must_move) if must_move is not None else None
        for choice in rest_modes(len(at_rest), forced):
            stuck, direction = list(self._stuck), list(self._dir)
            for j, d in zip(at_rest, choice):
                stuck[j], direction[j] = d == 0, d
            m = self._mode(stuck, direction)
            hold = self._holding(x, m) if any(stuck) else (0.0,) * n
            acc = self._rhs(x, m)[n:2 * n] if any(choice) else None
            bad = 0.0
            for j, d in zip(at_rest, choice):
                f = self.frictions[j]
                if d == 0:
                    bad += max(hold[j] - f.f_pos, -f.f_neg - hold[j], 0.0)
                elif d * acc[j] < 0.0:
                    # in torque terms: how hard the joint is pushed the other way
                    bad -= d * acc[j] * self._inertia(x, j)
            if bad < best_bad:
                best, best_bad = (stuck, direction), bad
                if bad == 0.0:
                    break
        self._stuck, self._dir = best
        self._update_mode()

    def _inertia(self, x: list, j: int) -> float:
        n = self.n_joints
        return self._mass_bias(tuple(x[0:n]) + (0.0,) * n)[self._diag[j]]

    def _settle(self, x: list) -> None:
        """Accept state x: clamp the reserves and switch current limits."""
        ir = self._reserve
        changed = False
        for j, r in enumerate(self.reserves):
            charge = x[ir + j]
            if 0.0 < charge < r.capacity or (r.ready and charge == r.capacity):
                r.charge = charge
                continue
            changed |= r.settle(charge)
            x[ir + j] = r.charge
        self._x = x
        if changed:
            self._update_mode()

    def _stick(self, x: list, j: int) -> None:
        x[self.n_joints + j] = 0.0
        self._stuck[j] = True
        self._dir[j] = 0
        self._update_mode()

    def _crossings(self, x1: list) -> list:
        """The sliding stiction joints whose velocity reached zero over the step."""
        n = self.n_joints
        return [j for j in self._sticky
                if not self._stuck[j] and self._dir[j] * x1[n + j] <= 0.0]

    def _advance_fixed(self, h: float) -> None:
        remaining = h
        for _ in range(_MAX_EVENTS_PER_STEP):
            if True in self._stuck:
                self._release()
            x0 = self._x
            x1 = self._step(self._rhs, x0, remaining, self._m)
            crossed = self._crossings(x1) if self._sticky else None
            if not crossed:
                self._settle(x1)
                return
            # the earliest velocity zero ends this part of the step
            hs, xs, j = min((*self._locate(x0, remaining, j, self._dir[j], x1), j)
                            for j in crossed)
            self._stick(xs, j)
            self._settle(xs)
            remaining -= hs
            if remaining <= 1e-12 * h:
                return
        raise RuntimeError(f"more than {_MAX_EVENTS_PER_STEP} stick/slip events in one step "
                           f"at t = {self._t:.6g} s")

    def _locate(self, x0, h, j, d, x1):
        """Step size in (0, h] at which joint j's velocity reaches zero (Illinois method).

        A joint released at rest this step starts at zero velocity: the root
        is then sought for d·q̇j(h)/h, whose value at h → 0 is d·q̇j'(0) > 0,
        so the start is not mistaken for the stop."""
        k = self.n_joints + j          # joint j's velocity in the state list
        from_rest = x0[k] == 0.0
        lo = 0.0
        glo = d * (self._rhs(x0, self._m)[k] if from_rest else x0[k])
        hi, ghi, xhi = h, d * x1[k] / (h if from_rest else 1.0), x1
        side = 0
        for _ in range(60):
            hm = (lo * ghi - hi * glo) / (ghi - glo)
            if not lo < hm < hi:  # a flat start (released with zero acceleration): bisect
                hm = 0.5 * (lo + hi)
            xm = self._step(self._rhs, x0, hm, self._m)
            vm = d * xm[k]
            gm = vm / hm if from_rest else vm
            if gm <= 0.0:
                hi, ghi, xhi = hm, gm, xm
                if -vm < _VELOCITY_TOL:
                    break
                if side == -1:
                    glo *= 0.5
                side = -1
            else:
                lo, glo = hm, gm
                if vm < _VELOCITY_TOL:
                    hi, xhi = hm, xm
                    break
                if side == 1:
                    ghi *= 0.5
                side = 1
            if hi - lo < 1e-15:
                break
        return hi, list(xhi)

    def _advance_ivp(self, dt: float) -> None:
        t, t_end = 0.0, dt
        for _ in range(_MAX_EVENTS_PER_STEP):
            self._release()
            kinds, events = self._events()
            t, x, k = ivp_segment(self._rhs, self._x, t, t_end, self._m, events, self.ivp_options)
            if k is None:
                self._settle(x)
                return
            kind, j = kinds[k]
            if kind == "stop":
                self._stick(x, j)
            elif kind == "break":
                self._x = x
                self._release(must_move=j)
            elif kind == "reserve":
                # the event lands within the root tolerance of the threshold: snap to it
                r = self.reserves[j]
                x[self.layout.reserve + j] = 0.0 if r.ready else r.capacity
            self._settle(x)
            if t >= t_end:
                return
        raise RuntimeError(f"more than {_MAX_EVENTS_PER_STEP} events in one step "
                           f"at t = {self._t:.6g} s")

    def _events(self):
        """Event functions for the present mode: velocity zeros, break-away, reserve.

        A break-away side is armed only while the holding torque is strictly
        inside it: a joint held exactly at a level (zero net push, e.g. a zero
        level with no torque) would otherwise fire at the segment's start
        without end; the next step's release check covers it."""
        kinds, events = [], []
        hold = self._holding(self._x, self._m)

        def add(kind, j, g, direction):
            g.direction = direction
            kinds.append((kind, j))
            events.append(g)

        for j, f in enumerate(self.frictions):
            if not f.sticks:
                continue
            if self._stuck[j]:
                if hold[j] < f.f_pos:
                    add("break", j, lambda y, j=j, f=f: self._holding(y, self._m)[j] - f.f_pos, 1)
                if hold[j] > -f.f_neg:
                    add("break", j, lambda y, j=j, f=f: self._holding(y, self._m)[j] + f.f_neg,
                        -1)
            else:
                add("stop", j, lambda y, k=self.n_joints + j: y[k], -self._dir[j])
        ir = self.layout.reserve
        for j, r in enumerate(self.reserves):
            if r.capacity <= 0.0:
                continue
            if r.ready:
                add("reserve", j, lambda y, k=ir + j: y[k], -1)
            else:
                add("reserve", j, lambda y, k=ir + j, c=r.capacity: y[k] - c, 1)
        return kinds, events


def rest_modes(n: int, forced: int | None):
    """Stick/slip choices (0 stuck, ±1 sliding) for n joints at rest, most stuck
    first (then in the order stuck, +, − per joint); the joint at index ``forced``
    is never stuck."""
    choices = sorted(itertools.product((0, 1, -1), repeat=n), key=lambda c: n - c.count(0))
    return [c for c in choices if forced is None or c[forced] != 0]


def _vector(value, name: str, n: int) -> tuple[float, ...]:
    """``value`` as n finite floats (one per joint), or a ValueError naming it."""
    try:
        if len(value) != n:
            raise ValueError
        if n == 2:           # the DD2lm's per-step path: no generator
            a = float(value[0])
            b = float(value[1])
            if -math.inf < a < math.inf and -math.inf < b < math.inf:
                return a, b
            out = (a, b)
        else:
            out = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        joints = ", ".join(f"joint{j}" for j in range(1, n + 1))
        count = {1: "one", 2: "two", 3: "three"}.get(n, str(n))
        raise ValueError(f"{name} must be {count} numbers ({joints}), got {value!r}") from None
    if not all(-math.inf < x < math.inf for x in out):
        raise ValueError(f"{name} = {out} must be finite")
    return out
