"""Butterworth low-pass: per-sample recursion equals scipy's, −3 dB at the cut-off."""
import numpy as np
import pytest
from scipy import signal

from dd2lm_control.filters import ButterworthLowPass


def test_per_sample_matches_sosfilt_and_block_continues_the_state(rng):
    f = ButterworthLowPass(10.0, 1000.0)
    x = rng.standard_normal((500, 2))
    per_sample = np.array([f.step(row) for row in x])
    np.testing.assert_allclose(per_sample, signal.sosfilt(f.sos, x, axis=0), atol=1e-12)
    g = ButterworthLowPass(10.0, 1000.0)
    block = np.vstack([g.filter(x[:200]), g.filter(x[200:])])
    np.testing.assert_allclose(block, per_sample, atol=1e-12)


@pytest.mark.parametrize("cutoff", [10.0, 15.0])
def test_gain_is_minus_3_db_at_cutoff_and_unity_at_dc(cutoff):
    fs = 1000.0
    f = ButterworthLowPass(cutoff, fs, channels=1)
    t = np.arange(0, 4.0, 1 / fs)
    y = f.filter(np.sin(2 * np.pi * cutoff * t)[:, None])[:, 0]
    amplitude = np.abs(y[len(t) // 2:]).max()
    assert 20 * np.log10(amplitude) == pytest.approx(-3.01, abs=0.05)
    f.reset(2.5)
    np.testing.assert_allclose([f.step([2.5])[0] for _ in range(5)], 2.5, atol=1e-12)


def test_bad_settings_are_rejected():
    with pytest.raises(ValueError, match="Nyquist"):
        ButterworthLowPass(600.0, 1000.0)
    with pytest.raises(ValueError, match="fs = 0"):
        ButterworthLowPass(10.0, 0.0)
