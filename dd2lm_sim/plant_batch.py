"""N simulated arms stepped at once: :class:`~dd2lm_sim.plant.Plant`'s equations over numpy arrays.

``BatchPlant(params_list, friction, model_file=...)`` holds one state per arm of an n-joint
arm (the DD2lm, or the arm of a bond-graph model file), each arm with its own parameters
(a Monte-Carlo sample), and ``step(dt, demand)`` advances them all with the (N, n)
demanded voltages held. It is the scalar plant arm by arm — the same state equations,
RK4 steps and stick/slip logic — written over arrays: per-arm masks say which joints are
stuck and which way the others slide, the stick–slip choice of eq 4.3 is made for every
arm at rest at once (:meth:`Plant._release`'s 3^k combinations of the k joints at rest,
most stuck first, evaluated for all arms with the same joints at rest and the first least
inconsistent taken), and a velocity zero is located inside the step per arm by the same
Illinois iteration, run on the arms that crossed with each arm's own bracket (an arm
whose root has converged is frozen while the others iterate). Every evaluation runs on
all N arms, masks choosing which results each arm takes (arrays of N are cheaper than
index lists). The rigid body is the model file's generated array code (``rigid_inverse``'s
``mass_bias``), bound per arm to its parameters and its ``model_values``.

The equations are those the scalar plant picks: the unrolled two-joint ones
(:func:`~dd2lm_sim.plant_equations.make_equations`) for two joints with one value for
every amplifier, else the n-joint ones (:func:`~dd2lm_sim.plant_equations.make_equations_n`:
the stuck joints' rows dropped from M(q)·q̈ = τ, solved by Cholesky, here once per
stuck pattern present). The result equals the scalar plant's to round-off (numpy's
sin/cos against libm's, ~1e-16 relative; the unit tests check 1e-9 over closed-loop
runs). One difference, at a measure-zero tie: when two joints' velocities reach zero at
the very same located instant, the lower joint is taken first (the scalar plant compares
the states then).

Supported: integrators ``rk4`` and ``euler``, friction ``none``/``viscous``/``stiction``
per joint (the same laws for every arm), the amplifier's voltage and current limits (one
value or one per joint) or none; not armature inductance or energy tracking.
"""
from __future__ import annotations

import math

import numpy as np

from dd2lm_sim.amplifier import joint_value
from dd2lm_sim.friction import joint_frictions
from dd2lm_sim.plant import rest_modes

_MAX_EVENTS_PER_STEP = 50
_VELOCITY_TOL = 1e-10  # rad/s, as the scalar plant


def _column(values) -> np.ndarray:
    return np.array([float(v) for v in values])


class BatchPlant:
    """N arms (q, q̇, charge reserves) under the amplifiers' demanded voltages; see module doc.

    ``params_list``: one :class:`~dd2lm_sim.params.Params` per arm (all of n joints);
    ``friction``: one model name or one per joint; ``model_file``: the bond-graph file of
    the rigid body (default: the DD2lm's); ``model_values``: per arm, numbers for the
    file's numeric parameters (name -> value; None: the file's, see
    :mod:`dd2lm_sim.arm_variant`); ``amplifier`` False drives the armatures with the demand
    itself. State arrays have shape (N,); ``q``, ``v``, ``applied_voltage``,
    ``current_limit`` (N, n).
    """

    def __init__(self, params_list, friction="viscous", integrator: str = "rk4", substeps: int = 1,
                 model_file=None, amplifier: bool = True, model_values=None):
        params_list = list(params_list)
        if not params_list:
            raise ValueError("params_list is empty: a batch needs at least one arm")
        if integrator not in ("rk4", "euler"):
            raise ValueError(f"integrator '{integrator}' is not one of rk4, euler (the batch plant)")
        if not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"substeps = {substeps!r} must be an integer >= 1")
        model_values = [{}] * len(params_list) if model_values is None else list(model_values)
        if len(model_values) != len(params_list):
            raise ValueError(f"model_values: {len(model_values)} given for {len(params_list)} arms")
        nj = params_list[0].n_joints
        for i, p in enumerate(params_list):
            if p.n_joints != nj:
                raise ValueError(f"arm {i}: {p.n_joints} joints, arm 0 {nj}: the arms of a batch "
                                 "have the same joints")
            if p.motor.inductance:
                raise ValueError(f"arm {i}: motor.inductance = true is not modelled by the batch plant")
            if p.arm.rotor_inertia:
                raise ValueError(f"arm {i}: arm.rotor_inertia = true: the bond-graph model neglects it")
        self.n, self.nj = len(params_list), nj
        self.params_list = params_list
        self.integrator, self.substeps, self.amplifier = integrator, substeps, bool(amplifier)
        J = range(nj)
        shared = all(isinstance(getattr(p.amplifier, k), float) for p in params_list
                     for k in ("v_max", "i_cont", "i_peak", "t_peak"))
        self._pair = nj == 2 and shared            # the scalar plant's choice of equations
        per_arm = [joint_frictions(friction, p) for p in params_list]
        self.models = tuple(per_arm[0][j].model for j in J)
        self._sticky = tuple(j for j in J if per_arm[0][j].sticks)
        col = _column
        self._slope = [col(f[j].slope for f in per_arm) for j in J]
        self._f_pos = [col(f[j].f_pos for f in per_arm) for j in J]
        self._f_neg = [col(f[j].f_neg for f in per_arm) for j in J]
        self._k2 = [col(p.motor.k2[j] for p in params_list) for j in J]
        self._ra = [col(p.motor.ra[j] for p in params_list) for j in J]
        amp = [p.amplifier for p in params_list]

        def per_joint(key, j):
            return col(joint_value(getattr(a, key), j) for a in amp)
        inf = np.full(self.n, math.inf)
        self._v_max = [per_joint("v_max", j) if self.amplifier else inf for j in J]
        self._i_cont = [per_joint("i_cont", j) for j in J]
        self._cap_rhs = [np.maximum(per_joint("i_peak", j) - self._i_cont[j], 0.0) * per_joint("t_peak", j)
                         for j in J]
        i_peak = [np.maximum(per_joint("i_peak", j), self._i_cont[j]) for j in J]
        if self.amplifier:
            self._i_peak = i_peak
            self._capacity = [(i_peak[j] - self._i_cont[j]) * per_joint("t_peak", j) for j in J]
        else:   # NoCurrentLimit: no limit, no reserve
            self._i_peak, self._capacity = [inf] * nj, [np.zeros(self.n)] * nj
        from dd2lm_sim.bondgraph.numeric import generated_form_module, parameter_values

        module = generated_form_module("rigid_inverse", model_file, arrays=True)
        values = [parameter_values(module, p, o) for p, o in zip(params_list, model_values)]
        self._arms = _Arms(self, module, {k: np.array([v[k] for v in values]) for k in module.PARAMETERS})
        self._last_dt, self._n_sub = None, 1
        self.reset()

    # ----------------------------------------------------------------- state
    def reset(self, q=None, v=None, t: float = 0.0) -> None:
        """Every arm at q [rad] with velocities v [rad/s] (one per joint, or (N, n) arrays;
        default zeros), motors unpowered."""
        nj = self.nj
        q = np.broadcast_to(np.asarray(0.0 if q is None else q, float), (self.n, nj))
        v = np.broadcast_to(np.asarray(0.0 if v is None else v, float), (self.n, nj))
        x = np.zeros((3 * nj, self.n))
        x[0:nj], x[nj:2 * nj] = q.T, v.T
        for j in range(nj):
            x[2 * nj + j] = self._capacity[j]     # full reserves (none without the amplifier)
        self._ready = [self._capacity[j] > 0.0 if self.amplifier else np.ones(self.n, bool)
                       for j in range(nj)]
        self._x = x
        self.t = float(t)
        self._u = np.zeros((nj, self.n))
        self._stuck = [np.zeros(self.n, bool) for _ in range(nj)]
        for j in self._sticky:
            self._stuck[j] = v[:, j] == 0.0
        self._dir = [np.sign(v[:, j]) for j in range(nj)]
        self._update_mode()

    @property
    def q(self) -> np.ndarray:
        """Joint angles [rad], (N, n)."""
        return self._x[0:self.nj].T.copy()

    @property
    def v(self) -> np.ndarray:
        """Joint velocities [rad/s], (N, n)."""
        return self._x[self.nj:2 * self.nj].T.copy()

    @property
    def stuck(self) -> np.ndarray:
        """(N, n) flags: each joint held at rest by stiction."""
        return np.stack(self._stuck, axis=1)

    @property
    def current_limit(self) -> np.ndarray:
        """Present current limit of each amplifier [A], (N, n)."""
        return np.stack([np.where(self._ready[j], self._i_peak[j], self._i_cont[j])
                         for j in range(self.nj)], axis=1)

    @property
    def applied_voltage(self) -> np.ndarray:
        """Armature voltages the amplifiers apply now [V], (N, n) (under the last demand)."""
        return np.stack(self._arms.electrical(self._x, self._m)[0], axis=1)

    # ------------------------------------------------------------------ mode
    def _mode(self, stuck, direction) -> tuple:
        """The mode tuple of plant_equations (arrays of N) for stuck flags and directions:
        demands, stuck flags, Coulomb terms, current limits, reserve flags (n of each)."""
        J = range(self.nj)
        cf = [np.where(stuck[j], 0.0, np.where(direction[j] > 0, self._f_pos[j], -self._f_neg[j]))
              if j in self._sticky else np.zeros(self.n) for j in J]
        lim = [np.where(self._ready[j], self._i_peak[j], self._i_cont[j]) for j in J]
        return (*self._u, *stuck, *cf, *lim, *self._ready)

    def _update_mode(self) -> None:
        self._m = self._mode(self._stuck, self._dir)
        self._arms.forget_patterns()         # the stuck flags may have changed in place

    # ------------------------------------------------------------------ step
    def step(self, dt: float, demand) -> None:
        """Advance dt [s] with the (N, n) demanded motor voltages [V] held."""
        if not (isinstance(dt, (int, float)) and 0.0 < dt < math.inf):
            raise ValueError(f"dt = {dt!r} must be a finite time > 0 s")
        demand = np.asarray(demand, float)
        if demand.shape != (self.n, self.nj) or not np.isfinite(demand).all():
            raise ValueError(f"demand must be finite voltages of shape ({self.n}, {self.nj}), "
                             f"got shape {demand.shape}")
        self._u = demand.T.copy()
        self._update_mode()
        if dt != self._last_dt:
            self._last_dt, self._n_sub = dt, self.substeps
        h = dt / self._n_sub
        with np.errstate(divide="ignore", invalid="ignore"):
            for _ in range(self._n_sub):
                self._advance_fixed(h)
        self.t += dt

    def _advance_fixed(self, h: float, remaining=None, depth: int = 0) -> None:
        """Advance every arm by h [s] (``remaining`` of it, per arm): one step to the end or to
        the first velocity zero, then the arms with part of the step left go on as a subset
        (their own parameters bound: the others are not evaluated again)."""
        if depth >= _MAX_EVENTS_PER_STEP:
            raise RuntimeError(f"more than {_MAX_EVENTS_PER_STEP} stick/slip events in one step "
                               f"at t = {self.t:.6g} s")
        nj = self.nj
        remaining = np.full(self.n, h) if remaining is None else remaining
        if self._sticky:
            self._release()
        x0 = self._x
        x1 = self._arms.step(x0, remaining, self._m)
        crossed = {j: ~self._stuck[j] & (self._dir[j] * x1[nj + j] <= 0.0) for j in self._sticky}
        hit = np.zeros(self.n, bool)
        for c in crossed.values():
            hit |= c
        if not hit.any():
            self._settle(x1)
            return
        x = np.where(hit, x0, x1)
        located = {j: self._locate(x0, remaining, j, x1, c) for j, c in crossed.items() if c.any()}
        first, earliest = np.full(self.n, -1), np.full(self.n, math.inf)
        for j, (hj, _) in located.items():            # the earliest zero; a tie: the lower joint
            earlier = crossed[j] & (hj < earliest)
            first, earliest = np.where(earlier, j, first), np.where(earlier, hj, earliest)
        hs = np.zeros(self.n)
        for j, (hj, xj) in located.items():
            taken = first == j
            if taken.any():
                x = np.where(taken, xj, x)
                x[nj + j] = np.where(taken, 0.0, x[nj + j])
                self._stuck[j] = self._stuck[j] | taken
                self._dir[j] = np.where(taken, 0.0, self._dir[j])
                hs = np.where(taken, hj, hs)
        remaining = remaining - hs
        self._settle(x)
        going = np.flatnonzero(hit & (remaining > 1e-12 * h))
        if len(going):
            rest = self._subset(going)
            rest._advance_fixed(h, remaining[going], depth + 1)
            self._adopt(going, rest)

    _COLUMNS = ("_slope", "_f_pos", "_f_neg", "_k2", "_ra", "_v_max", "_i_cont", "_cap_rhs",
                "_i_peak", "_capacity")

    def _subset(self, idx) -> "BatchPlant":
        """A plant of the arms ``idx`` in their present state and mode (for the rest of a step)."""
        sub = object.__new__(BatchPlant)
        sub.n, sub.nj, sub.params_list = len(idx), self.nj, None
        sub.integrator, sub.substeps, sub.amplifier = self.integrator, self.substeps, self.amplifier
        sub.models, sub._sticky, sub._pair, sub.t = self.models, self._sticky, self._pair, self.t
        for name in self._COLUMNS:
            setattr(sub, name, [c[idx] for c in getattr(self, name)])
        sub._arms = self._arms.take(idx)
        sub._x, sub._u = self._x[:, idx], self._u[:, idx]
        sub._stuck = [s_[idx] for s_ in self._stuck]
        sub._dir = [d[idx] for d in self._dir]
        sub._ready = [r[idx] for r in self._ready]
        sub._last_dt, sub._n_sub = self._last_dt, self._n_sub
        sub._update_mode()
        return sub

    def _adopt(self, idx, sub: "BatchPlant") -> None:
        """Take the state and mode of the arms ``idx`` from their subset plant ``sub``."""
        self._x[:, idx] = sub._x
        for j in range(self.nj):
            self._stuck[j][idx] = sub._stuck[j]
            self._dir[j][idx] = sub._dir[j]
            self._ready[j][idx] = sub._ready[j]
        self._update_mode()

    def _settle(self, x) -> None:
        """Accept state x: clamp the reserves and switch current limits."""
        self._x = x
        if self.amplifier:
            ir = 2 * self.nj
            for j in range(self.nj):
                cap = self._capacity[j]
                charge = np.where(x[ir + j] <= 0.0, 0.0, np.where(x[ir + j] >= cap, cap, x[ir + j]))
                x[ir + j] = charge
                ready = self._ready[j]
                self._ready[j] = np.where(ready & (charge <= 0.0), False,
                                          np.where(~ready & (cap > 0.0) & (charge >= cap), True, ready))
        self._update_mode()

    def _release(self) -> None:
        """:meth:`Plant._release` for every arm with a joint at rest, at once: the arms whose
        stuck joints are held stay so; the others, grouped by their joints at rest, try every
        stick/slip choice (the inputs, currents and M(q) are the same for every choice, so
        they are formed once) and take the first least inconsistent."""
        nj, stuck, arms = self.nj, self._stuck, self._arms
        at_rest_any = np.zeros(self.n, bool)
        for j in self._sticky:
            at_rest_any |= stuck[j]
        if not at_rest_any.any():
            return
        x = self._x
        hold = arms.holding(x, self._m)
        held = np.ones(self.n, bool)
        for j in self._sticky:
            held &= ~stuck[j] | ((-self._f_neg[j] <= hold[j]) & (hold[j] <= self._f_pos[j]))
        decide = at_rest_any & ~held
        if not decide.any():
            return
        hold_i = arms.electrical(x, self._m)[1]      # holding's currents
        rhs_i = arms.currents(x, self._m)            # rhs's currents (the same values)
        mb = [np.broadcast_to(c, (self.n,)) for c in arms.mass_bias(x[:2 * nj])]
        code = np.zeros(self.n, int)
        for j in self._sticky:
            code += stuck[j].astype(int) << j
        new_stuck, new_dir = [s.copy() for s in stuck], [d.copy() for d in self._dir]
        for pattern in np.unique(code[decide]):
            at_rest = tuple(j for j in self._sticky if (pattern >> j) & 1)
            idx = np.flatnonzero(decide & (code == pattern))
            choices = rest_modes(len(at_rest), None)
            bads = [self._inconsistency(idx, at_rest, choice, mb, hold_i, rhs_i) for choice in choices]
            best = np.argmin(np.array(bads), axis=0)
            for k, j in enumerate(at_rest):
                chosen = np.array([c[k] for c in choices])[best]
                new_stuck[j][idx] = chosen == 0
                new_dir[j][idx] = chosen.astype(float)
        self._stuck, self._dir = new_stuck, new_dir
        self._update_mode()

    def _inconsistency(self, idx, at_rest, choice, mb, hold_i, rhs_i) -> np.ndarray:
        """How far the arms ``idx`` (their joints ``at_rest`` stuck, the others sliding) are from
        eq 4.3 under ``choice`` (0 stuck, ±1 sliding per joint at rest), as Plant._release
        measures it: a stuck joint's holding torque outside [−f2, f1], a released joint pushed
        the other way (in torque terms) [N·m]; 0 when consistent."""
        nj, J = self.nj, range(self.nj)
        st = [np.zeros(len(idx), bool) for _ in J]
        di = [self._dir[j][idx] for j in J]
        for j, d in zip(at_rest, choice):
            st[j] = np.full(len(idx), d == 0)
            di[j] = np.full(len(idx), float(d))
        f_pos, f_neg = [f[idx] for f in self._f_pos], [f[idx] for f in self._f_neg]
        cf = [np.where(st[j], 0.0, np.where(di[j] > 0, f_pos[j], -f_neg[j])) if j in self._sticky
              else np.zeros(len(idx)) for j in J]
        m = [c[idx] for c in mb]
        k2, b = [k[idx] for k in self._k2], [s_[idx] for s_ in self._slope]
        v = [self._x[nj + j, idx] for j in J]
        tri = nj * (nj + 1) // 2
        stuck_set = [j for j, d in zip(at_rest, choice) if d == 0]
        hold_t = [k2[j] * hold_i[j][idx] - m[tri + j] for j in J]
        if stuck_set:
            h = self._arms.held(m, hold_t, [hold_t[j] - b[j] * v[j] - cf[j] for j in J], st, stuck_set)
        if any(choice):
            tt = [k2[j] * rhs_i[j][idx] - (b[j] * v[j] + cf[j]) - m[tri + j] for j in J]
            acc = self._arms.accelerations(m, tt, st, stuck_set)
        bad = np.zeros(len(idx))
        for j, d in zip(at_rest, choice):
            if d == 0:
                bad = bad + np.maximum(np.maximum(h[j] - f_pos[j], -f_neg[j] - h[j]), 0.0)
            else:
                push = d * acc[j]
                bad = np.where(push < 0.0, bad - push * m[self._arms.diag[j]], bad)
        return bad

    def _locate(self, x0, h, j, x1, arms):
        """Per arm of ``arms``: the step size in (0, h] at which joint j's velocity reaches zero
        and the state there (:meth:`Plant._locate`'s Illinois iteration, every arm its own),
        as (N,) and (3n, N) arrays (the other arms' entries are h and x1)."""
        idx = np.flatnonzero(arms)
        sub = self._arms.take(idx)
        m = tuple(c[idx] for c in self._m)
        hs, xs = _locate_in(sub, x0[:, idx], h[idx], self.nj + j, x1[:, idx], m, self._dir[j][idx])
        h_all, x_all = h.copy(), x1.copy()
        h_all[idx], x_all[:, idx] = hs, xs
        return h_all, x_all


def _locate_in(arms, x0, h, k, x1, m, d):
    """The Illinois iteration for the velocity x[k] on the arms ``arms`` (an :class:`_Arms`),
    all of them live."""
    from_rest = x0[k] == 0.0
    lo = np.zeros(len(h))
    glo = d * np.where(from_rest, arms.rhs(x0, m)[k], x0[k])
    hi, ghi, xhi = h.copy(), d * x1[k] / np.where(from_rest, h, 1.0), x1.copy()
    side = np.zeros(len(h))
    live = np.ones(len(h), bool)
    for _ in range(60):
        hm = (lo * ghi - hi * glo) / (ghi - glo)
        hm = np.where((lo < hm) & (hm < hi), hm, 0.5 * (lo + hi))
        hm = np.where(live, hm, hi)
        xm = arms.step(x0, hm, m)
        vm = d * xm[k]
        gm = np.where(from_rest, vm / hm, vm)
        neg = live & (gm <= 0.0)
        pos = live & ~(gm <= 0.0)
        hi = np.where(neg, hm, hi)
        ghi = np.where(neg, gm, ghi)
        stop_neg = neg & (-vm < _VELOCITY_TOL)
        glo = np.where(neg & ~stop_neg & (side == -1), glo * 0.5, glo)
        lo = np.where(pos, hm, lo)
        glo = np.where(pos, gm, glo)
        stop_pos = pos & (vm < _VELOCITY_TOL)
        hi = np.where(stop_pos, hm, hi)
        xhi = np.where(neg | stop_pos, xm, xhi)
        ghi = np.where(pos & ~stop_pos & (side == 1), ghi * 0.5, ghi)
        side = np.where(neg & ~stop_neg, -1.0, np.where(pos & ~stop_pos, 1.0, side))
        live = live & ~stop_neg & ~stop_pos
        live &= ~(hi - lo < 1e-15)
        if not live.any():
            break
    return hi, xhi


class _Arms:
    """The equations of a set of arms: their parameter columns and their rigid body (the
    generated array code bound to their parameters); ``take(idx)`` is the subset ``idx``.
    Per-joint values are lists of n arrays; the mode tuple is :meth:`BatchPlant._mode`'s."""

    def __init__(self, plant, module, values: dict, idx=None):
        sel = slice(None) if idx is None else idx
        self.module, self.values, self.integrator = module, values, plant.integrator
        self._plant, self._idx = plant, idx
        self.nj = nj = plant.nj
        self._pair = plant._pair
        for name in ("_k2", "_ra", "_slope", "_v_max", "_i_cont", "_cap_rhs"):
            setattr(self, name, [c[sel] for c in getattr(plant, name)])
        self.n = len(self._k2[0])
        self.mass_bias = module.bind({k: v[sel] for k, v in values.items()}).mass_bias
        self.tri = nj * (nj + 1) // 2
        self.diag = [j * nj - j * (j - 1) // 2 for j in range(nj)]   # M[j][j] in mass_bias's order
        self._pairs = [[self.diag[min(i, j)] + abs(j - i) for j in range(nj)] for i in range(nj)]
        self.forget_patterns()

    def forget_patterns(self) -> None:
        """Drop the kept stuck patterns (a new mode)."""
        self._last_patterns = ((), None)

    def take(self, idx) -> "_Arms":
        """The arms ``idx`` of this set (indices into it)."""
        return _Arms(self._plant, self.module, self.values, idx if self._idx is None else self._idx[idx])

    def electrical(self, x, m):
        """([ua_j], [i_j]) [V, A], as :func:`dd2lm_sim.amplifier.amplifier_output` gives them."""
        nj = self.nj
        ua, cur = [], []
        for j in range(nj):
            vmax = self._v_max[j]
            e = self._k2[j] * x[nj + j]
            lo = e - self._ra[j] * m[3 * nj + j]
            hi = e + self._ra[j] * m[3 * nj + j]
            lo = np.where(lo < -vmax, -vmax, lo)
            hi = np.where(hi > vmax, vmax, hi)
            d = m[j]
            a = np.where(d < lo, lo, np.where(d > hi, hi, d))
            ua.append(a)
            cur.append((a - e) / self._ra[j])
        return ua, cur

    def currents(self, x, m):
        """Armature currents [A] as plant_equations' rhs forms them: the demand within
        ±v_max, then within the current limit's band k2·ω ± ra·i_lim, then ±v_max (min/max
        give plant_equations' branches exactly: the band is never empty)."""
        nj = self.nj
        out = []
        for j in range(nj):
            vmax = self._v_max[j]
            e = self._k2[j] * x[nj + j]
            band = self._ra[j] * m[3 * nj + j]
            ua = np.maximum(np.minimum(m[j], vmax), -vmax)
            ua = np.minimum(np.maximum(ua, e - band), e + band)
            ua = np.maximum(np.minimum(ua, vmax), -vmax)
            out.append((ua - e) / self._ra[j])
        return out

    def rhs(self, x, m) -> np.ndarray:
        """ẋ (3n, N) as plant_equations' rhs (the same operations, in the same order)."""
        nj, J = self.nj, range(self.nj)
        stuck, cf = m[nj:2 * nj], m[2 * nj:3 * nj]
        cur = self.currents(x, m)
        mb = self.mass_bias(x[:2 * nj])
        t = [self._k2[j] * cur[j] - (self._slope[j] * x[nj + j] + cf[j]) - mb[self.tri + j] for j in J]
        out = np.empty((3 * nj, self.n))
        out[0:nj] = x[nj:2 * nj]
        for j, a in enumerate(self.accelerations(mb, t, stuck)):
            out[nj + j] = a
        for j in J:
            r = self._i_cont[j] - np.abs(cur[j])
            out[2 * nj + j] = np.where(m[4 * nj + j] & (r > 0.0) & (x[2 * nj + j] >= self._cap_rhs[j]), 0.0, r)
        return out

    def holding(self, x, m):
        """Friction torques [N·m] holding the stuck joints at rest (0 where sliding)."""
        nj, J = self.nj, range(self.nj)
        stuck, cf = m[nj:2 * nj], m[2 * nj:3 * nj]
        cur = self.electrical(x, m)[1]
        mb = self.mass_bias(x[:2 * nj])
        t = [self._k2[j] * cur[j] - mb[self.tri + j] for j in J]
        return self.held(mb, t, [t[j] - self._slope[j] * x[nj + j] - cf[j] for j in J], stuck)

    def held(self, mb, t, rest, stuck, stuck_set=None):
        """The holding torques [N·m] of the stuck joints (0 elsewhere) for the joint torques t
        without friction and ``rest`` = t − b·ω − Coulomb term: the free joints accelerate
        under ``rest`` with the stuck ones held. ``stuck_set``: the stuck joints when every
        arm has the same (else found per arm from ``stuck``)."""
        if self._pair:
            m11, m12, m22 = mb[0], mb[1], mb[2]
            s1, s2 = stuck
            a2 = rest[1] / m22
            a1 = rest[0] / m11
            return (np.where(s1, np.where(s2, t[0], t[0] - m12 * a2), 0.0),
                    np.where(s2, np.where(s1, t[1], t[1] - m12 * a1), 0.0))
        out = [np.zeros(self.n) for _ in range(self.nj)] if stuck_set is None else [None] * self.nj
        for free, on in self._patterns(stuck, stuck_set):
            a = self._solve(mb, rest, free)
            for j in range(self.nj):
                if j in free:
                    continue
                acc = 0.0
                for f in free:
                    acc = acc + mb[self._pairs[j][f]] * a[f]
                h = t[j] - acc
                out[j] = h if on is None else np.where(on, h, out[j])
        return out

    def accelerations(self, mb, t, stuck, stuck_set=None):
        """Joint accelerations [rad/s²] for net torques t [N·m]: a stuck joint's is zero and
        the free ones obey their rows of M(q)·q̈ = t (plant_equations' cases, chosen per arm);
        ``stuck_set`` as in :meth:`held`."""
        if self._pair:
            return _accelerations(t[0], t[1], mb[0], mb[1], mb[2], stuck[0], stuck[1])
        out = None
        for free, on in self._patterns(stuck, stuck_set):
            a = self._solve(mb, t, free)
            out = a if on is None else [np.where(on, a[j], out[j]) for j in range(self.nj)]
        return out

    def _patterns(self, stuck, stuck_set):
        """(free joints, the arms that have them or None for all) for the stuck patterns
        present; the all-free pattern first. A mode's stuck flags are the same over a step's
        evaluations: the last ones' patterns are kept (by identity)."""
        J = range(self.nj)
        if stuck_set is not None:
            return [([j for j in J if j not in stuck_set], None)]
        cached, patterns = self._last_patterns
        if len(cached) == len(stuck) and all(a is b for a, b in zip(cached, stuck)):
            return patterns
        code = np.zeros(self.n, int)
        for j in J:
            code += np.asarray(stuck[j]).astype(int) << j
        present = np.flatnonzero(np.bincount(code, minlength=1))
        if len(present) == 1:
            patterns = [([j for j in J if not (present[0] >> j) & 1], None)]
        else:
            patterns = [(list(J), None)]
            patterns += [([j for j in J if not (p >> j) & 1], code == p) for p in present if p]
        self._last_patterns = (tuple(stuck), patterns)
        return patterns

    def _solve(self, mb, t, free):
        """q̈ of the ``free`` joints from M_ff·a_f = t_f (Cholesky, plant_equations' solve
        over arrays), 0.0 for the others."""
        a = [0.0] * self.nj
        k = len(free)
        pairs = self._pairs
        L = [[0.0] * k for _ in range(k)]
        for r in range(k):
            for c in range(r + 1):
                acc = mb[pairs[free[r]][free[c]]]
                for p in range(c):
                    acc = acc - L[r][p] * L[c][p]
                L[r][c] = np.sqrt(acc) if r == c else acc / L[c][c]
        y = [0.0] * k
        for r in range(k):
            acc = t[free[r]]
            for p in range(r):
                acc = acc - L[r][p] * y[p]
            y[r] = acc / L[r][r]
        for r in range(k - 1, -1, -1):
            acc = y[r]
            for p in range(r + 1, k):
                acc = acc - L[p][r] * a[free[p]]
            a[free[r]] = acc / L[r][r]
        return a

    def step(self, x, h, m) -> np.ndarray:
        """One RK4 (or Euler) step of h [s] per arm (an array of N) from x (3n, N)."""
        if self.integrator == "euler":
            return x + h * self.rhs(x, m)
        hh = 0.5 * h
        k1 = self.rhs(x, m)
        k2 = self.rhs(x + hh * k1, m)
        k3 = self.rhs(x + hh * k2, m)
        k4 = self.rhs(x + h * k3, m)
        return x + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)


def _accelerations(t1, t2, m11, m12, m22, s1, s2):
    """Two joints' accelerations [rad/s²] for net torques t [N·m]: a stuck joint's is zero and
    the other obeys its own row (plant_equations.make_equations' three cases, chosen per arm)."""
    det = m11 * m22 - m12 * m12
    a1 = (m22 * t1 - m12 * t2) / det
    a2 = (m11 * t2 - m12 * t1) / det
    if s1.any() or s2.any():
        a1 = np.where(s1, 0.0, np.where(s2, t1 / m11, a1))
        a2 = np.where(s2, 0.0, np.where(s1, t2 / m22, a2))
    return a1, a2
