"""The plant for n joints: the 3-link arm's physics (energy balance, stiction, Pinocchio's
accelerations) and the n-joint equations against the DD2lm's two-joint code."""
import numpy as np
import pytest

from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.params import ParamError, load_params
from dd2lm_sim.paths import config_dir
from dd2lm_sim.plant import Plant

MODEL = config_dir() / "models" / "three_link.yaml"


@pytest.fixture(scope="module")
def three():
    params = load_params(config_dir() / "three_link.yaml")
    return build_arm_model(params, model_file=MODEL)


def _drive(k):
    return (6.0 * np.sin(0.01 * k), 3.0 * np.cos(0.013 * k), 1.5 * np.sin(0.02 * k)) if k < 300 else (0.0,) * 3


def test_three_link_model_has_the_file_joints(three):
    assert three.n_joints == 3 and three.joint_names == ("joint1", "joint2", "joint3")
    plant = Plant(three)
    assert plant.q.shape == (3,) and plant.stuck == (False, False, False)
    with pytest.raises(ValueError, match=r"demand must be three numbers \(joint1, joint2, joint3\)"):
        plant.step(1e-3, (1.0, 2.0))


def test_parameters_must_fit_the_model(three):
    with pytest.raises(ParamError, match=r"has 3 joints \(joint1, joint2, joint3\) but the parameters have 2"):
        build_arm_model(load_params(), model_file=MODEL)
    with pytest.raises(ParamError, match=r"model parameter 'k2_3' = 0.02 N\*m/A but the parameters' motor.k2 of "
                                         r"joint 3 \(joint3\) = 0.03 N\*m/A"):
        build_arm_model(three.params.replace(k2_3=0.03), model_file=MODEL)


@pytest.mark.parametrize("friction", ["viscous", "stiction"])
def test_energy_balance_of_the_three_link_arm(three, friction):
    """∫u·i − ∫ra·i² − ∫τf·ω = ΔE_kinetic over 0.8 s of driven and coasting motion (RK4's
    error only), with stick/slip events located inside the steps."""
    plant = Plant(three, friction=friction, track_energy=True)
    stuck_seen = set()
    for k in range(400):
        plant.step(2e-3, _drive(k))
        stuck_seen.update(j for j, s in enumerate(plant.stuck) if s)
    e = plant.energy
    assert e["input"] > 1.0 and e["friction"] > 0.01 and e["stored"] > 0.01
    assert e["input"] - e["resistive"] - e["friction"] - e["stored"] == pytest.approx(0.0, abs=1e-9 * e["input"])
    if friction == "stiction":
        assert stuck_seen, "the light joint 3 sticks at some point"


def test_stiction_holds_a_joint_inside_its_band_and_releases_it_outside(three):
    p = three.params
    per_volt = p.motor.k2[2] / p.motor.ra[2]      # motor 3's stall torque per volt [N·m/V]
    for fraction, moves in ((0.8, False), (1.2, True)):
        plant = Plant(three, friction="stiction")
        u3 = fraction * p.friction.f1[2] / per_volt
        for _ in range(100):
            plant.step(1e-3, (0.0, 0.0, u3))
        if moves:
            assert not plant.stuck[2] and plant.q[2] > 1e-4 and plant.v[2] > 0.0
        else:
            assert plant.stuck == (True, True, True) and plant.q[2] == 0.0
            assert plant.holding_torque[2] == pytest.approx(fraction * p.friction.f1[2], rel=1e-12)
            # motor 3 and joint 3's friction act between links 2 and 3: nothing reaches joints 1, 2
            assert plant.holding_torque[0] == plant.holding_torque[1] == 0.0


def test_three_link_accelerations_equal_pinocchio_from_the_urdf_with_motors(three):
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromXML((config_dir() / "models" / "three_link.urdf").read_text())
    data = model.createData()
    p = three.params
    k2, ra, b = (np.array(x) for x in (p.motor.k2, p.motor.ra, p.friction.b))
    plant = Plant(three, friction="viscous", amplifier=False)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, v, u = rng.uniform(-3, 3, 3), rng.uniform(-4, 4, 3), rng.uniform(-20, 20, 3)
        plant.reset(q, v)
        tau = k2 / ra * (u - k2 * v) - b * v
        expected = pin.aba(model, data, q, v, tau)
        np.testing.assert_allclose(plant.acceleration_for(u), expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


@pytest.mark.parametrize("friction, inductance", [("stiction", False), ("viscous", True)])
def test_n_joint_equations_equal_the_two_joint_code_on_the_dd2lm(params, friction, inductance):
    p = params.replace(inductance=inductance)
    model = build_arm_model(p)
    fast, generic = (Plant(model, friction=friction, track_energy=True, generic=g) for g in (False, True))
    held = False
    steps = 150 if inductance else 1500      # inductance: 16 substeps per 1 ms step
    for k in range(steps):
        u = (8.0 * np.sin(0.004 * k), 4.0 * np.cos(0.007 * k)) if k < 1000 else (0.0, 0.0)
        fast.step(1e-3, u)
        generic.step(1e-3, u)
        assert fast.stuck == generic.stuck
        held |= any(fast.stuck)
    np.testing.assert_allclose(generic.state, fast.state, rtol=0, atol=1e-12)
    assert held == (friction == "stiction"), "the stiction run sticks and slips"


def test_joint_names_come_from_the_model_file():
    from dd2lm_sim.bondgraph.numeric import joint_names

    text = b"joints:\n- {name: shoulder, angle: th1, velocity: v1}\n- {angle: th2, velocity: v2}\n"
    assert joint_names(text) == ("shoulder", "joint2")
    assert joint_names((config_dir() / "models" / "dd2lm.yaml").read_bytes()) == ("joint1", "joint2")
