"""Friction from the model in the controllers and the observer (issue 18 §1).

The smooth Coulomb law, its compensation in computed torque and feed-forward
(the stiction bias of the closed loop removed), integral action bounded under
saturation, and the observer's smooth friction law unbiased while a link sticks.
"""
import math

import numpy as np
import pytest

from dd2lm_control.controllers import make_controller
from dd2lm_control.observer import Observer, observer_form
from dd2lm_sim.signals import JointState, Reference
from dd2lm_sim.smooth_friction import SmoothCoulomb

STATE = JointState(np.array([0.2, -0.4]), np.array([0.5, -1.0]))
REF = Reference(np.array([0.3, -0.1]), np.array([0.7, -0.2]), np.array([1.5, -2.0]))


def test_smooth_coulomb_levels_and_zero_crossing(params):
    law = SmoothCoulomb(params, 0.05)
    f1, f2 = params.friction.f1, params.friction.f2
    for j in (0, 1):
        assert law.coulomb(j, 1.0) == pytest.approx(f1[j], rel=1e-7)     # 20 widths: the level
        assert law.coulomb(j, -1.0) == pytest.approx(-f2[j], rel=1e-7)
        assert law.coulomb(j, 0.0) == 0.0
        assert law.coulomb(j, 0.05) == pytest.approx(f1[j] * math.tanh(1.0))
    with pytest.raises(ValueError, match=r"width = 0 .* > 0 rad/s"):
        SmoothCoulomb(params, 0)


def test_compensation_adds_the_levels_on_the_desired_velocity_s_sign(params, model):
    """τc(θ̇d) and (B − b)·θ̇ as volts ra/k2·τ on top of the plain law, nothing else."""
    ra_k2 = np.array([params.motor.ra_1 / params.motor.k2[0], params.motor.ra_2 / params.motor.k2[1]])
    b, B = np.array(params.friction.b), np.array(params.friction.B)
    law = SmoothCoulomb(params, 0.05)
    tc = np.array([law.coulomb(j, REF.v[j]) for j in (0, 1)])
    for name, v_visc in (("computed_torque", STATE.v), ("feedforward", REF.v)):
        plain = make_controller(name, model).law(0.0, STATE, REF)
        comp = make_controller(name, model, coulomb=True, coulomb_width=0.05).law(0.0, STATE, REF)
        np.testing.assert_allclose(comp - plain, ra_k2 * ((B - b) * v_visc + tc), rtol=1e-9, atol=1e-12)
    assert tc[0] > 0 > tc[1]      # θ̇d = (0.7, −0.2): f1 on joint 1, −f2 on joint 2
    with pytest.raises(ValueError, match="already holds the Coulomb"):
        make_controller("computed_torque", model, friction="stiction", coulomb=True)


def test_friction_compensation_removes_the_stiction_bias_in_closed_loop(params):
    """The demo's loop offline (computed torque on the RK4 observer, stiction in the arm): the
    viscous-only models leave joint 2 tens of mrad behind; with the levels compensated and the
    observer's smooth law the error falls by more than 5× and the arm ends on its set point."""
    from dd2lm_control.identification.pipeline import closed_loop, tracking
    from dd2lm_sim.arm_model import build_arm_model

    arm = build_arm_model(params)
    before = tracking(closed_loop(arm, params, False))
    after = tracking(closed_loop(arm, params, True))
    assert before["rms_rad"][1] > 0.03 and before["final_rad"][1] > 0.03      # the bias (fig 5.27)
    assert max(after["rms_rad"]) < before["rms_rad"][1] / 5
    assert max(after["rms_rad"]) < 0.005 and max(after["final_rad"]) < 0.005


def test_anti_windup_bounds_the_integral_under_saturation(model):
    """A joint held far from its set point saturates: the integral does not grow while the error
    drives the output further; below the limit it integrates and is clamped at ±i_max."""
    ct = make_controller("computed_torque", model, ki=(50.0, 50.0), i_max=(2.0, 2.0))
    held = JointState(np.zeros(2), np.zeros(2))
    far = Reference(np.array([2.0, 2.0]), np.zeros(2), np.zeros(2))   # kp·e = 50 rad/s²: ±24 V
    for k in range(2000):
        u = ct.update(k * 1e-3, held, far)
    assert np.all(np.abs(u) == ct.v_max)
    assert ct.integral(0) == 0.0 and ct.integral(1) == 0.0
    near = Reference(np.array([0.01, 0.01]), np.zeros(2), np.zeros(2))  # not saturated
    for k in range(2000, 12000):
        u = ct.update(k * 1e-3, held, near)
    assert np.all(np.abs(u) < ct.v_max)
    assert ct.integral(0) == pytest.approx(2.0) and ct.integral(1) == pytest.approx(2.0)
    assert ct._z[0] == pytest.approx(2.0 / 50.0)       # the state itself bounded, not just its use
    ct.reset()
    assert ct.integral(0) == 0.0
    assert ct.describe()["ki"] == [50.0, 50.0]


def test_integral_action_removes_a_steady_offset(model):
    """A constant torque disturbance the model lacks: PD leaves an offset, the integral not."""
    from dd2lm_sim.plant import Plant

    def final_error(ki):
        plant = Plant(model, friction="none")
        ct = make_controller("computed_torque", model, ki=ki, i_max=50.0)
        ref = Reference(np.array([0.3, -0.2]), np.zeros(2), np.zeros(2))
        plant.reset(q=(0.3, -0.2))
        for k in range(6000):
            u = ct.update(k * 1e-3, JointState(plant.q, plant.v), ref) + np.array([1.0, 0.5])
            plant.step(1e-3, u)
        return np.abs(ref.q - plant.q)
    assert np.all(final_error(0.0) > 1e-3)
    assert np.all(final_error(40.0) < 1e-4)


def _stuck_estimates(params, friction, seconds=2.0):
    """Observer estimate of a link held by stiction: joint 2 at rest under 0.6·f1_2 of motor torque."""
    form = observer_form(params, "bondgraph", friction)
    obs = Observer(form, poles=(-40.0,) * 4, outputs=("th1", "th2", "w1"), integrator="rk4")
    q = np.array([0.1, -0.3])
    obs.reset(q, np.zeros(2))
    u = np.array([0.0, 0.6 * params.friction.f1[1] * params.motor.ra_2 / params.motor.k2[1]])
    w = []
    for _ in range(int(seconds * 1000)):
        w.append(obs.update(1e-3, JointState(q, np.zeros(2)), u).v.copy())
    return np.array(w)


def test_observer_smooth_friction_is_unbiased_while_a_link_sticks(params):
    """Under 0.6·f1 the viscous model slides (its estimate of the stuck link's speed is off by
    ~0.05 rad/s); the smooth law holds it to its creep, width·atanh(0.6) = 6.9 mrad/s at most."""
    from dd2lm_control.observer.form import SMOOTH_WIDTH

    viscous = _stuck_estimates(params, "viscous")
    smooth = _stuck_estimates(params, "smooth")
    bias_viscous = np.abs(viscous[-500:, 1]).mean()     # [rad/s] joint 2, last 0.5 s
    bias_smooth = np.abs(smooth[-500:, 1]).mean()
    assert bias_viscous > 0.04
    assert bias_smooth < SMOOTH_WIDTH * math.atanh(0.6) and bias_smooth < 0.12 * bias_viscous
    assert np.abs(smooth[-500:, 0]).max() < 1e-3


def test_smooth_form_is_the_viscous_form_plus_the_known_friction_input(params):
    """ẋ of the smooth law = ẋ of the viscous form with ra/k2·((B − b)·ω + τc(ω)) taken off the volts;
    with no Coulomb levels and B = b the two forms are the same."""
    smooth = observer_form(params, "bondgraph", "smooth", width=0.02)
    viscous = observer_form(params, "bondgraph", "viscous")
    x = viscous.state_from_joint(np.array([0.3, -0.5]), np.array([0.4, -0.07]))
    u, l = np.array([2.0, -1.0]), np.zeros(4)
    law = SmoothCoulomb(params, 0.02)
    _, w = viscous.joint_from_state(x)
    shifted = u - np.array(law.volts_per_torque) * np.array([law.extra(j, w[j]) for j in (0, 1)])
    np.testing.assert_allclose(smooth.xdot(x, u, l), viscous.xdot(x, shifted, l), rtol=1e-12)
    frictionless = params.replace(f1_1=0.0, f2_1=0.0, f1_2=0.0, f2_2=0.0, B_1=params.friction.b[0],
                                  B_2=params.friction.b[1])
    same = observer_form(frictionless, "bondgraph", "smooth")
    np.testing.assert_allclose(same.xdot(x, u, l), viscous.xdot(x, u, l), rtol=1e-12)
    with pytest.raises(ValueError, match="appendix-b"):
        observer_form(params, "appendix-b", "smooth")
