"""The simulated DAQ at the voltage level: converters, noise, ripple, filter, seeds."""
import numpy as np
import pytest
from scipy import signal

from dd2lm_hw.calibration import Calibration
from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.daq import INPUT_CHANNELS, SimulatedDaq
from dd2lm_sim.plant import Plant
from dd2lm_sim.sensors import AntiAliasFilter, Converter


def test_resolutions_of_table_3_1(params):
    """A/D 0.0049/0.0012 V; angle 0.0128/0.0031 rad; tach 0.0366/0.0420 rad/s."""
    daq = SimulatedDaq(Plant(build_arm_model(params)), params, noise=False)
    lsb = dict(zip(INPUT_CHANNELS, daq.adc.lsb))
    assert lsb["pot1"] == pytest.approx(0.0049, abs=5e-5)
    assert lsb["pot2"] == pytest.approx(0.0012, abs=5e-5)
    s = params.sensors
    assert lsb["pot1"] == 20.0 / 4096 and lsb["pot2"] == 5.0 / 4096
    # the table derives motor 2's figures from its A/D step rounded to 0.0012 V
    assert lsb["pot1"] * s.pot_gain_1 == pytest.approx(0.0128, abs=5e-5)
    assert lsb["pot2"] * s.pot_gain_2 == pytest.approx(0.0031, abs=1.5e-4)
    assert lsb["tach1"] / s.tach_gain_1 == pytest.approx(0.0366, abs=1e-4)
    assert lsb["tach2"] / s.tach_gain_2 == pytest.approx(0.0420, abs=1e-3)
    assert daq.dac.lsb[0] == pytest.approx(20.0 / 4096)


def test_converter_steps_and_clipping():
    adc = Converter(2.5, 12)
    v = np.linspace(-3.0, 3.0, 100001)
    out = adc.quantise(v)
    levels = np.unique(out)
    assert len(levels) == 4096
    np.testing.assert_allclose(np.diff(levels), 5.0 / 4096, rtol=1e-12)
    assert out.min() == -2.5 and out.max() == pytest.approx(2.5 - 5.0 / 4096)
    inside = np.abs(v) < 2.4
    assert np.abs(out[inside] - v[inside]).max() <= 0.5 * 5.0 / 4096 + 1e-15
    assert adc.codes([-2.5, 0.0, 10.0]).tolist() == [0, 2048, 4095]


def test_channels_follow_the_state_and_calibrate_back(params):
    plant = Plant(build_arm_model(params), friction="none")
    plant.reset(q=(1.2, -0.7), v=(3.0, -8.0))
    daq = SimulatedDaq(plant, params, noise=False)
    cal = Calibration(params)
    daq.write_outputs(cal.motor_to_dac([6.0, -2.0]))
    daq.advance(1e-3)
    ai = daq.read_inputs()
    js = cal.to_joint_state(ai)
    res_q = np.array([0.0128, 0.0031]) / 2 + 1e-4
    res_v = np.array([0.0366, 0.0420]) / 2 + 1e-4
    assert np.all(np.abs(js.q - plant.q) <= res_q)
    assert np.all(np.abs(js.v - plant.v) <= res_v)
    lsb_motor = daq.adc.lsb[4:] / np.array(params.sensors.vmon_divider)
    assert np.all(np.abs(cal.motor_voltage(ai) - plant.applied_voltage) <= lsb_motor / 2 + 1e-12)
    # the DAC's 12 bits reach the amplifier: demand = gain × quantised volts
    np.testing.assert_allclose(daq.outputs * params.amplifier.gain,
                               np.round(np.array([6.0, -2.0]) / 2.4 / daq.dac.lsb) * daq.dac.lsb * 2.4)


def test_dac_saturates_and_rejects_bad_values(params):
    daq = SimulatedDaq(Plant(build_arm_model(params)), params)
    daq.write_outputs([50.0, -50.0])
    np.testing.assert_allclose(daq.outputs, [10.0 - 20.0 / 4096, -10.0])
    with pytest.raises(ValueError, match="two finite volts"):
        daq.write_outputs([np.nan, 0.0])
    with pytest.raises(ValueError, match="two finite volts"):
        daq.write_outputs([1.0])
    daq.close()
    with pytest.raises(RuntimeError, match="closed"):
        daq.read_inputs()


def test_white_noise_statistics(params):
    plant = Plant(build_arm_model(params), friction="stiction")
    daq = SimulatedDaq(plant, params, seed=3, quantise=False, ripple=False)
    x = np.array([daq.read_inputs() for _ in range(20000)])
    s = params.sensors
    expected = [s.pot_noise_1, s.tach_noise_1, s.pot_noise_2, s.tach_noise_2, 0.0, 0.0]
    np.testing.assert_allclose(x.std(axis=0)[:4], expected[:4], rtol=0.03)
    assert np.all(x.std(axis=0)[4:] == 0.0)
    np.testing.assert_allclose(x.mean(axis=0), 0.0, atol=3e-4)
    # the second tachometer is far noisier in rad/s (figures 4.10, 4.12)
    assert (s.tach_noise_2 / s.tach_gain_2) > 5 * (s.tach_noise_1 / s.tach_gain_1)


@pytest.mark.parametrize("joint, omega", [(0, 5.0), (1, -9.0)])
def test_commutation_ripple_frequency_and_amplitude(params, joint, omega):
    """Ripple at N·|ω|/2π Hz, r·K·|ω| peak-to-peak (appendix A)."""
    lock = ("f1_2", "f2_2") if joint == 0 else ("f1_1", "f2_1")
    params = params.replace(**{k: 50.0 for k in lock})  # the other link held by stiction
    friction = ["none", "none"]
    friction[1 - joint] = "stiction"
    plant = Plant(build_arm_model(params), friction=tuple(friction))
    v = [0.0, 0.0]
    v[joint] = omega
    plant.reset(v=v)
    daq = SimulatedDaq(plant, params, seed=0, noise=False, ripple=True, quantise=False)
    k2 = params.motor.k2
    fs, n = 1000.0, 4000
    tach, true = [], []
    for _ in range(n):
        tach.append(daq.read_inputs()[(1, 3)[joint]])
        true.append(plant.v[joint])
        plant.step(1 / fs, (k2[0] * plant.v[0], k2[1] * plant.v[1]))  # no current: coasting
    s = params.sensors
    gain, r, segs = s.tach_gain[joint], s.tach_ripple[joint], s.tach_segments[joint]
    ripple = np.array(tach) - gain * np.array(true)
    assert np.ptp(true) < 0.01 * abs(omega)
    assert np.ptp(ripple) == pytest.approx(r * gain * abs(omega), rel=0.01)
    f, pxx = signal.periodogram(ripple, fs=fs, window="hann")
    assert f[np.argmax(pxx)] == pytest.approx(segs * abs(omega) / (2 * np.pi), abs=fs / n)


def test_same_seed_same_output(params):
    def record(seed, aa):
        plant = Plant(build_arm_model(params), friction="stiction")
        daq = SimulatedDaq(plant, params, seed=seed, aa_filter=aa)
        out = []
        for k in range(200):
            out.append(daq.read_inputs())
            daq.write_outputs([3.0 * np.sin(k / 20), 1.0])
            daq.advance(1e-3)
        return np.array(out)
    for aa in (False, True):
        np.testing.assert_array_equal(record(7, aa), record(7, aa))
        assert not np.array_equal(record(7, aa), record(8, aa))


def test_noise_off_is_exact(params):
    plant = Plant(build_arm_model(params), friction="none")
    plant.reset(q=(0.5, 0.25), v=(1.0, 2.0))
    daq = SimulatedDaq(plant, params, noise=False, quantise=False)
    expected = Calibration(params).to_inputs(plant.q, plant.v, plant.applied_voltage)
    np.testing.assert_allclose(daq.read_inputs(), expected, rtol=1e-15)


def test_anti_aliasing_filter(params):
    """Appendix C: 8-pole elliptic at 12 Hz; unit d.c. gain, stop band ≥ aa_attenuation."""
    dt = 1e-3
    filt = AntiAliasFilter(params, dt, [0.0])
    d = params.daq
    assert filt.sos.shape == (d.aa_order // 2, 6)
    f, h = signal.sosfreqz(filt.sos, worN=[0.0, d.aa_cutoff, 30.0, 100.0], fs=1 / dt)
    gain_db = 20 * np.log10(np.abs(h))
    assert gain_db[0] == pytest.approx(0.0, abs=1e-9)
    assert gain_db[1] >= -d.aa_ripple - 1e-6
    assert np.all(gain_db[2:] <= -d.aa_attenuation + 0.5)
    # stateful per sample: feeding samples one at a time equals filtering the block
    x = np.sin(2 * np.pi * 3.0 * dt * np.arange(500))
    one = AntiAliasFilter(params, dt, [x[0]])
    y = np.array([one([v])[0] for v in x])
    zi = signal.sosfilt_zi(one.sos) * x[0]
    np.testing.assert_allclose(y, signal.sosfilt(one.sos, x, zi=zi)[0], atol=1e-12)
    with pytest.raises(ValueError, match="daq.aa_cutoff = 12.0 Hz must be below the Nyquist"):
        AntiAliasFilter(params, 1 / 20.0, [0.0])


def test_daq_filter_removes_ripple_and_needs_a_fixed_step(params):
    """Link 1 at 20 rad/s: ripple at 13·20/2π ≈ 41 Hz lies in the stop band."""
    params = params.replace(f1_2=50.0, f2_2=50.0)
    k2, dt, n = params.motor.k2_1, 1e-3, 2000

    def tach(aa):
        plant = Plant(build_arm_model(params), friction=("none", "stiction"))
        plant.reset(v=(20.0, 0.0))
        daq = SimulatedDaq(plant, params, noise=False, ripple=True, quantise=False,
                           aa_filter=aa)
        daq.write_outputs([k2 * 20.0 / params.amplifier.gain, 0.0])
        out, angle = [], []
        for _ in range(n):
            daq.advance(dt)
            out.append(daq.read_inputs()[1])
            angle.append(plant.q[0])
        return np.array(out), np.array(angle), daq

    def ripple_amplitude(x, angle):
        # lock-in on the commutation phase N·θ over the second half (transients gone)
        ph = params.sensors.tach_segments_1 * angle[n // 2:]
        y = x[n // 2:] - x[n // 2:].mean()
        return 2 * abs(np.mean(y * np.exp(-1j * ph)))

    raw, angle, _ = tach(False)
    filtered, angle_f, daq = tach(True)
    a_raw = ripple_amplitude(raw, angle)
    assert a_raw == pytest.approx(0.5 * params.sensors.tach_ripple_1 * params.sensors.tach_gain_1
                                  * 20.0, rel=0.01)
    assert ripple_amplitude(filtered, angle_f) < a_raw * 10 ** (-params.daq.aa_attenuation / 20)
    with pytest.raises(ValueError, match="use a fixed dt"):
        daq.advance(2e-3)


def test_anti_aliasing_lag_destabilises_the_measured_velocity_loop(params):
    """Appendix C: with the 12 Hz filters the table-5.1 PD loop on measured signals oscillates."""
    def residual_motion(aa):
        plant = Plant(build_arm_model(params), friction="stiction")
        daq, cal = SimulatedDaq(plant, params, seed=0, aa_filter=aa), Calibration(params)
        v = []
        for k in range(4000):
            js = cal.to_joint_state(daq.read_inputs())
            u = [100 * (1.0 - js.q[0]) - 30 * js.v[0], 132 * (-0.5 - js.q[1]) - 28 * js.v[1]]
            daq.write_outputs(cal.motor_to_dac(u))
            daq.advance(1e-3)
            if k >= 2500:
                v.append(plant.v.copy())
        return np.std(v, axis=0)
    plain, filtered = residual_motion(False), residual_motion(True)
    assert np.all(plain < 0.05) and np.all(filtered > 5 * plain)


def test_monitor_read_after_a_write_shows_what_the_amplifier_applies(params):
    """Link 1 turning at −50 rad/s: 24 V would drive (24 + 0.23·50)/3.4 = 10.4 A, above the
    10 A peak limit, so the amplifier applies e + ra·i_peak = −11.5 + 34 = 22.5 V."""
    plant = Plant(build_arm_model(params), friction="none")
    plant.reset(q=(0.0, 0.0), v=(-50.0, 0.0))
    daq = SimulatedDaq(plant, params, noise=False)
    cal = Calibration(params)
    before = cal.motor_voltage(daq.read_inputs())  # sampled with the inputs: nothing output yet
    daq.write_outputs(cal.motor_to_dac([24.0, 3.0]))
    applied = cal.monitor_to_motor(daq.read_monitor())
    lsb = daq.monitor_adc.lsb / np.array(params.sensors.vmon_divider)
    assert np.all(np.abs(before) <= lsb / 2)
    expected = np.array([-0.23 * 50 + 3.4 * 10.0, 3.0])
    np.testing.assert_allclose(plant.applied_voltage_for(daq.outputs * params.amplifier.gain), expected,
                               atol=0.01)  # (the DAC's 12 bits on the demand)
    assert np.all(np.abs(applied - expected) <= lsb / 2 + 0.01)
    assert applied[0] < 24.0 - 1.0  # not the demand
    # the read draws no noise: the next conversion of the inputs is the same with and without it
    quiet = SimulatedDaq(Plant(build_arm_model(params)), params, seed=3)
    loud = SimulatedDaq(Plant(build_arm_model(params)), params, seed=3)
    loud.read_monitor()
    np.testing.assert_array_equal(quiet.read_inputs(), loud.read_inputs())


def test_plain_float_quantisation_is_the_array_quantisation_bit_for_bit():
    """The DAQ's per-sample path (Converter.quantise_floats) gives numpy's quantise exactly,
    inside the range, on the steps' edges and clipped beyond it."""
    conv = Converter([10.0, 10.0, 2.5, 2.5, 10.0, 2.5], 12)
    rng = np.random.default_rng(0)
    rows = [rng.uniform(-12.0, 12.0, 6) for _ in range(2000)]
    rows += [conv.lsb * k - conv.full_scale for k in (0, 1, 2047, 2048, 4095, 4096)]
    rows += [np.full(6, -0.0), -conv.full_scale - 1e-12, conv.full_scale - 1e-12]
    for volts in rows:
        want = conv.quantise(volts)
        got = np.array(conv.quantise_floats(np.asarray(volts, float).tolist()))
        assert np.array_equal(got, want), (volts, got, want)


def test_noise_is_the_seed_s_normals_one_sample_after_another(params):
    """The noise volts drawn a block at a time are the generator's normals in sample order
    (after the ripple phases): the same numbers as one draw per sample, past a block's end."""
    plant = Plant(build_arm_model(params))
    daq = SimulatedDaq(plant, params, seed=11, quantise=False, ripple=False)
    quiet = SimulatedDaq(plant, params, seed=11, quantise=False, ripple=False, noise=False)
    rng = np.random.default_rng(11)
    rng.uniform(0.0, 2.0 * np.pi, 2)                     # the tachometers' ripple phases
    s = params.sensors
    sigma = np.array([s.pot_noise_1, s.tach_noise_1, s.pot_noise_2, s.tach_noise_2, 0.0, 0.0])
    for k in range(600):                                 # more than two blocks of samples
        noise = daq.read_inputs() - quiet.read_inputs()
        np.testing.assert_allclose(noise, sigma * rng.standard_normal(6), rtol=1e-12, atol=1e-15)
