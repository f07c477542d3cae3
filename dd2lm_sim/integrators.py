"""Integrators for the plant: fixed-step Euler and RK4 on plain lists, and solve_ivp.

``rhs(x, m) -> list`` is the state derivative for state list ``x`` in the
constant mode ``m`` (inputs, stuck joints, current limits); mode changes
happen between steps (fixed step, with event location done by the plant) or
at solve_ivp events.
"""
from __future__ import annotations



def euler_step(rhs, x: list, h: float, m) -> list:
    """One explicit Euler step of size h [s]."""
    return [a + h * b for a, b in zip(x, rhs(x, m))]


def rk4_step(rhs, x: list, h: float, m) -> list:
    """One classical fourth-order Runge–Kutta step of size h [s]."""
    hh = 0.5 * h
    k1 = rhs(x, m)
    k2 = rhs([a + hh * b for a, b in zip(x, k1)], m)
    k3 = rhs([a + hh * b for a, b in zip(x, k2)], m)
    k4 = rhs([a + h * b for a, b in zip(x, k3)], m)
    h6 = h / 6.0
    return [a + h6 * (b + 2.0 * (c + d) + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]


def rk4_step_6(rhs, x: list, h: float, m) -> list:
    """:func:`rk4_step` unrolled for the six-element state of the default plant
    (q, q̇, charge reserves): the comprehensions cost as much as the model."""
    hh = 0.5 * h
    x0, x1, x2, x3, x4, x5 = x
    a0, a1, a2, a3, a4, a5 = rhs(x, m)
    b0, b1, b2, b3, b4, b5 = rhs([x0 + hh * a0, x1 + hh * a1, x2 + hh * a2, x3 + hh * a3,
                                  x4 + hh * a4, x5 + hh * a5], m)
    c0, c1, c2, c3, c4, c5 = rhs([x0 + hh * b0, x1 + hh * b1, x2 + hh * b2, x3 + hh * b3,
                                  x4 + hh * b4, x5 + hh * b5], m)
    d0, d1, d2, d3, d4, d5 = rhs([x0 + h * c0, x1 + h * c1, x2 + h * c2, x3 + h * c3,
                                  x4 + h * c4, x5 + h * c5], m)
    h6 = h / 6.0
    return [x0 + h6 * (a0 + 2.0 * (b0 + c0) + d0), x1 + h6 * (a1 + 2.0 * (b1 + c1) + d1),
            x2 + h6 * (a2 + 2.0 * (b2 + c2) + d2), x3 + h6 * (a3 + 2.0 * (b3 + c3) + d3),
            x4 + h6 * (a4 + 2.0 * (b4 + c4) + d4), x5 + h6 * (a5 + 2.0 * (b5 + c5) + d5)]


FIXED_STEP = {"euler": euler_step, "rk4": rk4_step}


def fixed_step(name: str, size: int):
    """The fixed-step integrator ``name`` for states of ``size`` elements."""
    if name == "rk4" and size == 6:
        return rk4_step_6
    return FIXED_STEP[name]
INTEGRATORS = ("euler", "rk4", "solve_ivp")


def check_integrator(name: str) -> str:
    if name not in INTEGRATORS:
        raise ValueError(f"integrator '{name}' is not one of {', '.join(INTEGRATORS)}")
    return name


def ivp_segment(rhs, x: list, t0: float, t1: float, m, events: list, options: dict):
    """Integrate from t0 to t1 [s] until the first terminal event.

    ``events`` are ``g(x) -> float`` with a ``direction`` attribute. Returns
    (t, x, index of the event that fired or None).
    """
    wrapped = []
    for g in events:
        def ev(t, y, g=g):
            return g(y)
        ev.terminal = True
        ev.direction = g.direction
        wrapped.append(ev)
    from scipy.integrate import solve_ivp   # here: the fixed-step paths (and imports) stay light

    sol = solve_ivp(lambda t, y: rhs(y, m), (t0, t1), x, events=wrapped or None, **options)
    if sol.status < 0:
        raise RuntimeError(f"solve_ivp failed at t = {sol.t[-1]:.6g} s: {sol.message}")
    if sol.status == 1:
        for k, te in enumerate(sol.t_events):
            if len(te):
                return float(te[0]), [float(v) for v in sol.y_events[k][0]], k
    return t1, [float(v) for v in sol.y[:, -1]], None
