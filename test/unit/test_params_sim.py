"""The simulator's parameters: thesis values and range checks."""
import pytest

from dd2lm_sim.params import ParamError, load_params


def test_sensor_and_daq_defaults(params):
    s, d = params.sensors, params.daq
    assert s.tach_ripple == (0.02, 0.05) and s.tach_segments == (13, 7)
    assert s.vmon_divider == (0.4, 0.1)
    # the monitor dividers keep ±24 V inside each board's range (table 3.1)
    assert 24.0 * s.vmon_divider_1 < d.adc_range_1 and 24.0 * s.vmon_divider_2 < d.adc_range_2
    assert (d.aa_filter, d.aa_order, d.aa_cutoff) == (False, 8, 12.0)


@pytest.mark.parametrize("override, expected", [
    ("sensors.tach_segments_1=0", r"'sensors.tach_segments_1' = 0 is invalid \(out of range\): must be an integer in \[1, 1000\]"),
    ("sensors.tach_noise_2=-0.1", r"'sensors.tach_noise_2' = -0.1 is invalid \(out of range\): must be a number in \[0, 10\] V"),
    ("sensors.vmon_divider_1=0", r"'sensors.vmon_divider_1' = 0 is invalid \(out of range\): must be a number in \(0, 1\]"),
    ("daq.aa_cutoff=-12", r"'daq.aa_cutoff' = -12 is invalid \(out of range\): must be a number in \(0, 100000\] Hz"),
    ("daq.aa_order=8.5", r"'daq.aa_order' = 8.5 is invalid \(not an integer\)"),
    ("daq.aa_filter=1", r"'daq.aa_filter' = 1 is invalid \(wrong type\)"),
])
def test_rejections(override, expected):
    with pytest.raises(ParamError, match=expected):
        load_params(overrides=[override])
