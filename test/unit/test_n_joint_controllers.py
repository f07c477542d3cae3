"""Controllers on an arm of three joints (config/models/three_link.yaml): gains, limits and
the laws per joint, computed torque's decoupled error dynamics (eq 6.10) on the 3-link model."""
import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dd2lm_control.controllers import BumplessSwitch, clamp, make_controller
from dd2lm_control.gains import gains_for_bandwidth, per_joint
from dd2lm_sim.signals import JointState, Reference
from three_link import three_link_arm

STATE = JointState(np.array([0.2, -0.4, 0.3]), np.array([0.5, -1.0, 0.8]))
REF = Reference(np.array([0.3, -0.1, 0.1]), np.array([0.7, 0.2, -0.4]), np.array([1.5, -2.0, 3.0]))


@pytest.fixture(scope="module")
def arm3():
    """The 3-link arm model (its joint count from the model file)."""
    model = three_link_arm()
    assert model.n_joints == 3
    return model


def test_gains_are_one_per_joint():
    assert per_joint("kp", 4.0, 3) == (4.0, 4.0, 4.0)
    assert per_joint("kp", [1, 2, 3], 3) == (1.0, 2.0, 3.0)
    for bad in ([1, 2], [1, -2, 3], [1, np.nan, 3], "x"):
        with pytest.raises(ValueError, match="gain kp .* one number or 3"):
            per_joint("kp", bad, 3)
    assert gains_for_bandwidth(5.0, n_joints=3) == {"kp": (25.0,) * 3, "kv": (10.0,) * 3}
    assert gains_for_bandwidth([2.0, 5.0, 10.0])["kp"] == (4.0, 25.0, 100.0)


def test_pd_laws_per_joint_and_the_dd2lm_defaults_stay_two_joint(arm3):
    with pytest.raises(ValueError, match="independent_joint: kp has no default for a 3-joint arm"):
        make_controller("independent_joint", arm3)
    ij = make_controller("independent_joint", arm3, kp=(10, 20, 30), kv=(1, 2, 3))
    np.testing.assert_allclose(ij.law(0.0, STATE, REF), [10 * 0.1 - 0.5, 20 * 0.3 + 2.0, 30 * -0.2 - 2.4])
    ff = make_controller("pd_velocity_ff", arm3, kp=5, kv=(1, 2, 3))
    np.testing.assert_allclose(ff.law(0.0, STATE, REF), [5 * 0.1 + 0.2, 5 * 0.3 + 2 * 1.2, 5 * -0.2 + 3 * -1.2])


def test_computed_torque_and_feedforward_run_the_3_link_inverse_model(arm3):
    ct = make_controller("computed_torque", arm3)        # §6.4.2's 25, 10 on every joint
    assert ct.kp == (25.0,) * 3 and ct.kv == (10.0,) * 3
    a_star = REF.a + 10 * (REF.v - STATE.v) + 25 * (REF.q - STATE.q)
    np.testing.assert_allclose(ct.law(0.0, STATE, REF), arm3.inverse_voltage(STATE.q, STATE.v, a_star),
                               rtol=1e-12)
    ff = make_controller("feedforward", arm3, kp=(3, 2, 1), kv=0.5, ki=(1.0, 0.0, 2.0))
    u = ff.law(0.0, STATE, REF)
    pd = np.array([3, 2, 1]) * (REF.q - STATE.q) + 0.5 * (REF.v - STATE.v)
    np.testing.assert_allclose(u, arm3.inverse_voltage(REF.q, REF.v, REF.a) + pd, rtol=1e-12)
    ff.integrate(0.2, REF.q - STATE.q, u)     # the law stepped at t = 0: ∫e dt over 0.2 s, ki ≠ 0 only
    np.testing.assert_allclose([ff.integral(j) for j in range(3)], [0.2 * 0.1, 0.0, 2 * 0.2 * -0.2])


def test_voltage_limit_per_joint(arm3):
    far = Reference(np.array([10.0, -10.0, 10.0]), np.zeros(3), np.zeros(3))
    ij = make_controller("independent_joint", arm3, kp=50, kv=0, v_max=(24.0, 12.0, 6.0))
    np.testing.assert_array_equal(ij.update(0.0, STATE, far), [24.0, -12.0, 6.0])
    assert ij.describe()["v_max"] == [24.0, 12.0, 6.0]
    np.testing.assert_array_equal(clamp(np.array([30.0, np.nan, -30.0]), 10.0), [10.0, 0.0, -10.0])
    with pytest.raises(ValueError, match=r"v_max = \(24, 12\) must be one voltage or 3"):
        make_controller("computed_torque", arm3, v_max=(24, 12))
    with pytest.raises(ValueError, match="must be finite voltages > 0 V"):
        make_controller("computed_torque", arm3, v_max=(24, 0, 5))
    ct = make_controller("computed_torque", arm3, v_max=(24.0, 12.0, 6.0))
    switch = BumplessSwitch({"ct": ct, "ij": ij}, "ct")
    before = switch.update(0.0, STATE, REF).copy()
    assert before.shape == (3,)
    switch.switch("ij")
    np.testing.assert_allclose(switch.update(0.0, STATE, REF), before)   # no voltage step


def test_computed_torque_error_on_3_links_obeys_eq_6_10(arm3):
    """Continuous computed torque on the exact 3-link model: each joint's error is
    (e0 + ω·e0·t)·exp(−ωt), ω = √kp = 5, whatever the other joints do."""
    ct = make_controller("computed_torque", arm3, v_max=1e6)
    w = 2 * np.pi / 2.0
    amp = np.array([0.8, -1.0, 1.5])

    def ref(t):
        return Reference(amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w * w * np.sin(w * t))

    def xdot(t, x):
        u = ct.law(t, JointState(x[:3], x[3:]), ref(t))
        return np.r_[x[3:], arm3.forward_from_voltage(x[:3], x[3:], u)]

    e0 = np.array([0.1, -0.05, 0.0])
    t = np.linspace(0.0, 1.0, 11)
    sol = solve_ivp(xdot, (0.0, 1.0), np.r_[-e0, amp * w], t_eval=t, rtol=1e-9, atol=1e-11)
    e = np.array([ref(tk).q for tk in t]) - sol.y[:3].T
    np.testing.assert_allclose(e, np.outer((1 + 5.0 * t) * np.exp(-5.0 * t), e0), atol=1e-6)


def test_simulate_takes_the_model_file(capsys):
    """``simulate --model FILE`` runs the arm of that file: the DD2lm's file gives the default
    run's numbers, and the run's record names the file."""
    from dd2lm.cli.main import main
    from dd2lm_sim.paths import config_dir
    argv = ["simulate", "--scenario", "ct-feedback", "--duration", "0.3", "--json"]
    assert main(argv) == 0
    default = json.loads(capsys.readouterr().out)
    dd2lm = str(config_dir() / "models" / "dd2lm.yaml")
    assert main(argv + ["--model", dd2lm]) == 0
    given = json.loads(capsys.readouterr().out)
    assert given["runs"][0]["metrics"] == default["runs"][0]["metrics"]
    assert given["runs"][0]["config"]["model_file"] == dd2lm and "model_file" not in default["runs"][0]["config"]
    assert main(argv + ["--differentiate", "3"]) == 2
    assert "--differentiate 3 is out of range: must be a joint 1..2" in capsys.readouterr().err
