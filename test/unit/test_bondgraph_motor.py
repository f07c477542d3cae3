"""The motor law derived from a model file's actuator sub-graphs (eq 6.36 for the DD2lm).

The backend's voltages come from the file's own motor elements, so a file with
another motor (here: a series resistor and a 2:1 gear on joint 1) gets its own law,
and one whose actuator stores energy (an armature inductance) is refused.
"""
import numpy as np
import pytest
import sympy as sp
import yaml

from dd2lm_sim.bondgraph.backend import BondGraphArm
from dd2lm_sim.bondgraph.forms import motor_law
from dd2lm_sim.bondgraph.model import DEFAULT_MODEL_FILE, ModelError, load_model, model_from_dict

RS, GEAR = 1.5, 0.5      # [Ω] series resistor; TF modulus: joint speed = 0.5 × motor speed


def _states(rng, n=20):
    return rng.uniform(-2, 2, (n, 2)), rng.uniform(-3, 3, (n, 2)), rng.uniform(-20, 20, (n, 2))


def test_dd2lm_file_gives_eq_6_36():
    law = motor_law(load_model())
    k2_1, k2_2, ra_1, ra_2 = sp.symbols("k2_1 k2_2 ra_1 ra_2")
    (t1, t2), (w1, w2) = law.torques, law.velocities
    assert sp.simplify(law.input[0] - (ra_1 / k2_1 * t1 + k2_1 * w1)) == 0
    assert sp.simplify(law.input[1] - (ra_2 / k2_2 * t2 + k2_2 * w2)) == 0
    assert [s.name for s in law.inputs] == ["v1", "v2"]


def test_backend_voltages_are_the_hand_formula_to_the_last_bit(params, rng):
    """Same float operations as eq 6.36 written by hand, (ra/k2)·τ + k2·θ̇: equal, not close."""
    arm = BondGraphArm(params)
    g = np.array(params.motor.ra) / np.array(params.motor.k2)
    k2 = np.array(params.motor.k2)
    for q, v, a in zip(*_states(rng)):
        tau = arm.inverse_torque_viscous(q, v, a)
        assert arm.inverse_voltage(q, v, a).tolist() == (g * tau + k2 * v).tolist()
        # and back: the file's forward motor law undoes it
        np.testing.assert_allclose(arm.motor_torque(v, arm.motor_voltage(v, tau)), tau, rtol=1e-12, atol=1e-15)


def geared_file(tmp_path):
    """The DD2lm with joint 1's motor behind a series resistor rs1 and a gear gr1."""
    doc = yaml.safe_load(DEFAULT_MODEL_FILE.read_text())
    doc["name"] = "dd2lm_geared"
    doc["parameters"].update(rs_1=RS, n_1=GEAR)
    doc["elements"].update(rs1={"type": "R", "resistance": "rs_1"}, gr1={"type": "TF", "modulus": "n_1"},
                           m1s={"type": "1"})
    bonds = [b for b in doc["bonds"] if b != ["gy1", "vtr1"]]
    bonds += [["i1", "rs1"], ["gy1", "m1s"], ["m1s", "gr1"], ["gr1", "vtr1"]]
    doc["bonds"] = bonds
    doc["joints"][0]["actuator"] = "gr1"          # the element that meets joint 1's junction
    path = tmp_path / "geared.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_another_motor_gets_its_own_law(tmp_path, params, rng):
    """Joint 1: τ_m = k2/(ra + rs)·(v − k2·ω_m), ω_m = w/n, τ = τ_m/n, so
    v = (ra + rs)·n/k2·τ + k2/n·w; joint 2 keeps eq 6.36. The forward model (derived
    separately, motors included) reaches the accelerations the voltages were asked for."""
    path = geared_file(tmp_path)
    law = motor_law(load_model(path))
    k2_1, ra_1, rs_1, n_1 = sp.symbols("k2_1 ra_1 rs_1 n_1")
    (t1, _), (w1, _) = law.torques, law.velocities
    assert sp.simplify(law.input[0] - ((ra_1 + rs_1) * n_1 / k2_1 * t1 + k2_1 / n_1 * w1)) == 0
    arm, plain = BondGraphArm(params, path), BondGraphArm(params)
    k2, ra = np.array(params.motor.k2), np.array(params.motor.ra)
    for q, v, a in zip(*_states(rng)):
        tau = arm.inverse_torque_viscous(q, v, a)
        np.testing.assert_allclose(tau, plain.inverse_torque_viscous(q, v, a), rtol=1e-12)  # same body
        u = arm.inverse_voltage(q, v, a)
        expected = [(ra[0] + RS) * GEAR / k2[0] * tau[0] + k2[0] / GEAR * v[0], ra[1] / k2[1] * tau[1] + k2[1] * v[1]]
        np.testing.assert_allclose(u, expected, rtol=1e-12)
        assert abs(u[0] - plain.inverse_voltage(q, v, a)[0]) > 1e-3    # not the DD2lm's law
        np.testing.assert_allclose(arm.forward_voltage(q, v, u), a, rtol=1e-9, atol=1e-9)


def test_an_actuator_that_stores_energy_is_refused():
    """With an armature inductance the voltage depends on dτ/dt: no algebraic motor law."""
    doc = yaml.safe_load(DEFAULT_MODEL_FILE.read_text())
    doc["parameters"]["la_1"] = 0.004
    doc["elements"]["la1"] = {"type": "I", "inertia": "la_1"}
    doc["bonds"].append(["i1", "la1"])
    with pytest.raises(ModelError, match=r"the actuators hold storage \(la1\).*no algebraic motor law"):
        motor_law(model_from_dict(doc, "inductance.yaml"))
