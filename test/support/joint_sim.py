"""Independent single-joint simulation used to make identification test bags.

A d.c. motor without inductance drives an inertia against the friction of
eq 4.3 (viscous B, Coulomb levels f1 for ω > 0 and f2 for ω < 0), with true
stick-slip: the link stays at rest while the motor torque lies within
[−f2, f1]. A PD controller runs at the sample rate with zero-order hold, as
in §4.2.3. Each sample interval is integrated by scipy's solve_ivp with a
zero-velocity event; at the event the holding condition decides between
sticking and sliding on. Measurements get Gaussian noise.
"""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from dd2lm_control import interface
from dd2lm_control.bag import BagWriter, array_msg, joint_state_msg, reference_msg, string_msg


@dataclass(frozen=True)
class Joint:
    """True joint: inertia I [kg·m²], friction B, f1, f2, motor k2 (= k3) and ra."""
    I: float
    B: float
    f1: float
    f2: float
    k2: float
    ra: float


def set_point(t):
    """Figure 4.3-like set point [rad]: hold 0 for 1 s (the link starts away from it, so it
    moves fast), then a slow sine of 0.8 rad and 5 s period, with a 1 s dwell at 8 s."""
    t = np.asarray(t, float)
    s = np.where(t < 1.0, 0.0, 0.8 * np.sin(2 * np.pi * (np.minimum(t, 8.0) - 1.0) / 5.0))
    late = t > 9.0
    return np.where(late, 0.8 * np.sin(2 * np.pi * (t - 2.0) / 5.0), s)


def _motor_torque(j: Joint, u, w):
    return j.k2 / j.ra * (u - j.k2 * w)


def _slide_direction(j: Joint, u) -> int:
    """From rest: +1/-1 if the motor torque breaks the link away, 0 if stiction holds it."""
    tau = j.k2 / j.ra * u
    return 1 if tau > j.f1 else -1 if tau < -j.f2 else 0


def interval(j: Joint, q: float, w: float, u: float, h: float, rtol: float = 1e-10):
    """Advance (q, ω) by h [s] under constant voltage u with stick-slip."""
    t = 0.0
    while t < h:
        d = int(np.sign(w)) or _slide_direction(j, u)
        if d == 0:                            # held: u is constant, so for the whole interval
            return q, 0.0
        friction = j.f1 if d > 0 else -j.f2

        def rhs(_, x):
            return [x[1], (_motor_torque(j, u, x[1]) - j.B * x[1] - friction) / j.I]

        def zero_velocity(_, x):
            return x[1]
        zero_velocity.terminal = True
        zero_velocity.direction = -d
        sol = solve_ivp(rhs, (t, h), [q, w], events=zero_velocity, rtol=rtol, atol=1e-13)
        if sol.status != 1:
            return sol.y[0, -1], sol.y[1, -1]
        t, q, w = sol.t_events[0][0], sol.y_events[0][0][0], 0.0
    return q, w


@dataclass
class Run:
    """A simulated run: sample times t [s], true q, ω, the voltage u [V] held over each
    interval, measured q_m, ω_m, u_m, and the set point."""
    t: np.ndarray
    q: np.ndarray
    w: np.ndarray
    u: np.ndarray
    q_m: np.ndarray
    w_m: np.ndarray
    u_m: np.ndarray
    qd: np.ndarray


def simulate(j: Joint, duration: float = 12.0, rate: float = 100.0, q0: float = -1.2,
             kp: float = 13.0, kd: float = 3.0, noise=(0.002, 0.02, 0.02), v_max: float = 24.0,
             seed: int = 0) -> Run:
    """PD-controlled run; ``noise`` = (angle [rad], velocity [rad/s], voltage [V]) standard deviations."""
    rng = np.random.default_rng(seed)
    n = int(round(duration * rate)) + 1
    t = np.arange(n) / rate
    qd = set_point(t)
    q, w = np.empty(n), np.empty(n)
    u = np.zeros(n)
    q[0], w[0] = q0, 0.0
    sq, sw, su = noise
    q_m = np.empty(n)
    w_m = np.empty(n)
    for k in range(n):
        q_m[k] = q[k] + sq * rng.standard_normal()
        w_m[k] = w[k] + sw * rng.standard_normal()
        u[k] = np.clip(kp * (qd[k] - q_m[k]) - kd * w_m[k], -v_max, v_max)
        if k + 1 < n:
            q[k + 1], w[k + 1] = interval(j, q[k], w[k], u[k], 1.0 / rate)
    u_m = u + su * rng.standard_normal(n)
    return Run(t, q, w, u, q_m, w_m, u_m, qd)


def write_bag(path, run: Run, joint: int = 1, t0: float = 100.0, drop=None, voltage_delay: float = 0.0,
              with_velocity: bool = True, config: list[dict] | None = None, n_joints: int = 2) -> None:
    """Write a run as the stack's topics of an arm of ``n_joints``; the other joints rest at 0 V.

    ``drop`` is a list of (start, stop) [s] with no messages (gaps);
    ``voltage_delay`` [s] shifts the voltage topic's stamps (another clock);
    ``config``: records for the ``config`` topic (e.g. the stack's per-node sets).
    """
    keep = np.ones(len(run.t), bool)
    for a, b in drop or []:
        keep &= ~((run.t >= a) & (run.t < b))
    j = joint - 1
    with BagWriter(path) as bag:
        for record in config or []:
            bag.write(interface.CONFIG, t0, string_msg(json.dumps(record)))
        for k in np.flatnonzero(keep):
            t = t0 + run.t[k]
            q, w, u = np.zeros(n_joints), np.zeros(n_joints), np.zeros(n_joints)
            q[j], w[j], u[j] = run.q_m[k], run.w_m[k], run.u_m[k]
            bag.write(interface.JOINT_STATES, t, joint_state_msg(t, q, w if with_velocity else []))
            qd = np.zeros(n_joints)
            qd[j] = run.qd[k]
            bag.write(interface.REFERENCE, t, reference_msg(t, qd, np.zeros(n_joints), np.zeros(n_joints)))
            bag.write(interface.APPLIED_VOLTAGE, t + voltage_delay, array_msg(u))
