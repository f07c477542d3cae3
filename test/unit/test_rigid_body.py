"""The Pinocchio model against the hand derivation and the thesis's eq 6.34-6.35."""
import numpy as np
import pinocchio as pin
import pytest
from arm_closed_form import coriolis, mass_matrix, thesis_inverse

from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.rigid_body import PinocchioArm, urdf


def random_states(rng, n=50):
    return (rng.uniform(-np.pi, np.pi, (n, 2)), rng.uniform(-5, 5, (n, 2)),
            rng.uniform(-50, 50, (n, 2)))


@pytest.mark.parametrize("rotor", [False, True])
def test_mass_matrix_and_bias_match_hand_derivation(params, rng, rotor):
    params = params.replace(rotor_inertia=rotor)
    arm = PinocchioArm(params)
    for q, v, _ in zip(*random_states(rng)):
        M = arm.mass_matrix(q)
        np.testing.assert_allclose(M, mass_matrix(params, q), rtol=0, atol=1e-10)
        np.testing.assert_allclose(arm.bias(q, v), coriolis(params, q, v), rtol=0, atol=1e-10)
        assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)


def test_rotor_inertia_changes_the_model(params):
    q = np.zeros(2)
    delta = (PinocchioArm(params.replace(rotor_inertia=True)).mass_matrix(q)
             - PinocchioArm(params).mass_matrix(q))
    a = params.arm
    np.testing.assert_allclose(delta, [[a.jr1 + a.jr2, a.jr2], [a.jr2, a.jr2]], atol=1e-12)


def test_inverse_with_viscous_friction_is_eq_6_34_6_35(params, rng):
    model = build_arm_model(params, "pinocchio")
    for q, v, a in zip(*random_states(rng)):
        np.testing.assert_allclose(model.inverse_torque(q, v, a, "viscous"),
                                   thesis_inverse(params, q, v, a), rtol=0, atol=1e-10)


@pytest.mark.parametrize("friction", ["none", "viscous", "stiction"])
def test_forward_inverts_inverse(params, rng, friction):
    model = build_arm_model(params, "pinocchio")
    for q, v, a in zip(*random_states(rng)):
        u = model.inverse_voltage(q, v, a, friction)
        np.testing.assert_allclose(model.forward_from_voltage(q, v, u, friction), a, rtol=1e-9, atol=1e-9)


def test_kinetic_energy_is_half_vMv(params, rng):
    arm = PinocchioArm(params)
    for q, v, _ in zip(*random_states(rng, 10)):
        assert arm.kinetic_energy(q, v) == pytest.approx(0.5 * v @ mass_matrix(params, q) @ v, rel=1e-12)


def test_urdf_describes_the_arm(params):
    text = urdf(params)
    model = pin.buildModelFromXML(text)
    assert [model.names[i] for i in range(1, model.njoints)] == ["joint1", "joint2"]
    total = sum(model.inertias[i].mass for i in range(1, model.njoints))
    a = params.arm
    assert total == pytest.approx(a.m1 + a.m2 + a.mm)
    assert model.jointPlacements[2].translation[0] == pytest.approx(a.l1)


def test_horizontal_plane_has_no_gravity_torque(params, rng):
    arm = PinocchioArm(params)
    for q in rng.uniform(-3, 3, (10, 2)):
        np.testing.assert_allclose(arm.inverse(q, np.zeros(2), np.zeros(2)), 0, atol=1e-14)
