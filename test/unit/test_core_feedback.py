"""The controller's feedback velocity (dd2lm_control.cores.feedback)."""
import numpy as np
import pytest

from dd2lm_control.cores.feedback import VELOCITY_SOURCES, FeedbackVelocity
from dd2lm_control.filters import ButterworthLowPass
from dd2lm_sim.signals import JointState

T = 1_000_000  # [ns]


def sample(q, v):
    return JointState(np.array(q, float), np.array(v, float))


def test_each_source_picks_its_velocity():
    state, observed = sample([0.1, 0.2], [1.0, 2.0]), sample([9.0, 9.0], [3.0, 4.0])
    assert np.array_equal(FeedbackVelocity("measured")(0, state, None), [1.0, 2.0])
    assert np.array_equal(FeedbackVelocity("observed")(0, state, observed), [3.0, 4.0])
    d = FeedbackVelocity("differentiated")
    assert np.array_equal(d(0, state, None), [0.0, 0.0])  # no earlier angle yet
    assert d(2 * T, sample([0.104, 0.19], [0, 0]), None) == pytest.approx([2.0, -5.0])
    assert set(VELOCITY_SOURCES) == {"observed", "measured", "differentiated"}
    with pytest.raises(ValueError, match="velocity source 'tach' is not one of observed, measured"):
        FeedbackVelocity("tach")


def test_the_filter_is_a_butterworth_low_pass_at_the_sample_rate():
    f = FeedbackVelocity("measured", filter_hz=10.0, rate_hz=500.0)
    reference = ButterworthLowPass(10.0, 500.0)
    for k in range(50):
        v = [np.sin(0.3 * k), 1.0]
        assert np.array_equal(f(k * T, sample([0, 0], v), None), reference.step(np.array(v)))
