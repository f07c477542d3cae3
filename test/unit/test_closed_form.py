"""The production rigid-body backends (bond graph, Pinocchio) against the hand derivation."""
import numpy as np
import pytest
from arm_closed_form import ClosedFormArm, compact_mass_bias, coriolis, mass_matrix

from dd2lm_sim.arm_model import BACKENDS, rigid_backend, scalar_mass_bias, state_mass_bias
from dd2lm_sim.rigid_body import PinocchioArm


def test_the_two_forms_of_the_hand_derivation_agree(params, rng):
    for rotor in (False, True):
        p = params.replace(rotor_inertia=rotor)
        for _ in range(20):
            q, v = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)
            m11, m12, m22, c1, c2 = compact_mass_bias(p, *q, *v)
            np.testing.assert_allclose([[m11, m12], [m12, m22]], mass_matrix(p, q), rtol=0, atol=1e-13)
            np.testing.assert_allclose([c1, c2], coriolis(p, q, v), rtol=0, atol=1e-13)


@pytest.mark.parametrize("backend,rotor", [("bondgraph", False), ("pinocchio", False), ("pinocchio", True)])
def test_backend_matches_the_hand_derivation(params, rng, backend, rotor):
    p = params.replace(rotor_inertia=rotor)
    arm, oracle = rigid_backend(backend, p), ClosedFormArm(p)
    for _ in range(20):
        q, v, a = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2), rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(arm.mass_matrix(q), oracle.mass_matrix(q), rtol=0, atol=1e-13)
        np.testing.assert_allclose(arm.bias(q, v), oracle.bias(q, v), rtol=0, atol=1e-12)
        np.testing.assert_allclose(arm.inverse(q, v, a), oracle.inverse(q, v, a), atol=1e-12)
        np.testing.assert_allclose(arm.forward(q, v, oracle.inverse(q, v, a)), a, atol=1e-10)
        np.testing.assert_allclose(oracle.forward(q, v, arm.inverse(q, v, a)), a, atol=1e-10)
    if backend == "pinocchio":
        assert arm.kinetic_energy(q, v) == pytest.approx(oracle.kinetic_energy(q, v), rel=1e-12)


def test_bondgraph_refuses_rotor_inertia(params):
    with pytest.raises(ValueError, match="rotor_inertia"):
        rigid_backend("bondgraph", params.replace(rotor_inertia=True))


def test_registered_and_adapters_agree(params, rng):
    """Every way the plant reads (M, c) from a backend gives the hand derivation's values."""
    assert set(BACKENDS) == {"bondgraph", "pinocchio"}
    bg = rigid_backend("bondgraph", params)
    pin_arm = rigid_backend("pinocchio", params)
    assert isinstance(pin_arm, PinocchioArm)

    class InverseOnly:  # a backend with nothing but inverse()
        inverse = staticmethod(pin_arm.inverse)

    class MatricesOnly:
        mass_matrix = staticmethod(pin_arm.mass_matrix)
        bias = staticmethod(pin_arm.bias)

    fns = [scalar_mass_bias(b) for b in (bg, pin_arm, InverseOnly(), MatricesOnly(), ClosedFormArm(params))]
    hot = [state_mass_bias(b) for b in (bg, pin_arm)]
    assert hot[0] is bg.state_mass_bias    # the generated function itself, no wrapper
    for _ in range(10):
        x = rng.uniform(-3, 3, 4)
        ref = compact_mass_bias(params, *x)
        for fn in fns:
            np.testing.assert_allclose(fn(*x), ref, atol=1e-12)
        for fn in hot:
            np.testing.assert_allclose(fn(tuple(x.tolist())), ref, atol=1e-12)
