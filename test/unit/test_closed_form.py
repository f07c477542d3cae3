"""The production rigid-body backends (bond graph, Pinocchio) against the hand derivation."""
import numpy as np
import pytest
from arm_closed_form import ClosedFormArm, compact_mass_bias, coriolis, mass_matrix

from dd2lm_sim.arm_model import BACKENDS, build_arm_model, scalar_mass_bias, state_mass_bias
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
    arm, oracle = build_arm_model(p, backend).rigid, ClosedFormArm(p)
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
        build_arm_model(params.replace(rotor_inertia=True), "bondgraph")


def test_registered_and_adapters_agree(params, rng):
    """Every way the plant reads (M, c) from a backend gives the hand derivation's values."""
    assert set(BACKENDS) == {"bondgraph", "pinocchio"}
    bg = build_arm_model(params, "bondgraph").rigid
    pin_arm = build_arm_model(params, "pinocchio").rigid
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


def test_build_arm_model_keeps_what_it_was_built_with(params, tmp_path):
    """The model keeps its parameters, backend and bond-graph file; the file reaches the
    generated code (and the observer form): here one that fixes m2 at twice the arm's."""
    from dd2lm_control.observer import observer_form
    from dd2lm_sim.bondgraph.numeric import DEFAULT_MODEL_FILE

    model = build_arm_model(params)
    assert (model.params, model.backend, model.model_file) == (params, "bondgraph", None)
    heavy = tmp_path / "heavy.yaml"
    heavy.write_text(DEFAULT_MODEL_FILE.read_text().replace("  m2: arm.m2\n", "  m2: 0.66\n"))
    q = np.array([0.3, 0.8])
    on_file = build_arm_model(params, model_file=heavy)
    assert on_file.model_file == heavy and on_file.params is params
    np.testing.assert_allclose(on_file.rigid.mass_matrix(q),
                               mass_matrix(params.replace(m2=0.66), q), rtol=0, atol=1e-13)
    assert observer_form(params, model_file=heavy).E([0.0, 0.0, 0.0, 0.8])[1, 0] == pytest.approx(
        2 * observer_form(params).E([0.0, 0.0, 0.0, 0.8])[1, 0], rel=1e-12)   # E21 ∝ m2
    with pytest.raises(ValueError, match="pinocchio backend builds its URDF from the parameters"):
        build_arm_model(params, "pinocchio", model_file=heavy)
