"""The plant's state equations as plain scalar Python (the simulator's hot path).

State list ``x`` (see :class:`Layout`) for n joints: q1..qn [rad], q̇1..q̇n
[rad/s], then the armature currents i1..in [A] when inductance is modelled,
the amplifier charge reserves Q1..Qn [A·s], and, when energy is tracked, the
integrals E_in = ∫Σ u·i dt, E_res = ∫Σ ra·i² dt, E_fric = ∫Σ τf·ω dt [J].

Mode tuple ``m`` (constant over a step): (u1..un demanded voltages [V],
stuck1..n, coulomb1..n [N·m] Coulomb terms of the sliding joints, ilim1..n
current limits [A], ready1..n reserve flags).

:func:`make_equations` is the two-joint code (the DD2lm, unrolled: the
benchmarked path); :func:`make_equations_n` the same equations for any n
(the stuck joints' rows dropped from M(q)·q̈ = τ, solved by Cholesky).

Electrics per motor (eq 4.2): u − ra·i − k2·ω − la·di/dt = 0 with ω the
relative joint velocity; motor torque k2·i; mechanics M(q)·q̈ + c(q, q̇) =
k2·i − τf. A stuck joint has q̇j = q̈j = 0; the other joint then obeys its
own row of the dynamics.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from dd2lm_sim.amplifier import amplifier_output


@dataclass(frozen=True)
class Layout:
    """Indices into the state list of ``n`` joints."""
    inductance: bool
    track_energy: bool
    n: int = 2

    @property
    def current(self) -> int | None:
        return 2 * self.n if self.inductance else None

    @property
    def reserve(self) -> int:
        return 3 * self.n if self.inductance else 2 * self.n

    @property
    def energy(self) -> int | None:
        return self.reserve + self.n if self.track_energy else None

    @property
    def size(self) -> int:
        return self.reserve + self.n + (3 if self.track_energy else 0)


def make_equations(params, frictions, mass_bias, layout: Layout, v_max: float | None = None):
    """Build ``rhs(x, m)``, ``electrical(x, m)`` and ``holding(x, m)`` closures.

    ``mass_bias((q1, q2, v1, v2)) -> (M11, M12, M22, c1, c2)`` [kg·m², N·m]
    is the rigid body (one call per evaluation: the generated bond-graph
    function, see :func:`dd2lm_sim.arm_model.state_mass_bias`).
    ``electrical`` returns (ua1, ua2, i1, i2): applied armature voltages [V]
    and currents [A]. ``holding`` returns the friction torques [N·m] that
    keep the stuck joints at rest (0.0 for a joint that is not stuck).
    ``v_max`` [V] overrides the amplifier's voltage limit (math.inf: none).
    """
    k21, k22 = params.motor.k2
    ra1, ra2 = params.motor.ra
    la1, la2 = params.motor.la
    v_max = params.amplifier.v_max if v_max is None else v_max
    i_cont = params.amplifier.i_cont
    cap = max(params.amplifier.i_peak - i_cont, 0.0) * params.amplifier.t_peak
    b1, b2 = frictions[0].slope, frictions[1].slope
    inductance, track_energy = layout.inductance, layout.track_energy
    ir = layout.reserve

    def electrical(x, m):
        v1 = x[2]
        v2 = x[3]
        e1 = k21 * v1
        e2 = k22 * v2
        ua1 = amplifier_output(m[0], e1, ra1, m[6], v_max)
        ua2 = amplifier_output(m[1], e2, ra2, m[7], v_max)
        if inductance:
            return ua1, ua2, x[4], x[5]
        return ua1, ua2, (ua1 - e1) / ra1, (ua2 - e2) / ra2

    def holding(x, m):
        s1, s2 = m[2], m[3]
        if not (s1 or s2):
            return 0.0, 0.0
        v1, v2 = x[2], x[3]
        _, _, i1, i2 = electrical(x, m)
        m11, m12, m22, c1, c2 = mass_bias((x[0], x[1], v1, v2))
        t1 = k21 * i1 - c1
        t2 = k22 * i2 - c2
        if s1 and s2:
            return t1, t2
        if s1:
            a2 = (t2 - b2 * v2 - m[5]) / m22
            return t1 - m12 * a2, 0.0
        a1 = (t1 - b1 * v1 - m[4]) / m11
        return 0.0, t2 - m12 * a1

    # rhs repeats electrical() inline: it runs four times per RK4 step, and each
    # Python call costs as much as the arithmetic.

    def rhs(x, m):
        u1, u2, s1, s2, cf1, cf2, il1, il2, rd1, rd2 = m
        v1 = x[2]
        v2 = x[3]
        e1 = k21 * v1
        e2 = k22 * v2
        lo = e1 - ra1 * il1
        hi = e1 + ra1 * il1
        ua1 = u1 if u1 < v_max else v_max
        if ua1 < -v_max:
            ua1 = -v_max
        if ua1 < lo:
            ua1 = lo if lo < v_max else v_max
        elif ua1 > hi:
            ua1 = hi if hi > -v_max else -v_max
        lo = e2 - ra2 * il2
        hi = e2 + ra2 * il2
        ua2 = u2 if u2 < v_max else v_max
        if ua2 < -v_max:
            ua2 = -v_max
        if ua2 < lo:
            ua2 = lo if lo < v_max else v_max
        elif ua2 > hi:
            ua2 = hi if hi > -v_max else -v_max
        if inductance:
            i1 = x[4]
            i2 = x[5]
        else:
            i1 = (ua1 - e1) / ra1
            i2 = (ua2 - e2) / ra2
        m11, m12, m22, c1, c2 = mass_bias((x[0], x[1], v1, v2))
        fr1 = b1 * v1 + cf1
        fr2 = b2 * v2 + cf2
        t1 = k21 * i1 - fr1 - c1
        t2 = k22 * i2 - fr2 - c2
        if s1:
            a1 = 0.0
            a2 = 0.0 if s2 else t2 / m22
        elif s2:
            a1 = t1 / m11
            a2 = 0.0
        else:
            det = m11 * m22 - m12 * m12
            a1 = (m22 * t1 - m12 * t2) / det
            a2 = (m11 * t2 - m12 * t1) / det
        r1 = i_cont - (i1 if i1 >= 0.0 else -i1)
        r2 = i_cont - (i2 if i2 >= 0.0 else -i2)
        if rd1 and r1 > 0.0 and x[ir] >= cap:
            r1 = 0.0
        if rd2 and r2 > 0.0 and x[ir + 1] >= cap:
            r2 = 0.0
        if inductance:
            out = [v1, v2, a1, a2, (ua1 - ra1 * i1 - e1) / la1, (ua2 - ra2 * i2 - e2) / la2,
                   r1, r2]
        else:
            out = [v1, v2, a1, a2, r1, r2]
        if track_energy:
            out += [ua1 * i1 + ua2 * i2, ra1 * i1 * i1 + ra2 * i2 * i2, fr1 * v1 + fr2 * v2]
        return out

    return rhs, electrical, holding


def _per_joint(value, n: int) -> list[float]:
    """One amplifier value (shared) or a list of n, as n floats."""
    return [float(value)] * n if isinstance(value, (int, float)) else [float(x) for x in value]


def make_equations_n(params, frictions, mass_bias, layout: Layout, v_max=None):
    """:func:`make_equations` for ``layout.n`` joints: ``mass_bias`` returns M(q)'s upper
    triangle by rows, then c(q, q̇); ``v_max`` [V] one value or one per joint (math.inf: no
    limit). The amplifier's values may be one per joint. Same arithmetic as the two-joint
    code up to the order of the sums (tested to 1e-12 against it)."""
    n = layout.n
    amp = params.amplifier
    k2, ra, la = list(params.motor.k2), list(params.motor.ra), list(params.motor.la)
    vmax = _per_joint(amp.v_max if v_max is None else v_max, n)
    i_cont = _per_joint(amp.i_cont, n)
    cap = [max(p - c, 0.0) * t for p, c, t in zip(_per_joint(amp.i_peak, n), i_cont,
                                                  _per_joint(amp.t_peak, n))]
    slope = [f.slope for f in frictions]
    inductance, track_energy = layout.inductance, layout.track_energy
    ir, ic = layout.reserve, layout.current
    J = range(n)
    tri = n * (n + 1) // 2
    diag = [i * n - i * (i - 1) // 2 for i in J]          # M[i][i] in the upper triangle by rows

    def index(i, j):
        return diag[i] + (j - i) if j >= i else diag[j] + (i - j)

    pairs = [[index(i, j) for j in J] for i in J]

    def electrical(x, m):
        out_u, out_i = [], []
        for j in J:
            e = k2[j] * x[n + j]
            ua = amplifier_output(m[j], e, ra[j], m[3 * n + j], vmax[j])
            out_u.append(ua)
            out_i.append(x[ic + j] if inductance else (ua - e) / ra[j])
        return (*out_u, *out_i)

    def solve(mb, t, free):
        """q̈ of the free joints from M_ff·a_f = t_f (Cholesky), 0.0 for the others."""
        a = [0.0] * n
        k = len(free)
        if not k:
            return a
        L = [[0.0] * k for _ in range(k)]
        for r in range(k):
            for c in range(r + 1):
                acc = mb[pairs[free[r]][free[c]]]
                for p in range(c):
                    acc -= L[r][p] * L[c][p]
                L[r][c] = math.sqrt(acc) if r == c else acc / L[c][c]
        y = [0.0] * k
        for r in range(k):
            acc = t[free[r]]
            for p in range(r):
                acc -= L[r][p] * y[p]
            y[r] = acc / L[r][r]
        for r in range(k - 1, -1, -1):
            acc = y[r]
            for p in range(r + 1, k):
                acc -= L[p][r] * a[free[p]]
            a[free[r]] = acc / L[r][r]
        return a

    def holding(x, m):
        stuck = m[n:2 * n]
        if not any(stuck):
            return (0.0,) * n
        el = electrical(x, m)
        mb = mass_bias(tuple(x[:2 * n]))
        t = [k2[j] * el[n + j] - mb[tri + j] for j in J]
        free = [j for j in J if not stuck[j]]
        a = solve(mb, [t[j] - slope[j] * x[n + j] - m[2 * n + j] for j in J], free)
        return tuple((t[j] - sum(mb[pairs[j][f]] * a[f] for f in free)) if stuck[j] else 0.0
                     for j in J)

    def applied(x, m):
        """Armature voltages and currents as the two-joint rhs clamps them (the voltage
        limit wins over the current band)."""
        us, cur = [], []
        for j in J:
            e = k2[j] * x[n + j]
            lo = e - ra[j] * m[3 * n + j]
            hi = e + ra[j] * m[3 * n + j]
            v = vmax[j]
            ua = m[j] if m[j] < v else v
            if ua < -v:
                ua = -v
            if ua < lo:
                ua = lo if lo < v else v
            elif ua > hi:
                ua = hi if hi > -v else -v
            us.append(ua)
            cur.append(x[ic + j] if inductance else (ua - e) / ra[j])
        return us, cur

    def rhs(x, m):
        el, cur = applied(x, m)
        mb = mass_bias(tuple(x[:2 * n]))
        fr = [slope[j] * x[n + j] + m[2 * n + j] for j in J]
        t = [k2[j] * cur[j] - fr[j] - mb[tri + j] for j in J]
        a = solve(mb, t, [j for j in J if not m[n + j]])
        out = list(x[n:2 * n]) + a
        if inductance:
            out += [(el[j] - ra[j] * cur[j] - k2[j] * x[n + j]) / la[j] for j in J]
        for j in J:
            r = i_cont[j] - (cur[j] if cur[j] >= 0.0 else -cur[j])
            if m[4 * n + j] and r > 0.0 and x[ir + j] >= cap[j]:
                r = 0.0
            out.append(r)
        if track_energy:
            out += [sum(el[j] * cur[j] for j in J), sum(ra[j] * cur[j] * cur[j] for j in J),
                    sum(fr[j] * x[n + j] for j in J)]
        return out

    return rhs, electrical, holding
