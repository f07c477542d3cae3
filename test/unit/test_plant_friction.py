"""Stick–slip (eq 4.3, table 4.4) and closed-form decays of the free and viscous arm."""
import numpy as np
import pytest
from arm_closed_form import mass_matrix
from hypothesis import example, given, settings
from hypothesis import strategies as st

from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.plant import Plant
from dd2lm_sim.rigid_body import PinocchioArm

LOCK = {"f1_2": 50.0, "f2_2": 50.0}  # joint 2 held by stiction: joint 1 alone, 1-DOF


def motor1_torque_at_rest(p, u):
    return p.motor.k2_1 / p.motor.ra_1 * u


@pytest.mark.parametrize("integrator", ["rk4", "solve_ivp"])
def test_stiction_holds_below_and_releases_above(params, integrator):
    p = params.replace(**LOCK)
    f = p.friction
    u_pos = f.f1_1 / (p.motor.k2_1 / p.motor.ra_1)   # break-away voltage, ω > 0 side
    u_neg = -f.f2_1 / (p.motor.k2_1 / p.motor.ra_1)  # the larger level, ω < 0 side
    n = 100 if integrator == "solve_ivp" else 500
    for u, moves in [(0.97 * u_pos, 0), (1.03 * u_pos, 1), (0.97 * u_neg, 0), (1.03 * u_neg, -1)]:
        plant = Plant(build_arm_model(p), friction="stiction", integrator=integrator)
        plant.reset(q=(0.3, 0.2))
        vs = []
        for _ in range(n):
            plant.step(1e-3, (u, 0.0))
            vs.append(plant.v[0])
        vs = np.array(vs)
        if moves == 0:
            assert plant.stuck[0] and np.all(vs == 0.0) and plant.q[0] == 0.3
            assert plant.holding_torque[0] == pytest.approx(motor1_torque_at_rest(p, u), rel=1e-12)
        else:
            assert not plant.stuck[0]
            assert np.all(moves * np.diff(vs) > 0), "constant push: speed must grow monotonically"
        assert plant.stuck[1] and plant.v[1] == 0.0


def test_sliding_link_stops_at_the_closed_form_time_and_stays(params):
    """I·ω̇ = −(B + k2²/ra)·ω − f1 with 0 V demand; stops at t* = I/c·ln(1 + c·ω0/f1)."""
    p = params.replace(**LOCK)
    inertia = mass_matrix(p, [0.0, 0.4])[0, 0]
    c = p.friction.B_1 + p.motor.k2_1 ** 2 / p.motor.ra_1
    w0, f1 = 1.5, p.friction.f1_1
    t_stop = inertia / c * np.log(1 + c * w0 / f1)
    plant = Plant(build_arm_model(p), friction="stiction")
    plant.reset(q=(0.0, 0.4), v=(w0, 0.0))
    dt, t_seen = 1e-3, None
    for k in range(int(3 * t_stop / dt)):
        t0 = plant.t
        plant.step(dt, (0.0, 0.0))
        w = plant.v[0]
        if t_seen is None and plant.stuck[0]:
            t_seen = t0
        if t_seen is None:
            expected = (w0 + f1 / c) * np.exp(-c * plant.t / inertia) - f1 / c
            assert w == pytest.approx(expected, abs=1e-9)
        else:
            assert w == 0.0 and plant.stuck[0], "no chattering once at rest"
    assert t_seen <= t_stop < t_seen + dt
    q_stop = inertia / c * (w0 + f1 / c) * (1 - np.exp(-c * t_stop / inertia)) - f1 / c * t_stop
    assert plant.q[0] == pytest.approx(q_stop, abs=1e-9)


@pytest.mark.parametrize("model", ["none", "viscous"])
@pytest.mark.parametrize("joint", [0, 1])
def test_exponential_decay_against_closed_form(params, model, joint):
    """The other joint locked: I·ω̇ = −(b + k2²/ra)·ω at 0 V, ω = ω0·e^{−c·t/I}."""
    lock = {"f1_1": 50.0, "f2_1": 50.0} if joint == 1 else LOCK
    p = params.replace(**lock)
    friction = [model, model]
    friction[1 - joint] = "stiction"
    m = mass_matrix(p, [0.0, 0.7])
    inertia = m[joint, joint] if joint == 1 else m[0, 0]
    b = p.friction.b[joint] if model == "viscous" else 0.0
    c = b + p.motor.k2[joint] ** 2 / p.motor.ra[joint]
    w0 = 3.0
    v0 = [0.0, 0.0]
    v0[joint] = w0
    plant = Plant(build_arm_model(p), friction=tuple(friction))
    plant.reset(q=(0.0, 0.7), v=v0)
    for _ in range(1000):
        plant.step(1e-3, (0.0, 0.0))
    t = plant.t
    assert plant.v[joint] == pytest.approx(w0 * np.exp(-c * t / inertia), rel=1e-9)
    assert plant.q[joint] - (0.0, 0.7)[joint] == pytest.approx(
        w0 * inertia / c * (1 - np.exp(-c * t / inertia)), rel=1e-9)
    assert plant.v[1 - joint] == 0.0


def test_coupled_holding_torque_from_the_dynamics(params, rng):
    """Joint 1 stuck while joint 2 swings: hold = k2·i1 − [RNEA(q, q̇, (0, q̈2))]_1."""
    p = params.replace(f1_1=0.5, f2_1=0.5)
    pin_arm = PinocchioArm(p)
    plant = Plant(build_arm_model(p), friction=("stiction", "viscous"))
    plant.reset(q=(0.2, -0.4))
    k2 = np.array(p.motor.k2)
    for k in range(300):
        plant.step(1e-3, (1.0, 6.0 * np.sin(20 * k * 1e-3)))
        assert plant.stuck[0]
        q, v, i = plant.q, plant.v, plant.current
        # solve joint 2's row for q̈2 with q̈1 = 0, independently through Pinocchio
        tau0 = pin_arm.inverse(q, v, np.zeros(2))
        col2 = pin_arm.inverse(q, np.zeros(2), np.array([0.0, 1.0]))
        a2 = (k2[1] * i[1] - p.friction.b2 * v[1] - tau0[1]) / col2[1]
        hold = k2[0] * i[0] - (tau0[0] + col2[0] * a2)
        assert plant.holding_torque[0] == pytest.approx(hold, rel=1e-9, abs=1e-12)
    # a large swing of link 2 pushes link 1 past break-away; it slides the way it is pushed
    plant = Plant(build_arm_model(params.replace(f1_1=0.2, f2_1=0.2)), friction=("stiction", "viscous"))
    plant.reset(q=(0.2, -0.4))
    for k in range(400):
        before = plant.holding_torque[0]
        plant.step(1e-3, (0.0, 24.0 * k / 400))
        if not plant.stuck[0]:
            assert 0.19 < abs(before) <= 0.2 + 1e-12, "released only past break-away"
            assert np.sign(plant.v[0]) == np.sign(before) and plant.holding_torque[0] == 0.0
            break
    else:
        pytest.fail("joint 1 never broke away")


def test_stick_slip_never_gains_energy(params):
    """Oscillating small torques: many stick/slip transitions, energy only lost."""
    plant = Plant(build_arm_model(params), friction="stiction", track_energy=True)
    transitions = 0
    was = plant.stuck
    for k in range(3000):
        t = k * 1e-3
        plant.step(1e-3, (0.9 * np.sin(2 * np.pi * 1.3 * t), 0.5 * np.sin(2 * np.pi * 2.1 * t)))
        transitions += sum(a != b for a, b in zip(was, plant.stuck))
        was = plant.stuck
        e = plant.energy
        assert e["friction"] >= -1e-15 and e["resistive"] >= 0.0
    assert transitions >= 10
    e = plant.energy
    assert e["input"] - e["resistive"] - e["friction"] == pytest.approx(e["stored"], abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(levels=st.lists(st.floats(0.0, 0.2), min_size=4, max_size=4),
       v0=st.tuples(st.sampled_from([0.0, -2.0, 0.7]), st.sampled_from([0.0, 1.5, -0.3])),
       pieces=st.lists(st.tuples(st.floats(-30, 30), st.floats(-30, 30), st.integers(1, 60)),
                       min_size=1, max_size=8))
# both at rest, joint 2 breaks away: joint 1, pushed forwards while joint 2 was
# held, is held once joint 2 slides (was released forwards and slid backwards
# against its Coulomb term: friction fed energy in)
@example(levels=[0.125, 0.0, 0.0, 0.0], v0=(0.0, 0.0), pieces=[(9.0, 11.0, 1)])
# zero break-away levels: joint 1 slides backwards once joint 2 moves (was
# released forwards, then snapped to rest at the step's end, losing energy)
@example(levels=[0.0, 0.0, 0.0, 0.0], v0=(0.0, 0.0), pieces=[(4.0, 9.0, 1)])
def test_any_drive_keeps_stuck_links_still_and_the_books_balanced(levels, v0, pieces):
    from dd2lm_sim.params import load_params
    p = load_params().replace(f1_1=levels[0], f2_1=levels[1], f1_2=levels[2] / 4,
                              f2_2=levels[3] / 4)
    plant = Plant(build_arm_model(p), friction="stiction", track_energy=True)
    plant.reset(q=(0.3, 1.0), v=v0)
    for u1, u2, n in pieces:
        for _ in range(n):
            plant.step(1e-3, (u1 * abs(u1) / 30, u2 * abs(u2) / 30))  # many small values
            assert all(v == 0.0 for v, s in zip(plant.v, plant.stuck) if s)
    e = plant.energy
    assert e["friction"] >= -1e-12
    assert e["input"] - e["resistive"] - e["friction"] == pytest.approx(e["stored"], abs=1e-9)


def test_two_joints_stopping_in_one_step_are_taken_in_time_order(params):
    """Joint 2 stops ~0.1 ms into the step, joint 1 ~0.9 ms: neither may slide past zero."""
    plant = Plant(build_arm_model(params), friction="stiction", track_energy=True)
    plant.reset(q=(0.0, 0.5), v=(0.0002, -0.0001))
    plant.step(1e-3, (0.0, 0.0))
    assert plant.stuck == (True, True) and plant.v.tolist() == [0.0, 0.0]
    e = plant.energy
    assert e["input"] - e["resistive"] - e["friction"] == pytest.approx(e["stored"], abs=1e-15)


@pytest.mark.parametrize("integrator", ["rk4", "solve_ivp"])
def test_zero_break_away_at_rest_without_torque_stays_put(params, integrator):
    """Holding torque exactly on a zero level: neither side pushes, nothing moves
    (solve_ivp used to fire the break-away event at every segment's start)."""
    p = params.replace(f1_1=0.0, f2_1=0.0, f1_2=0.0, f2_2=0.0)
    plant = Plant(build_arm_model(p), friction="stiction", integrator=integrator)
    plant.reset(q=(0.3, 1.0))
    for _ in range(5):
        plant.step(1e-3, (0.0, 0.0))
    assert plant.stuck == (True, True) and plant.q.tolist() == [0.3, 1.0]
    plant.step(1e-3, (0.0, 0.5))  # any push on joint 2 moves both: nothing holds joint 1
    assert plant.stuck == (False, False) and plant.v[0] < 0.0 < plant.v[1]
