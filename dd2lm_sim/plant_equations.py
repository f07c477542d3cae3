"""The plant's state equations as plain scalar Python (the simulator's hot path).

State list ``x`` (see :class:`Layout`): q1, q2 [rad], q̇1, q̇2 [rad/s], then
the armature currents i1, i2 [A] when inductance is modelled, the amplifier
charge reserves Q1, Q2 [A·s], and, when energy is tracked, the integrals
E_in = ∫Σ u·i dt, E_res = ∫Σ ra·i² dt, E_fric = ∫Σ τf·ω dt [J].

Mode tuple ``m`` (constant over a step): (u1, u2 demanded voltages [V],
stuck1, stuck2, coulomb1, coulomb2 [N·m] Coulomb terms of the sliding
joints, ilim1, ilim2 current limits [A], ready1, ready2 reserve flags).

Electrics per motor (eq 4.2): u − ra·i − k2·ω − la·di/dt = 0 with ω the
relative joint velocity; motor torque k2·i; mechanics M(q)·q̈ + c(q, q̇) =
k2·i − τf. A stuck joint has q̇j = q̈j = 0; the other joint then obeys its
own row of the dynamics.
"""
from __future__ import annotations

from dataclasses import dataclass

from dd2lm_sim.amplifier import amplifier_output


@dataclass(frozen=True)
class Layout:
    """Indices into the state list."""
    inductance: bool
    track_energy: bool

    @property
    def current(self) -> int | None:
        return 4 if self.inductance else None

    @property
    def reserve(self) -> int:
        return 6 if self.inductance else 4

    @property
    def energy(self) -> int | None:
        return self.reserve + 2 if self.track_energy else None

    @property
    def size(self) -> int:
        return self.reserve + 2 + (3 if self.track_energy else 0)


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
