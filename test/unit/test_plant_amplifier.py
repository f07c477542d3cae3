"""Amplifier voltage and current limits, alone and in the plant (§5.4.2, appendix A)."""
import numpy as np
import pytest

from dd2lm_sim.amplifier import CurrentReserve, amplifier_output
from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.plant import Plant


def test_voltage_band():
    assert amplifier_output(30.0, 0.0, 3.4, 10.0, 24.0) == 24.0
    assert amplifier_output(-30.0, 0.0, 3.4, 10.0, 24.0) == -24.0
    assert amplifier_output(5.0, 0.0, 3.4, 10.0, 24.0) == 5.0
    # current band k2·ω ± ra·i_lim: 2 A through 3.4 Ω above a 1 V back-emf
    assert amplifier_output(20.0, 1.0, 3.4, 2.0, 24.0) == pytest.approx(1.0 + 6.8)
    assert amplifier_output(-20.0, 1.0, 3.4, 2.0, 24.0) == pytest.approx(1.0 - 6.8)


def test_reserve_holds_peak_for_t_peak_then_latches(params):
    r = CurrentReserve(params)
    amp = params.amplifier
    assert r.limit == amp.i_peak and r.capacity == pytest.approx((amp.i_peak - amp.i_cont) * amp.t_peak)
    dt, t, charge = 1e-4, 0.0, r.capacity
    while r.ready:
        charge -= (amp.i_peak - amp.i_cont) * dt
        r.settle(charge)
        charge = r.charge
        t += dt
    assert t == pytest.approx(amp.t_peak, abs=2 * dt)
    assert r.limit == amp.i_cont
    r.settle(0.5 * r.capacity)
    assert r.limit == amp.i_cont, "must stay at i_cont until fully recharged"
    assert r.settle(r.capacity) and r.limit == amp.i_peak


def test_plant_voltage_saturation(params):
    plant = Plant(build_arm_model(params), friction="none")
    plant.step(1e-3, (100.0, -100.0))
    np.testing.assert_allclose(plant.applied_voltage, [24.0, -24.0], atol=1e-9)


def test_plugging_current_clamped_to_peak(params):
    plant = Plant(build_arm_model(params), friction="none")
    plant.reset(v=(60.0, 0.0))
    plant.step(1e-4, (-24.0, 0.0))  # back-emf 13.8 V + 24 V would drive 11 A
    k2, ra = params.motor.k2_1, params.motor.ra_1
    assert plant.current[0] == pytest.approx(-params.amplifier.i_peak, rel=1e-12)
    assert plant.applied_voltage[0] == pytest.approx(k2 * plant.v[0] - ra * 10.0, rel=1e-12)


def test_sustained_saturation_falls_back_to_continuous_current(params):
    plant = Plant(build_arm_model(params), friction="viscous")
    amp, dt = params.amplifier, 1e-3
    drawn, t_switch, log = 0.0, None, []
    for k in range(3000):
        i_before = abs(plant.current[0])
        lim = plant.current_limit[0]
        plant.step(dt, (24.0, 0.0))
        i_after = abs(plant.current[0])
        assert i_after <= plant.current_limit[0] + 1e-9
        drawn += 0.5 * (i_before + i_after - 2 * amp.i_cont) * dt
        log.append(i_after)
        if t_switch is None and plant.current_limit[0] == amp.i_cont:
            t_switch = plant.t
            drawn_at_switch = drawn
        assert lim >= plant.current_limit[0] or plant.current_limit[0] == amp.i_peak
    assert log[0] == pytest.approx(24.0 / params.motor.ra_1, rel=0.01)  # voltage-limited start
    assert t_switch is not None and 0.5 < t_switch < 2.5
    capacity = (amp.i_peak - amp.i_cont) * amp.t_peak
    assert drawn_at_switch == pytest.approx(capacity, rel=0.01)
    assert max(log[int(t_switch / dt) + 1:]) <= amp.i_cont + 1e-9
    assert plant.applied_voltage[0] < 24.0 - 1.0, "sustained saturation must cost voltage (torque)"


def test_inductance_state(params):
    p = params.replace(inductance=True)
    plant = Plant(build_arm_model(p), friction="none", substeps=1)
    plant.step(1e-3, (10.0, 0.0))
    tau_e = p.motor.la_1 / p.motor.ra_1
    # i(t) = u/ra (1 − e^{−t/τe}) while the link has barely moved
    expected = 10.0 / p.motor.ra_1 * (1 - np.exp(-1e-3 / tau_e))
    assert plant.current[0] == pytest.approx(expected, rel=5e-3)


def test_bad_input_names_the_field(params):
    with pytest.raises(ValueError, match="unknown dynamics backend 'nope'"):
        build_arm_model(params, backend="nope")
    with pytest.raises(ValueError, match="integrator 'rk5'"):
        Plant(build_arm_model(params), integrator="rk5")
    with pytest.raises(ValueError, match="friction model 'sticky'"):
        Plant(build_arm_model(params), friction=("viscous", "sticky"))
    plant = Plant(build_arm_model(params))
    with pytest.raises(ValueError, match="dt = -1"):
        plant.step(-1, (0, 0))
    with pytest.raises(ValueError, match="dt = 'fast' must be a finite time"):
        plant.step("fast", (0, 0))
    with pytest.raises(ValueError, match="substeps = 0 must be an integer >= 1"):
        Plant(build_arm_model(params), substeps=0)
    with pytest.raises(ValueError, match="max_step = 0.0 must be a finite time > 0 s"):
        Plant(build_arm_model(params), max_step=0.0)
    with pytest.raises(ValueError, match="demand must be two numbers"):
        plant.step(1e-3, (1.0,))
    with pytest.raises(ValueError, match="must be finite"):
        plant.step(1e-3, (np.nan, 0.0))


@pytest.mark.parametrize("inductance", [False, True])
def test_hot_path_matches_the_reference_pieces(params, rng, inductance):
    """rhs inlines amplifier_output and calls the generated M, c: check it against
    amplifier_output, the hand-derived dynamics (test oracle) and a linear solve."""
    from arm_closed_form import coriolis, mass_matrix

    from dd2lm_sim.arm_model import state_mass_bias
    from dd2lm_sim.friction import joint_frictions
    from dd2lm_sim.plant_equations import Layout, make_equations
    p = params.replace(inductance=inductance)
    layout = Layout(inductance, True)
    fr = joint_frictions(("stiction", "viscous"), p)
    rhs, electrical, _ = make_equations(p, fr, state_mass_bias(build_arm_model(p).rigid), layout)
    ra, k2, b2 = p.motor.ra, p.motor.k2, p.friction.b2
    for _ in range(200):
        x = [0.0] * layout.size
        x[0:4] = rng.uniform(-1, 1, 4) * [3, 3, 60, 60]
        if inductance:
            x[4:6] = rng.uniform(-12, 12, 2)
        x[layout.reserve:layout.reserve + 2] = rng.uniform(0, 4, 2)
        m = (*rng.uniform(-40, 40, 2), False, False, 0.04, 0.0,
             *(float(v) for v in rng.choice([2.0, 10.0], 2)),
             *(bool(v) for v in rng.choice([False, True], 2)))
        out = rhs(x, m)
        ua1, ua2, i1, i2 = electrical(x, m)  # the reference: amplifier_output
        q, v = np.array(x[0:2]), np.array(x[2:4])
        torque = np.array([k2[0] * i1 - fr[0].slope * v[0] - 0.04, k2[1] * i2 - b2 * v[1]])
        accel = np.linalg.solve(mass_matrix(p, q), torque - coriolis(p, q, v))
        np.testing.assert_allclose(out[0:4], [*v, *accel], rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(out[layout.reserve:layout.reserve + 2],
                                   [2.0 - abs(i1), 2.0 - abs(i2)], rtol=1e-13, atol=1e-13)
        e = layout.energy
        assert out[e] == pytest.approx(ua1 * i1 + ua2 * i2, rel=1e-13, abs=1e-13)
        assert out[e + 1] == pytest.approx(ra[0] * i1 ** 2 + ra[1] * i2 ** 2, rel=1e-13)


def test_stall_holds_the_peak_reserve_then_two_amps(params):
    """Link 1 blocked at 24 V: 24/ra = 7.06 A until the 4 A·s reserve is spent, then 2 A."""
    p = params.replace(f1_1=50.0, f2_1=50.0)
    plant = Plant(build_arm_model(p), friction="stiction")
    amp, ra = p.amplifier, p.motor.ra_1
    i_stall = amp.v_max / ra
    t_empty = (amp.i_peak - amp.i_cont) * amp.t_peak / (i_stall - amp.i_cont)
    for _ in range(int(t_empty / 1e-3) - 1):
        plant.step(1e-3, (24.0, 0.0))
        assert plant.current[0] == pytest.approx(i_stall, rel=1e-12)
    for _ in range(3):
        plant.step(1e-3, (24.0, 0.0))
    assert plant.current[0] == pytest.approx(amp.i_cont, rel=1e-12)
    assert plant.applied_voltage[0] == pytest.approx(ra * amp.i_cont, rel=1e-12)
    assert plant.stuck[0]


def test_without_amplifier_the_demand_drives_the_armature(params):
    """amplifier=False (validation on recorded armature volts): no ±v_max, no current limit.
    Link 1 blocked at 40 V draws 40/ra = 11.8 A for a second, past v_max and the 10 A peak
    and long past the reserve's 4 A·s; the amplifier would give 24 V."""
    model = build_arm_model(params.replace(f1_1=50.0, f2_1=50.0))
    plant = Plant(model, friction="stiction", amplifier=False)
    for _ in range(1000):
        plant.step(1e-3, (40.0, 0.0))
    assert plant.applied_voltage[0] == 40.0 and plant.stuck[0]
    assert plant.current[0] == pytest.approx(40.0 / params.motor.ra_1, rel=1e-12)
    limited = Plant(model, friction="stiction")
    limited.step(1e-3, (40.0, 0.0))
    assert limited.applied_voltage[0] == pytest.approx(params.amplifier.v_max, rel=1e-12)


def test_max_step_splits_a_long_step_into_equal_substeps(params):
    """max_step = dt/10 takes the same ten RK4 steps as substeps=10 (bit for bit)."""
    model = build_arm_model(params)
    bounded, split = Plant(model, max_step=1e-3), Plant(model, substeps=10)
    for plant in (bounded, split):
        plant.reset(v=(1.0, -2.0))
        for k in range(20):
            plant.step(1e-2, (5.0 * np.sin(k), 2.0))
    np.testing.assert_array_equal(bounded.state, split.state)
    coarse = Plant(model)
    coarse.reset(v=(1.0, -2.0))
    for k in range(20):
        coarse.step(1e-2, (5.0 * np.sin(k), 2.0))
    assert np.abs(np.array(coarse.state) - bounded.state).max() > 1e-9   # it did take smaller steps
