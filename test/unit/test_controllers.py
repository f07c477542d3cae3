"""Controllers: the laws as printed, eq 6.10 under computed torque, bumpless switching."""
import numpy as np
import pytest

from dd2lm_control.controllers import CONTROLLERS, BumplessSwitch, make_controller
from dd2lm_control.experiments import RunSpec, run
from dd2lm_control.experiments.arms import ModelArm
from dd2lm_control.gains import critically_damped_kv, gains_for_bandwidth
from dd2lm_control.trajectories import make_profile
from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.signals import JointState, Reference

STATE = JointState(np.array([0.2, -0.4]), np.array([0.5, -1.0]))
REF = Reference(np.array([0.3, -0.1]), np.array([0.7, 0.2]), np.array([1.5, -2.0]))


def test_pd_laws_are_eq_5_27_and_1_4(model):
    ij = make_controller("independent_joint", model)          # table 5.1
    u = ij.law(0.0, STATE, REF)          # unclamped law
    np.testing.assert_allclose(u, [100 * 0.1 - 30 * 0.5, 132 * 0.3 - 28 * (-1.0)])
    ff = make_controller("pd_velocity_ff", model)             # table 6.1
    np.testing.assert_allclose(ff.law(0.0, STATE, REF), [35 * 0.1 + 17 * 0.2, 20 * 0.3 + 4 * 1.2])


def test_model_based_laws_are_eq_1_10_and_6_2_to_6_4_through_6_36(params, model):
    pin_model = build_arm_model(params, "pinocchio")
    ff = make_controller("feedforward", model, kp=(35, 20), kv=(17, 4))
    expected = (pin_model.inverse_voltage(REF.q, REF.v, REF.a, "viscous")
                + [35 * 0.1 + 17 * 0.2, 20 * 0.3 + 4 * 1.2])
    np.testing.assert_allclose(ff.law(0.0, STATE, REF), expected)
    ct = make_controller("computed_torque", model, kp=25, kv=10)
    a_star = REF.a + 10 * (REF.v - STATE.v) + 25 * (REF.q - STATE.q)
    tau = pin_model.rigid.inverse(STATE.q, STATE.v, a_star) + np.asarray(params.friction.b) * STATE.v
    k2, ra = np.asarray(params.motor.k2), np.asarray(params.motor.ra)
    np.testing.assert_allclose(ct.law(0.0, STATE, REF), ra / k2 * tau + k2 * STATE.v, rtol=1e-12)


def test_voltage_clamp_and_bad_gains(params, model):
    far = Reference(np.array([10.0, -10.0]), np.zeros(2), np.zeros(2))
    u = make_controller("independent_joint", model).update(0.0, STATE, far)
    np.testing.assert_array_equal(u, [params.amplifier.v_max, -params.amplifier.v_max])
    nan_state = JointState(np.array([np.nan, 0.0]), np.zeros(2))
    np.testing.assert_array_equal(make_controller("computed_torque", model).update(0.0, nan_state, REF)[0], 0.0)
    with pytest.raises(ValueError, match="gain kp"):
        make_controller("computed_torque", model, kp=(-1, 2))
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        make_controller("pid", model)
    with pytest.raises(ValueError, match="friction model 'coulomb'"):
        make_controller("feedforward", model, friction="coulomb")
    assert set(CONTROLLERS) == {"independent_joint", "pd_velocity_ff", "feedforward", "computed_torque"}


def test_critically_damped_gain_rule_eq_6_40():
    assert critically_damped_kv(25.0) == pytest.approx(10.0)
    g = gains_for_bandwidth([5.0, 8.0])
    assert g == {"kp": (25.0, 64.0), "kv": (10.0, 16.0)}
    # the error polynomial s² + kv·s + kp then has a double root at −ωn
    assert np.allclose(np.roots([1, g["kv"][1], g["kp"][1]]), [-8.0, -8.0], atol=1e-6)


def _computed_torque_error(model, e0, duration=3.0):
    spec = RunSpec("ct", make_profile("smooth"), make_controller("computed_torque", model, kp=25, kv=10),
                   feedback="true", q0=tuple(-np.asarray(e0)), duration=duration)
    r = run(spec, model)
    assert np.abs(r.u_cmd).max() < model.params.amplifier.v_max   # the law never saturates here
    return r.t, r.q_ref - r.q


def test_computed_torque_error_obeys_eq_6_10_critically_damped(model):
    """Exact model, no noise: e = (e0 + (ė0 + ωe0)t)·exp(−ωt), ω = √kp = 5 (ė0 = 0)."""
    e0 = np.array([0.3, -0.3])
    t, e = _computed_torque_error(model, e0)
    analytic = np.outer((1 + 5.0 * t) * np.exp(-5.0 * t), e0)
    assert np.abs(e - analytic).max() < 2e-3 * np.abs(e0).max()   # ZOH at 1 kHz only
    assert np.all(np.sign(e[t < 2.0]) == np.sign(e0))               # critically damped: no overshoot


def test_computed_torque_decouples_the_links(model):
    """An error on link 1 alone leaves link 2 on its trajectory (eq 6.10 is decoupled)."""
    t, e = _computed_torque_error(model, np.array([0.1, 0.0]))
    assert np.abs(e[:, 1]).max() < 2e-4
    spec = RunSpec("pd", make_profile("smooth"), make_controller("pd_velocity_ff", model),
                   feedback="true", q0=(-0.1, 0.0), duration=1.0)
    pd = run(spec, model)
    assert np.abs(pd.q_ref[:, 1] - pd.q[:, 1]).max() > 20 * np.abs(e[:, 1]).max()


def test_feedforward_with_exact_model_tracks_from_rest(model):
    spec = RunSpec("ff", make_profile("smooth"), make_controller("feedforward", model, kp=0, kv=0),
                   feedback="true")
    r = run(spec, model)
    assert np.abs(r.q_ref - r.q).max() < 1e-3


def test_bumpless_switch_has_no_voltage_step(model):
    """Switch independent joint -> computed torque mid-move: no step, then the new law."""
    profile = make_profile("smooth")
    dt, t_switch = 1e-3, 1.2
    laws = {"pd": make_controller("independent_joint", model),
            "ct": make_controller("computed_torque", model)}

    def simulate(switch_law):
        arm = ModelArm(model)
        arm.reset((0.0, 0.0), (0.0, 0.0))
        out, err = [], []
        for k in range(2500):
            t = k * dt
            if abs(t - t_switch) < dt / 2:
                switch_law("ct")
            state, ref = arm.true_state(), profile.sample(t)
            out.append(controller(t, state, ref).copy())
            err.append(ref.q - state.q)
            arm.step(dt, out[-1])
        return np.array(out), np.array(err)

    switch = BumplessSwitch(laws, "pd", blend=0.1)
    controller = switch.update
    smooth, smooth_err = simulate(switch.switch)
    active = {"law": "pd"}

    def hard(name):
        active["law"] = name
    controller = lambda t, s, r: laws[active["law"]].update(t, s, r)  # noqa: E731
    abrupt, _ = simulate(hard)
    k = int(round(t_switch / dt))
    step_abrupt = np.abs(abrupt[k] - abrupt[k - 1]).max()
    step_smooth = np.abs(np.diff(smooth[k - 5:k + 5], axis=0)).max()
    typical = np.abs(np.diff(smooth[k - 100:k - 5], axis=0)).max()
    assert step_abrupt > 5.0                       # the laws really differ here
    # no step at the switch: only the offset's decay, step·dt/blend, on top of the usual slope
    assert step_smooth < 1.5 * step_abrupt * dt / 0.1 + 3 * typical
    # and once the offset has decayed, computed torque has pulled the PD lag in
    assert np.abs(smooth_err[k - 1]).max() > 0.05
    assert np.abs(smooth_err[-1]).max() < 0.01


def test_inverse_model_backends_agree_with_eq_6_34(params, model, rng):
    """Computed torque on the generated model (default) and on Pinocchio gives the
    voltages of eq 6.34-6.36 written out by hand (test oracle)."""
    from arm_closed_form import thesis_inverse
    bg_ct = make_controller("computed_torque", model)
    pin_ct = make_controller("computed_torque", build_arm_model(params, "pinocchio"))
    assert bg_ct.backend == "bondgraph" and pin_ct.describe()["backend"] == "pinocchio"
    assert bg_ct.model is model
    k2, ra = np.array(params.motor.k2), np.array(params.motor.ra)
    for _ in range(20):
        s = JointState(rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2))
        r = Reference(rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-20, 20, 2))
        a = r.a + np.array(bg_ct.kv) * (r.v - s.v) + np.array(bg_ct.kp) * (r.q - s.q)
        expected = ra / k2 * thesis_inverse(params, s.q, s.v, a) + k2 * s.v
        np.testing.assert_allclose(bg_ct.law(0.0, s, r), expected, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(pin_ct.law(0.0, s, r), expected, rtol=1e-9, atol=1e-9)
