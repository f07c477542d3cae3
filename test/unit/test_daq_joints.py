"""The simulated DAQ, calibration and command guard for the 3-link arm: one channel set per
joint, each with its own parameters."""
import numpy as np
import pytest

from dd2lm_hw.backends import SimOptions, open_sim
from dd2lm_hw.calibration import check_daq, input_ranges
from dd2lm_hw.failsafe import CommandGuard
from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.daq import INPUT_CHANNELS, SimulatedDaq, input_channels
from dd2lm_sim.params import load_params
from dd2lm_sim.paths import config_dir
from dd2lm_sim.plant import Plant


@pytest.fixture(scope="module")
def three():
    return build_arm_model(load_params(config_dir() / "three_link.yaml"),
                           model_file=config_dir() / "models" / "three_link.yaml")


def test_channels_per_joint():
    assert input_channels(2) == INPUT_CHANNELS == ("pot1", "tach1", "pot2", "tach2", "vmon1", "vmon2")
    assert input_channels(3)[4:] == ("pot3", "tach3", "vmon1", "vmon2", "vmon3")


def test_three_link_daq_reads_each_joint_through_its_own_calibration(three):
    p = three.params
    plant = Plant(three, friction="viscous")
    plant.reset((0.3, -0.5, 1.1), (0.4, -1.0, 2.0))
    daq = SimulatedDaq(plant, p, noise=False, quantise=False)
    cal = check_daq(p, daq)
    assert daq.output_channels == ("ao1", "ao2", "ao3") and len(daq.read_inputs()) == 9
    js = cal.to_joint_state(daq.read_inputs())
    np.testing.assert_allclose(js.q, plant.q, rtol=1e-14)
    np.testing.assert_allclose(js.v, plant.v, rtol=1e-14)
    assert input_ranges(p) == (10.0, 10.0, 2.5, 2.5, 2.5, 2.5, 10.0, 2.5, 2.5)
    # 12 bits over ±2.5 V: joint 3's pot resolves 2.618 rad/V · 5 V / 4096
    quantised = SimulatedDaq(plant, p, noise=False)
    step = 2.618 * 5.0 / 4096
    assert abs(cal.to_joint_state(quantised.read_inputs()).q[2] - 1.1) <= step / 2 + 1e-12
    daq.write_outputs(cal.motor_to_dac((2.0, -1.0, 0.5)))
    daq.advance(1e-3)
    np.testing.assert_allclose(cal.motor_voltage(daq.read_inputs()), (2.0, -1.0, 0.5), rtol=1e-12)
    with pytest.raises(ValueError, match=r"needs 3 finite volts for \('ao1', 'ao2', 'ao3'\)"):
        daq.write_outputs((1.0, 2.0))


def test_the_simulated_backend_is_sized_from_the_model(three):
    daq = open_sim(three, SimOptions(noise=False, friction="stiction"))
    assert daq.plant.n_joints == 3 and len(daq.read_inputs()) == 9
    with pytest.raises(ValueError, match="the parameters have 2 values per joint, the arm 3 joints"):
        SimulatedDaq(daq.plant, load_params())


def test_command_guard_with_three_joints_and_per_joint_limits():
    guard = CommandGuard(0.01, v_max=(24.0, 24.0, 6.0), n_joints=3)
    assert not guard.submit((1.0, 2.0), now=0.0)
    assert guard.stats.last_rejection == "wrong length 2 (expected 3 volts)"
    assert guard.submit((30.0, -3.0, -9.0), now=0.0)
    d = guard.decide(0.001)
    assert d.mode == "command" and d.saturated and d.volts.tolist() == [24.0, -3.0, -6.0]
    assert guard.decide(1.0).volts.tolist() == [0.0, 0.0, 0.0]
