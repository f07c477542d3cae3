"""The observer's friction choice reaches its form (issue 19): none is getgains.m's model,
viscous the file's R:b; what the bond-graph form cannot hold is refused by name."""
from __future__ import annotations

import json

import numpy as np
import pytest

from dd2lm.cli.main import main
from dd2lm_control.observer import Observer, design_gain, observer_form
from dd2lm_sim.params import load_params

#: §5.3.2: "the eigenvalues of the E⁻¹A matrix at the point of linearisation are [0,0,-0.2067,-0.0239]"
THESIS_POLES = [-0.2067, -0.0239, 0.0, 0.0]


@pytest.fixture(scope="module")
def params():
    return load_params()


def _open_loop(form):
    return np.sort(np.real(design_gain(form).open_loop))


@pytest.mark.parametrize("form", ["bondgraph", "appendix-b"])
def test_friction_none_is_the_frictionless_model_of_getgains(params, form):
    np.testing.assert_allclose(_open_loop(observer_form(params, form, "none")), THESIS_POLES, atol=5e-5)
    viscous = _open_loop(observer_form(params, form, "viscous"))
    np.testing.assert_allclose(viscous[:2], [-1.7437, -0.2221], atol=5e-4)


def test_bondgraph_friction_changes_the_equations_and_the_gain(params):
    none, viscous = (observer_form(params, "bondgraph", f) for f in ("none", "viscous"))
    x, u, l = np.array([0.01, -0.02, 0.3, 0.7]), np.array([5.0, -3.0]), np.zeros(4)
    b1, b2 = params.friction.b
    # the friction torques b·ω enter the momentum rows only: rhs differs by exactly them
    w1, w2 = none.joint_from_state(x)[1]
    np.testing.assert_allclose(none.rhs(x, u, l) - viscous.rhs(x, u, l), [b1 * w1 - b2 * w2, b2 * w2, 0, 0],
                               atol=1e-12)
    t_none, t_visc = design_gain(none).T, design_gain(viscous).T
    assert np.max(np.abs(t_none - t_visc)) > 0.05
    # the observer takes the design form's gain and runs its own model
    obs = Observer(viscous, design_form=none)
    np.testing.assert_allclose(obs.gain.T, t_none)
    assert obs.form is viscous


@pytest.mark.parametrize("friction", ["stiction", "coulomb"])
@pytest.mark.parametrize("form", ["bondgraph", "appendix-b"])
def test_a_law_the_form_cannot_hold_is_refused(params, form, friction):
    held = "none, viscous, smooth" if form == "bondgraph" else "none or viscous"   # the laws each form holds
    with pytest.raises(ValueError, match=f"observer friction = '{friction}'.*{held}"):
        observer_form(params, form, friction)


@pytest.mark.parametrize("key", ["arm.rotor_inertia", "motor.inductance"])
def test_rotor_inertia_and_inductance_are_refused(params, key):
    with pytest.raises(ValueError, match="rotor_inertia = .*inductance = .*must be false"):
        observer_form(params.replace(**{key.split(".")[1]: True}), "bondgraph")


def test_observer_gains_friction_option(capsys):
    """Default: the thesis's design model (none), whose T is obfb.tas's."""
    assert main(["observer-gains", "--json"]) == 0
    default = json.loads(capsys.readouterr().out)
    assert default["friction"] == "none"
    np.testing.assert_allclose(default["open_loop_poles"], [-0.2067, -0.0239, 0.0, 0.0], atol=5e-5)
    assert main(["observer-gains", "--json", "--friction", "viscous"]) == 0
    viscous = json.loads(capsys.readouterr().out)
    assert abs(viscous["open_loop_poles"][0] - (-1.7437)) < 5e-4
    with pytest.raises(SystemExit):
        main(["observer-gains", "--friction", "stiction"])
    assert "invalid choice: 'stiction'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["observer-gains", "--help"])
    assert "default: none" in " ".join(capsys.readouterr().out.split())
