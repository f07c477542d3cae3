"""DAQ volts ↔ SI: exact round trips and clear errors."""
import numpy as np
import pytest

from dd2lm_hw.calibration import Calibration
from dd2lm_sim.daq import INPUT_CHANNELS


def test_round_trips(params, rng):
    cal = Calibration(params)
    for _ in range(20):
        q, v, u = rng.uniform(-6, 6, 2), rng.uniform(-20, 20, 2), rng.uniform(-24, 24, 2)
        ai = cal.to_inputs(q, v, u)
        js = cal.to_joint_state(ai)
        np.testing.assert_allclose(js.q, q, rtol=1e-15)
        np.testing.assert_allclose(js.v, v, rtol=1e-15)
        np.testing.assert_allclose(cal.motor_voltage(ai), u, rtol=1e-15)
        np.testing.assert_allclose(cal.dac_to_motor(cal.motor_to_dac(u)), u, rtol=1e-15)
    # the thesis's gains: 1 V on pot1 is 2.618 rad, 0.1337 V on tach1 is 1 rad/s, 10 V DAC = 24 V
    ai = np.zeros(6)
    ai[INPUT_CHANNELS.index("pot1")] = 1.0
    ai[INPUT_CHANNELS.index("tach2")] = 0.0286
    js = cal.to_joint_state(ai)
    assert js.q[0] == pytest.approx(2.618) and js.v[1] == pytest.approx(1.0)
    assert cal.dac_to_motor([10.0, -10.0]).tolist() == pytest.approx([24.0, -24.0])


def test_other_channel_orders(params):
    order = tuple(reversed(INPUT_CHANNELS))
    cal, ref = Calibration(params, order), Calibration(params)
    ai = ref.to_inputs([0.3, -0.2], [1.0, 2.0])
    np.testing.assert_allclose(cal.to_joint_state(ai[::-1]).q, [0.3, -0.2])
    with pytest.raises(ValueError, match="lack tach2"):
        Calibration(params, ("pot1", "tach1", "pot2", "vmon1", "vmon2"))
    with pytest.raises(ValueError, match="expected 6 input volts"):
        ref.to_joint_state([0.0, 1.0])
