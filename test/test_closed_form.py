"""The closed-form rigid-body backend against Pinocchio and the hand derivation."""
import numpy as np
import pytest

from arm_closed_form import coriolis, mass_matrix
from dd2lm_sim.arm_model import BACKENDS, rigid_backend
from dd2lm_sim.closed_form import ClosedFormArm, scalar_mass_bias
from dd2lm_sim.rigid_body import PinocchioArm


@pytest.mark.parametrize("rotor", [False, True])
def test_matches_pinocchio_and_lagrange(params, rng, rotor):
    p = params.replace(rotor_inertia=rotor)
    cf, pin_arm = ClosedFormArm(p), PinocchioArm(p)
    for _ in range(20):
        q, v, a = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2), rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(cf.mass_matrix(q), pin_arm.mass_matrix(q), rtol=0, atol=1e-13)
        np.testing.assert_allclose(cf.mass_matrix(q), mass_matrix(p, q), rtol=0, atol=1e-13)
        np.testing.assert_allclose(cf.bias(q, v), coriolis(p, q, v), rtol=0, atol=1e-12)
        np.testing.assert_allclose(cf.inverse(q, v, a), pin_arm.inverse(q, v, a), atol=1e-12)
        np.testing.assert_allclose(cf.forward(q, v, cf.inverse(q, v, a)), a, atol=1e-10)
        assert cf.kinetic_energy(q, v) == pytest.approx(pin_arm.kinetic_energy(q, v), rel=1e-12)


def test_registered_and_adapters_agree(params, rng):
    assert "closed_form" in BACKENDS and "pinocchio" in BACKENDS
    cf = rigid_backend("closed_form", params)
    pin_arm = rigid_backend("pinocchio", params)

    class InverseOnly:  # a backend with nothing but inverse(), like a generated model
        inverse = staticmethod(pin_arm.inverse)

    class MatricesOnly:
        mass_matrix = staticmethod(pin_arm.mass_matrix)
        bias = staticmethod(pin_arm.bias)

    fns = [scalar_mass_bias(b) for b in (cf, pin_arm, InverseOnly(), MatricesOnly())]
    for _ in range(10):
        x = rng.uniform(-3, 3, 4)
        ref = fns[0](*x)
        for fn in fns[1:]:
            np.testing.assert_allclose(fn(*x), ref, atol=1e-12)
