"""N simulated arms stepped at once: :class:`~dd2lm_sim.plant.Plant`'s equations over numpy arrays.

``BatchPlant(params_list, friction)`` holds one state per arm, each arm with
its own parameters (a Monte-Carlo sample), and ``step(dt, demand)`` advances
them all with the (N, 2) demanded voltages held. It is the scalar plant arm
by arm — the same state equations, RK4 steps and stick/slip logic — written
over arrays: per-arm masks say which joints are stuck and which way the
others slide, the stick–slip choice of eq 4.3 is made for every arm at rest
at once (:meth:`Plant._release`'s nine combinations, evaluated for all arms
and the least inconsistent taken), and a velocity zero is located inside the
step per arm by the same Illinois iteration, run on the arms that crossed
with each arm's own bracket (an arm whose root has converged is frozen while
the others iterate). Every evaluation runs on all N arms, masks choosing
which results each arm takes (arrays of N are cheaper than index lists). The result equals the scalar plant's to round-off
(numpy's sin/cos against libm's, ~1e-16 relative; the unit test checks
1e-9 over closed-loop runs). One difference, at a measure-zero tie: when
both joints' velocities reach zero at the very same located instant, joint 1
is taken first (the scalar plant compares the states then).

Supported: two joints (the DD2lm), integrators ``rk4`` and ``euler``, friction
``none``/``viscous``/``stiction`` per joint (the same laws for every arm), the
amplifier's voltage and current limits (one value for both amplifiers) or none;
not armature inductance or energy tracking.
"""
from __future__ import annotations

import math

import numpy as np

from dd2lm_sim.friction import joint_frictions

_MAX_EVENTS_PER_STEP = 50
_VELOCITY_TOL = 1e-10  # rad/s, as the scalar plant
#: stick/slip choices (0 stuck, ±1 sliding) for one or two joints at rest, most stuck first
_REST_MODES = {1: ((0,), (1,), (-1,)),
               2: ((0, 0), (0, 1), (0, -1), (1, 0), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1))}


def _column(values) -> np.ndarray:
    return np.array([float(v) for v in values])


class BatchPlant:
    """N arms (q, q̇, charge reserves) under the amplifiers' demanded voltages; see module doc.

    ``params_list``: one :class:`~dd2lm_sim.params.Params` per arm; ``friction``: one model
    name or a pair per joint; ``amplifier`` False drives the armatures with the demand itself.
    State arrays have shape (N,); ``q``, ``v``, ``applied_voltage``, ``current_limit`` (N, 2).
    """

    def __init__(self, params_list, friction="viscous", integrator: str = "rk4", substeps: int = 1,
                 model_file=None, amplifier: bool = True):
        params_list = list(params_list)
        if not params_list:
            raise ValueError("params_list is empty: a batch needs at least one arm")
        if integrator not in ("rk4", "euler"):
            raise ValueError(f"integrator '{integrator}' is not one of rk4, euler (the batch plant)")
        if not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"substeps = {substeps!r} must be an integer >= 1")
        for i, p in enumerate(params_list):
            if p.n_joints != 2:
                raise ValueError(f"arm {i}: {p.n_joints} joints: the batch plant is the DD2lm's two "
                                 "joints (use Plant for n joints)")
            if not all(isinstance(getattr(p.amplifier, k), float) for k in ("v_max", "i_cont", "i_peak", "t_peak")):
                raise ValueError(f"arm {i}: per-joint amplifier values are not modelled by the batch "
                                 "plant (give one value for both amplifiers)")
            if p.motor.inductance:
                raise ValueError(f"arm {i}: motor.inductance = true is not modelled by the batch plant")
            if p.arm.rotor_inertia:
                raise ValueError(f"arm {i}: arm.rotor_inertia = true: the bond-graph model neglects it")
        self.n = len(params_list)
        self.params_list = params_list
        self.integrator, self.substeps, self.amplifier = integrator, substeps, bool(amplifier)
        per_arm = [joint_frictions(friction, p) for p in params_list]
        self.models = (per_arm[0][0].model, per_arm[0][1].model)
        self._sticky = tuple(j for j in (0, 1) if per_arm[0][j].sticks)
        col = _column
        self._slope = [col(f[j].slope for f in per_arm) for j in (0, 1)]
        self._f_pos = [col(f[j].f_pos for f in per_arm) for j in (0, 1)]
        self._f_neg = [col(f[j].f_neg for f in per_arm) for j in (0, 1)]
        self._k2 = [col(p.motor.k2[j] for p in params_list) for j in (0, 1)]
        self._ra = [col(p.motor.ra[j] for p in params_list) for j in (0, 1)]
        amp = [p.amplifier for p in params_list]
        self._v_max = col(a.v_max for a in amp) if self.amplifier else np.full(self.n, math.inf)
        self._i_cont = col(a.i_cont for a in amp)
        self._cap_rhs = col(max(a.i_peak - a.i_cont, 0.0) * a.t_peak for a in amp)
        i_peak = col(max(a.i_peak, a.i_cont) for a in amp)
        if self.amplifier:
            self._i_peak, self._capacity = i_peak, (i_peak - self._i_cont) * col(a.t_peak for a in amp)
        else:   # NoCurrentLimit: no limit, no reserve
            self._i_peak, self._capacity = np.full(self.n, math.inf), np.zeros(self.n)
        from dd2lm_sim.bondgraph.numeric import generated_form_module, parameter_values

        module = generated_form_module("rigid_inverse", model_file, arrays=True)
        values = [parameter_values(module, p) for p in params_list]
        self._arms = _Arms(self, module, {k: np.array([v[k] for v in values]) for k in module.PARAMETERS})
        self._mass_bias = self._arms._mass_bias
        self._last_dt, self._n_sub = None, 1
        self.reset()

    # ----------------------------------------------------------------- state
    def reset(self, q=(0.0, 0.0), v=(0.0, 0.0), t: float = 0.0) -> None:
        """Every arm at q [rad] with velocities v [rad/s] (pairs, or (N, 2) arrays), motors unpowered."""
        q = np.broadcast_to(np.asarray(q, float), (self.n, 2))
        v = np.broadcast_to(np.asarray(v, float), (self.n, 2))
        x = np.zeros((6, self.n))
        x[0], x[1], x[2], x[3] = q[:, 0], q[:, 1], v[:, 0], v[:, 1]
        x[4], x[5] = self._capacity, self._capacity   # full reserves (none without the amplifier)
        self._ready = [self._capacity > 0.0 if self.amplifier else np.ones(self.n, bool) for _ in (0, 1)]
        self._x = x
        self.t = float(t)
        self._u = np.zeros((2, self.n))
        self._stuck = [np.zeros(self.n, bool) for _ in (0, 1)]
        for j in self._sticky:
            self._stuck[j] = v[:, j] == 0.0
        self._dir = [np.sign(v[:, j]) for j in (0, 1)]
        self._update_mode()

    @property
    def q(self) -> np.ndarray:
        """Joint angles [rad], (N, 2)."""
        return self._x[0:2].T.copy()

    @property
    def v(self) -> np.ndarray:
        """Joint velocities [rad/s], (N, 2)."""
        return self._x[2:4].T.copy()

    @property
    def stuck(self) -> np.ndarray:
        """(N, 2) flags: each joint held at rest by stiction."""
        return np.stack(self._stuck, axis=1)

    @property
    def current_limit(self) -> np.ndarray:
        """Present current limit of each amplifier [A], (N, 2)."""
        return np.stack([np.where(self._ready[j], self._i_peak, self._i_cont) for j in (0, 1)], axis=1)

    @property
    def applied_voltage(self) -> np.ndarray:
        """Armature voltages the amplifiers apply now [V], (N, 2) (under the last demand)."""
        return np.stack(self._electrical(self._x, self._m)[0:2], axis=1)

    # ------------------------------------------------------------------ mode
    def _mode(self, stuck, direction) -> tuple:
        """The mode tuple of plant_equations (arrays of N) for stuck flags and directions."""
        cf = [np.where(stuck[j], 0.0, np.where(direction[j] > 0, self._f_pos[j], -self._f_neg[j]))
              if j in self._sticky else np.zeros(self.n) for j in (0, 1)]
        lim = [np.where(self._ready[j], self._i_peak, self._i_cont) for j in (0, 1)]
        return (self._u[0], self._u[1], stuck[0], stuck[1], cf[0], cf[1], lim[0], lim[1],
                self._ready[0], self._ready[1])

    def _update_mode(self) -> None:
        self._m = self._mode(self._stuck, self._dir)

    # ------------------------------------------------------------- equations
    def _rhs(self, x, m):
        return self._arms._rhs(x, m)

    def _step(self, x, h, m):
        return self._arms._step(x, h, m)

    def _electrical(self, x, m):
        return self._arms._electrical(x, m)

    def _currents(self, x, m):
        return self._arms._currents(x, m)

    def _holding(self, x, m):
        return self._arms._holding(x, m)

    # ------------------------------------------------------------------ step
    def step(self, dt: float, demand) -> None:
        """Advance dt [s] with the (N, 2) demanded motor voltages [V] held."""
        if not (isinstance(dt, (int, float)) and 0.0 < dt < math.inf):
            raise ValueError(f"dt = {dt!r} must be a finite time > 0 s")
        demand = np.asarray(demand, float)
        if demand.shape != (self.n, 2) or not np.isfinite(demand).all():
            raise ValueError(f"demand must be finite voltages of shape ({self.n}, 2), got shape {demand.shape}")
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
        remaining = np.full(self.n, h) if remaining is None else remaining
        every = np.ones(self.n, bool)
        if self._sticky:
            self._release(every)
        x0 = self._x
        x1 = self._step(x0, remaining, self._m)
        crossed = [~self._stuck[j] & (self._dir[j] * x1[2 + j] <= 0.0)
                   if j in self._sticky else np.zeros(self.n, bool) for j in (0, 1)]
        hit = crossed[0] | crossed[1]
        if not hit.any():
            self._settle(x1)
            return
        x = np.where(hit, x0, x1)
        located = [self._locate(x0, remaining, j, x1, crossed[j]) if crossed[j].any() else None
                   for j in (0, 1)]
        first0 = crossed[0].copy()
        if located[0] is not None and located[1] is not None:   # both: the earlier zero
            first0 &= ~crossed[1] | (located[0][0] <= located[1][0])
        taken = (first0, crossed[1] & ~first0)
        hs = np.zeros(self.n)
        for j in (0, 1):
            if taken[j].any():
                hj, xj = located[j]
                x = np.where(taken[j], xj, x)
                x[2 + j] = np.where(taken[j], 0.0, x[2 + j])
                self._stuck[j] = self._stuck[j] | taken[j]
                self._dir[j] = np.where(taken[j], 0.0, self._dir[j])
                hs = np.where(taken[j], hj, hs)
        remaining = remaining - hs
        self._settle(x)
        going = np.flatnonzero(hit & (remaining > 1e-12 * h))
        if len(going):
            rest = self._subset(going)
            rest._advance_fixed(h, remaining[going], depth + 1)
            self._adopt(going, rest)

    def _subset(self, idx) -> "BatchPlant":
        """A plant of the arms ``idx`` in their present state and mode (for the rest of a step)."""
        sub = object.__new__(BatchPlant)
        sub.n, sub.params_list = len(idx), None
        sub.integrator, sub.substeps, sub.amplifier = self.integrator, self.substeps, self.amplifier
        sub.models, sub._sticky, sub.t = self.models, self._sticky, self.t
        for name in ("_v_max", "_i_cont", "_cap_rhs", "_i_peak", "_capacity"):
            setattr(sub, name, getattr(self, name)[idx])
        for name in ("_slope", "_f_pos", "_f_neg", "_k2", "_ra"):
            setattr(sub, name, [c[idx] for c in getattr(self, name)])
        sub._arms = self._arms.take(idx)
        sub._mass_bias = sub._arms._mass_bias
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
        for j in (0, 1):
            self._stuck[j][idx] = sub._stuck[j]
            self._dir[j][idx] = sub._dir[j]
            self._ready[j][idx] = sub._ready[j]
        self._update_mode()

    def _settle(self, x) -> None:
        """Accept state x: clamp the reserves and switch current limits."""
        self._x = x
        if self.amplifier:
            cap = self._capacity
            for j in (0, 1):
                charge = np.where(x[4 + j] <= 0.0, 0.0, np.where(x[4 + j] >= cap, cap, x[4 + j]))
                x[4 + j] = charge
                ready = self._ready[j]
                self._ready[j] = np.where(ready & (charge <= 0.0), False,
                                          np.where(~ready & (cap > 0.0) & (charge >= cap), True, ready))
        self._update_mode()

    def _release(self, arms) -> None:
        """:meth:`Plant._release` for every arm of ``arms`` with a joint at rest, at once: the
        choices are evaluated on the arms that must decide (the inputs, currents and M(q) are
        the same for every choice, so they are formed once)."""
        stuck = self._stuck
        at_rest_any = arms & (stuck[0] | stuck[1])
        if not at_rest_any.any():
            return
        x = self._x
        hold = self._holding(x, self._m)
        held = np.ones(self.n, bool)
        for j in self._sticky:
            held &= ~stuck[j] | ((-self._f_neg[j] <= hold[j]) & (hold[j] <= self._f_pos[j]))
        decide = at_rest_any & ~held
        if not decide.any():
            return
        _, _, hi1, hi2 = self._electrical(x, self._m)     # holding's currents
        ri1, ri2 = self._currents(x, self._m)              # rhs's currents (the same values)
        mb = [np.broadcast_to(c, (self.n,)) for c in self._mass_bias(x[:4])]
        new_stuck, new_dir = [s.copy() for s in stuck], [d.copy() for d in self._dir]
        patterns = [((0,), stuck[0] & ~stuck[1]), ((1,), stuck[1] & ~stuck[0]), ((0, 1), stuck[0] & stuck[1])]
        for at_rest, where in patterns:
            idx = np.flatnonzero(decide & where)
            if not len(idx):
                continue
            m11, m12, m22, c1, c2 = (c[idx] for c in mb)
            k2 = [k[idx] for k in self._k2]
            b = [s_[idx] for s_ in self._slope]
            f_pos, f_neg = [f[idx] for f in self._f_pos], [f[idx] for f in self._f_neg]
            v = (x[2, idx], x[3, idx])
            hold_t = (k2[0] * hi1[idx] - c1, k2[1] * hi2[idx] - c2)
            acc_i = (ri1[idx], ri2[idx])
            bads = []
            for choice in _REST_MODES[len(at_rest)]:
                st = [stuck[j][idx] for j in (0, 1)]
                di = [self._dir[j][idx] for j in (0, 1)]
                for j, d in zip(at_rest, choice):
                    st[j] = np.full(len(idx), d == 0)
                    di[j] = np.full(len(idx), float(d))
                cf = [np.where(st[j], 0.0, np.where(di[j] > 0, f_pos[j], -f_neg[j])) if j in self._sticky
                      else np.zeros(len(idx)) for j in (0, 1)]
                bad = np.zeros(len(idx))
                if any(d == 0 for d in choice):
                    t1, t2 = hold_t
                    a2 = (t2 - b[1] * v[1] - cf[1]) / m22
                    a1 = (t1 - b[0] * v[0] - cf[0]) / m11
                    h = (np.where(st[0], np.where(st[1], t1, t1 - m12 * a2), 0.0),
                         np.where(st[1], np.where(st[0], t2, t2 - m12 * a1), 0.0))
                if any(choice):
                    tt = [k2[j] * acc_i[j] - (b[j] * v[j] + cf[j]) - (c1, c2)[j] for j in (0, 1)]
                    acc = _accelerations(tt[0], tt[1], m11, m12, m22, st[0], st[1])
                for j, d in zip(at_rest, choice):
                    if d == 0:
                        bad = bad + np.maximum(np.maximum(h[j] - f_pos[j], -f_neg[j] - h[j]), 0.0)
                    else:
                        push = d * acc[j]
                        bad = np.where(push < 0.0, bad - push * (m11, m22)[j], bad)
                bads.append(bad)
            best = np.argmin(np.array(bads), axis=0)
            for j in at_rest:
                k = at_rest.index(j)
                chosen = np.array([c[k] for c in _REST_MODES[len(at_rest)]])[best]
                new_stuck[j][idx] = chosen == 0
                new_dir[j][idx] = chosen.astype(float)
        self._stuck, self._dir = new_stuck, new_dir
        self._update_mode()

    def _locate(self, x0, h, j, x1, arms):
        """Per arm of ``arms``: the step size in (0, h] at which joint j's velocity reaches zero
        and the state there (:meth:`Plant._locate`'s Illinois iteration, every arm its own),
        as (N,) and (6, N) arrays (the other arms' entries are h and x1)."""
        idx = np.flatnonzero(arms)
        sub = self._arms.take(idx)
        m = tuple(c[idx] for c in self._m)
        hs, xs = self._locate_in(sub, x0[:, idx], h[idx], j, x1[:, idx], m, self._dir[j][idx])
        h_all, x_all = h.copy(), x1.copy()
        h_all[idx], x_all[:, idx] = hs, xs
        return h_all, x_all

    @staticmethod
    def _locate_in(arms, x0, h, j, x1, m, d):
        """The Illinois iteration on the arms ``arms`` (an :class:`_Arms`), all of them live."""
        from_rest = x0[2 + j] == 0.0
        lo = np.zeros(len(h))
        glo = d * np.where(from_rest, arms._rhs(x0, m)[2 + j], x0[2 + j])
        hi, ghi, xhi = h.copy(), d * x1[2 + j] / np.where(from_rest, h, 1.0), x1.copy()
        side = np.zeros(len(h))
        live = np.ones(len(h), bool)
        for _ in range(60):
            hm = (lo * ghi - hi * glo) / (ghi - glo)
            hm = np.where((lo < hm) & (hm < hi), hm, 0.5 * (lo + hi))
            hm = np.where(live, hm, hi)
            xm = arms._step(x0, hm, m)
            vm = d * xm[2 + j]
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
    generated array code bound to their parameters); ``take(idx)`` is the subset ``idx``."""

    def __init__(self, plant, module, values: dict, idx=None):
        sel = slice(None) if idx is None else idx
        self.module, self.values, self.integrator = module, values, plant.integrator
        self._plant, self._idx = plant, idx
        self._k2 = [k[sel] for k in plant._k2]
        self._ra = [r[sel] for r in plant._ra]
        self._slope = [b[sel] for b in plant._slope]
        self._v_max, self._i_cont, self._cap_rhs = plant._v_max[sel], plant._i_cont[sel], plant._cap_rhs[sel]
        self.n = len(self._v_max)
        self._mass_bias = module.bind({k: v[sel] for k, v in values.items()}).mass_bias

    def take(self, idx) -> "_Arms":
        """The arms ``idx`` of this set (indices into it)."""
        return _Arms(self._plant, self.module, self.values, idx if self._idx is None else self._idx[idx])

    def _electrical(self, x, m):
        """(ua1, ua2, i1, i2) [V, A], as :func:`dd2lm_sim.amplifier.amplifier_output` gives them."""
        ua, cur = [], []
        vmax = self._v_max
        for j in (0, 1):
            e = self._k2[j] * x[2 + j]
            lo = e - self._ra[j] * m[6 + j]
            hi = e + self._ra[j] * m[6 + j]
            lo = np.where(lo < -vmax, -vmax, lo)
            hi = np.where(hi > vmax, vmax, hi)
            d = m[j]
            a = np.where(d < lo, lo, np.where(d > hi, hi, d))
            ua.append(a)
            cur.append((a - e) / self._ra[j])
        return ua[0], ua[1], cur[0], cur[1]

    def _currents(self, x, m):
        """Armature currents (i1, i2) [A] as plant_equations.rhs forms them: the demand
        within ±v_max, then within the current limit's band k2·ω ± ra·i_lim, then ±v_max
        (min/max give plant_equations' branches exactly: the band is never empty)."""
        vmax = self._v_max
        out = []
        for j in (0, 1):
            e = self._k2[j] * x[2 + j]
            band = self._ra[j] * m[6 + j]
            ua = np.maximum(np.minimum(m[j], vmax), -vmax)
            ua = np.minimum(np.maximum(ua, e - band), e + band)
            ua = np.maximum(np.minimum(ua, vmax), -vmax)
            out.append((ua - e) / self._ra[j])
        return out

    def _rhs(self, x, m) -> np.ndarray:
        """ẋ (6, N) as plant_equations.rhs (the same operations, in the same order)."""
        u1, u2, s1, s2, cf1, cf2, il1, il2, rd1, rd2 = m
        i1, i2 = self._currents(x, m)
        v1, v2 = x[2], x[3]
        m11, m12, m22, c1, c2 = self._mass_bias(x[:4])
        t1 = self._k2[0] * i1 - (self._slope[0] * v1 + cf1) - c1
        t2 = self._k2[1] * i2 - (self._slope[1] * v2 + cf2) - c2
        out = np.empty((6, self.n))
        out[0], out[1] = v1, v2
        out[2], out[3] = _accelerations(t1, t2, m11, m12, m22, s1, s2)
        cap = self._cap_rhs
        for j, (i, rd) in enumerate(((i1, rd1), (i2, rd2))):
            r = self._i_cont - np.abs(i)
            out[4 + j] = np.where(rd & (r > 0.0) & (x[4 + j] >= cap), 0.0, r)
        return out

    def _holding(self, x, m):
        """Friction torques [N·m] holding the stuck joints at rest (0 where sliding)."""
        s1, s2 = m[2], m[3]
        _, _, i1, i2 = self._electrical(x, m)
        m11, m12, m22, c1, c2 = self._mass_bias(x[:4])
        t1 = self._k2[0] * i1 - c1
        t2 = self._k2[1] * i2 - c2
        a2 = (t2 - self._slope[1] * x[3] - m[5]) / m22
        a1 = (t1 - self._slope[0] * x[2] - m[4]) / m11
        return (np.where(s1, np.where(s2, t1, t1 - m12 * a2), 0.0),
                np.where(s2, np.where(s1, t2, t2 - m12 * a1), 0.0))

    def _step(self, x, h, m) -> np.ndarray:
        """One RK4 (or Euler) step of h [s] per arm (an array of N) from x (6, N)."""
        if self.integrator == "euler":
            return x + h * self._rhs(x, m)
        hh = 0.5 * h
        k1 = self._rhs(x, m)
        k2 = self._rhs(x + hh * k1, m)
        k3 = self._rhs(x + hh * k2, m)
        k4 = self._rhs(x + h * k3, m)
        return x + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)


def _accelerations(t1, t2, m11, m12, m22, s1, s2):
    """Joint accelerations [rad/s²] for net torques t [N·m]: a stuck joint's is zero and the
    other obeys its own row (plant_equations.rhs's three cases, chosen per arm)."""
    det = m11 * m22 - m12 * m12
    a1 = (m22 * t1 - m12 * t2) / det
    a2 = (m11 * t2 - m12 * t1) / det
    if s1.any() or s2.any():
        a1 = np.where(s1, 0.0, np.where(s2, t1 / m11, a1))
        a2 = np.where(s2, 0.0, np.where(s1, t2 / m22, a2))
    return a1, a2
