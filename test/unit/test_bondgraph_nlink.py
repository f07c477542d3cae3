"""Planar n-link bond graphs against Pinocchio built independently (ABA, RNEA)."""
import numpy as np
import pinocchio as pin
import pytest
from lambdified import lambdify
from pinocchio_chain import pinocchio_arm

from dd2lm_sim.bondgraph import model_from_dict
from dd2lm_sim.bondgraph.forms import forward_form, inverse_form
from dd2lm_sim.bondgraph.nlink import planar_arm
from dd2lm_sim.bondgraph.numeric import JointMap

G = 9.81


def arm_case(n, rng, gravity):
    lengths = rng.uniform(0.2, 0.6, n)
    masses = rng.uniform(0.2, 2.0, n)
    tips = rng.uniform(0.1, 0.8, n - 1)
    return lengths, masses, tips, (G if gravity else None)


@pytest.mark.parametrize("gravity", [False, True])
@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_nlink_forward_is_aba_and_inverse_is_rnea(n, gravity, rng):
    lengths, masses, tips, g = arm_case(n, rng, gravity)
    model = model_from_dict(planar_arm(lengths, masses, tip_masses=tips, gravity=g), f"{n}-link")
    fwd, inv = lambdify(forward_form(model)), lambdify(inverse_form(model))
    values = {k: float(v) for k, v in model.parameters.items()}
    pf, pi = fwd.params(values), inv.params(values)
    joints = JointMap(fwd.bind(pf))
    pm, pd = pinocchio_arm(lengths, masses, tips, g)
    for _ in range(5):
        q, v = rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n)
        tau, a = rng.uniform(-5, 5, n), rng.uniform(-20, 20, n)
        x = joints.state(q, v)
        np.testing.assert_allclose(joints.joint(x)[1], v, atol=1e-12)
        np.testing.assert_allclose(fwd.joint_acceleration(x, tau, pf), pin.aba(pm, pd, q, v, tau),
                                   rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(inv.y(np.r_[q, v], a, pi), pin.rnea(pm, pd, q, v, a),
                                   rtol=1e-9, atol=1e-9)


def test_gravity_torque_holds_the_arm_still(rng):
    lengths, masses, tips, g = arm_case(3, rng, True)
    model = model_from_dict(planar_arm(lengths, masses, tip_masses=tips, gravity=g))
    inv = lambdify(inverse_form(model))
    p = inv.params({k: float(v) for k, v in model.parameters.items()})
    # arm stretched horizontally: joint 1 carries the moment of every mass about the base
    tau = inv.y(np.zeros(6), np.zeros(3), p)
    centres = np.cumsum(np.r_[0, lengths[:-1]]) + lengths / 2
    tip_x = np.cumsum(lengths)[:-1]
    assert tau[0] == pytest.approx(g * (masses @ centres + tips @ tip_x), rel=1e-12)
    # pointing straight up: no gravity torque
    np.testing.assert_allclose(inv.y(np.r_[np.pi / 2, 0, 0, 0, 0, 0], np.zeros(3), p), 0, atol=1e-12)


def test_generated_two_link_with_motors_is_the_shipped_dd2lm(params, rng):
    from dd2lm_sim.bondgraph.backend import BondGraphArm
    a, m, f = params.arm, params.motor, params.friction
    data = planar_arm([a.l1, a.l2], [a.m1, a.m2], tip_masses=[a.mm],
                      motors={"k2": m.k2, "ra": m.ra, "b": f.b})
    model = model_from_dict(data)
    fwd = lambdify(forward_form(model))
    p = fwd.params({k: float(v) for k, v in model.parameters.items()})
    joints, shipped = JointMap(fwd.bind(p)), BondGraphArm(params)
    for _ in range(10):
        q, v, u = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2), rng.uniform(-24, 24, 2)
        np.testing.assert_allclose(fwd.joint_acceleration(joints.state(q, v), u, p),
                                   shipped.forward_voltage(q, v, u), rtol=1e-10, atol=1e-10)


def test_generator_rejects_inconsistent_sizes():
    with pytest.raises(ValueError, match="one mass per link"):
        planar_arm([0.3, 0.3], [1.0])
    with pytest.raises(ValueError, match="tip_masses: at most 1"):
        planar_arm([0.3, 0.3], [1.0, 1.0], tip_masses=[0.1, 0.2])
