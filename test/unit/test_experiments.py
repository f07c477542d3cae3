"""The thesis's findings as closed-loop checks, and `dd2lm simulate` end to end."""
import json

import numpy as np
import pytest

from dd2lm.cli.main import main
from dd2lm_control import interface
from dd2lm_control.bag import read_topics
from dd2lm_control.experiments import SCENARIOS, ScenarioOptions, metrics, run_scenario

OPTS = ScenarioOptions()


def _error_after_steps(result, settle: float) -> np.ndarray:
    """Largest |θd − θ| per joint [rad] over the samples more than ``settle`` [s] after the
    latest set-point step (a jump of the reference of more than 0.1 rad in one sample)."""
    t = result.t
    steps = np.flatnonzero(np.any(np.abs(np.diff(result.q_ref, axis=0)) > 0.1, axis=1)) + 1
    since = t - np.concatenate([[-np.inf], t[steps]])[np.searchsorted(steps, np.arange(len(t)), side="right")]
    return np.abs(result.q_ref - result.q)[since > settle].max(axis=0)


def _reversals_per_second(result, joint):
    u = result.u_cmd[:, joint]
    big = np.abs(u) > 0.5 * result.v_max        # sign flips between large voltages: chatter
    s = np.sign(u[big])
    return np.count_nonzero(s[1:] != s[:-1]) / result.t[-1]


@pytest.mark.parametrize("observed,measured", [("test1-smooth-observed", "test2-smooth-measured"),
                                               ("test3-square-observed", "test4-square-measured")])
def test_pd_at_table_5_1_gains_needs_observed_velocities(model, observed, measured):
    """Chapter 5: with observed velocities the loop is smooth and mostly unsaturated;
    with measured ones the voltages swing between the amplifier limits."""
    (_, [obs]), (_, [meas]) = run_scenario(observed, model, OPTS), run_scenario(measured, model, OPTS)
    m_obs, m_meas = metrics(obs), metrics(meas)
    # tracks and settles: the arm comes to rest near the last set point (off by the
    # stiction-biased velocity estimate the thesis explains, fig 5.27)
    smooth_profile = observed.startswith("test1")
    if smooth_profile:      # ±1 rad sweeps; measured max error 0.37/0.30 rad: bound 1.35× that
        assert max(m_obs["max_position_error_rad"]) < 0.5
    else:                   # a 1 rad set-point step is a 1 rad error at once: judge the settling,
        late = _error_after_steps(obs, 1.0)       # measured 0.027/0.092 rad 1 s on: bound 2× that
        assert late[0] < 0.055 and late[1] < 0.19, late
    assert np.abs(obs.q_ref[-1] - obs.q[-1]).max() < 0.2
    assert np.abs(obs.v[-200:]).max() < 0.05
    assert max(m_obs["saturated_fraction"]) < (0.005 if smooth_profile else 0.15)
    assert m_meas["saturated_fraction"][1] > m_obs["saturated_fraction"][1] + 0.05
    assert _reversals_per_second(meas, 1) > 20
    assert _reversals_per_second(obs, 1) < 2
    assert m_meas["rms_voltage_V"][1] > 1.5 * m_obs["rms_voltage_V"][1]


def test_computed_torque_beats_independent_joint_on_the_demanding_profile(model):
    """§6.4.3: with sensor noise, computed torque's RMS error is ≥ 3× smaller than PD's."""
    report, results = run_scenario("compare-demanding", model, OPTS)
    by = {r["config"]["controller"]["controller"]: r["metrics"] for r in report["runs"]}
    ct, ij, ff = by["computed_torque"], by["independent_joint"], by["pd_velocity_ff"]
    assert all(n > 0.4 for n in results[0].spec.arm.noise.v[1:])   # the second velocity is noisy
    for j in (0, 1):
        assert ct["rms_position_error_rad"][j] * 3 < ij["rms_position_error_rad"][j]
        assert ct["rms_position_error_rad"][j] * 3 < ff["rms_position_error_rad"][j]


def test_computed_torque_without_feedback_keeps_its_initial_error(model):
    """Figure 6.5: zero gains, so the (1, −1) rad error is carried around the trajectory."""
    _, [r] = run_scenario("ct-no-feedback", model, OPTS)
    e = r.q_ref - r.q
    np.testing.assert_allclose(e[-1], [1.0, -1.0], atol=0.02)
    assert np.abs(r.q - r.q[0]).max() > 0.9         # while the arm does move with the trajectory


def test_simulate_cli_writes_bag_plots_and_metrics(tmp_path, capsys):
    code = main(["simulate", "--scenario", "ct-feedback", "--duration", "1.0",
                 "--rate", "500", "--out", str(tmp_path), "--json"])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    run_dir = tmp_path / "ct-feedback" / "kp-25-kv-10"
    for name in ("positions.png", "velocities.png", "voltages.png"):
        assert (run_dir / name).stat().st_size > 10_000
    saved = json.loads((tmp_path / "ct-feedback" / "metrics.json").read_text())
    assert saved["runs"][0]["metrics"] == report["runs"][0]["metrics"]
    topics = read_topics(run_dir / "bag", [interface.JOINT_STATES, interface.REFERENCE, interface.VOLTAGE_COMMAND, interface.APPLIED_VOLTAGE])
    assert len(topics[interface.JOINT_STATES].t) == 501
    np.testing.assert_allclose(topics[interface.JOINT_STATES].values["position"][0], [-1.0, 1.0])
    rms = np.sqrt(np.mean(topics[interface.APPLIED_VOLTAGE].values["data"] ** 2, axis=0))
    np.testing.assert_allclose(rms, report["runs"][0]["metrics"]["rms_voltage_V"], rtol=1e-9)


def test_simulate_list_and_errors(capsys):
    assert main(["simulate", "--list"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split()[0] for line in lines] == list(SCENARIOS)
    assert main(["simulate", "--scenario", "nope"]) == 2
    assert "unknown scenario 'nope'" in capsys.readouterr().err
    assert main(["simulate", "--scenario", "ct-feedback", "--rate", "-5"]) == 2
    assert "rate = -5.0" in capsys.readouterr().err


def test_observer_gains_cli(capsys):
    code = main(["observer-gains", "--poles", "-10,-10,-10,-10", "--outputs", "th1,th2,w1",
                 "--form", "appendix-b", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert np.array(out["T"]).shape == (4, 3)
    np.testing.assert_allclose(out["achieved_poles"], [-10.0] * 4, rtol=1e-4)
    assert main(["observer-gains", "--outputs", "w1,w2", "--form", "appendix-b"]) == 2
    assert "observable" in capsys.readouterr().err


def test_chapter5_finding_holds_on_the_simulated_hardware_at_34hz(model):
    """Tests 1-2 as run on the arm: DAQ with quantised pots and tachometers, 34 Hz, Euler observer."""
    opts = ScenarioOptions(arm="daq", rate=34.0)
    (_, [obs]), (_, [meas]) = (run_scenario("test1-smooth-observed", model, opts),
                               run_scenario("test2-smooth-measured", model, opts))
    m_obs, m_meas = metrics(obs), metrics(meas)
    assert obs.spec.arm.kind == "daq" and obs.spec.rate == 34.0
    assert max(m_obs["max_position_error_rad"]) < 0.5
    assert max(m_obs["saturated_fraction"]) == 0.0
    assert m_meas["saturated_fraction"][1] > 0.03
    assert m_meas["rms_voltage_V"][1] > 3 * m_obs["rms_voltage_V"][1]


def test_tachometer_filter_quiets_the_measured_loop(model):
    """The 10 Hz Butterworth (§3.3) takes the chatter out of PD on measured velocities."""
    report, [r] = run_scenario("test2-filtered", model, ScenarioOptions(duration=4.0))
    m = report["runs"][0]["metrics"]
    raw = r.spec.arm.noise.v[1]
    assert m["rms_measured_velocity_noise_rad_s"][1] < raw / 3   # what the controller saw
    assert max(m["saturated_fraction"]) < 0.01
    assert _reversals_per_second(r, 1) < 2


def test_differentiated_velocity_is_the_backward_difference_of_measured_position(model):
    from dd2lm_control.controllers import make_controller
    from dd2lm_control.experiments import RunSpec, run
    from dd2lm_control.experiments.arms import ArmSpec, MeasurementNoise
    from dd2lm_control.trajectories import make_profile

    spec = RunSpec("diff", make_profile("smooth"), make_controller("pd_velocity_ff", model),
                   arm=ArmSpec(noise=MeasurementNoise()), rate=100.0, duration=3.0,
                   differentiate=(False, True))
    r = run(spec, model)
    np.testing.assert_allclose(r.v_meas[1:, 1], np.diff(r.q_meas[:, 1]) * 100.0, rtol=1e-12, atol=1e-9)
    assert np.abs(r.v_meas[:, 0] - r.v[:, 0]).std() < 0.1     # joint 1 still reads its tachometer


def test_overrides_perturb_the_arm_only(model):
    """RunSpec.overrides: the arm runs on a model of the perturbed parameters, while the
    controller and the observer keep the nominal model. Computed torque on the exact model
    tracks to ~1e-4 rad; with the second link twice as heavy in the arm it cannot."""
    from dd2lm_control.controllers import make_controller
    from dd2lm_control.experiments import RunSpec, run
    from dd2lm_control.trajectories import make_profile

    def spec(overrides):
        return RunSpec("ct", make_profile("smooth"), make_controller("computed_torque", model),
                       feedback="true", duration=2.0, overrides=overrides,
                       observer={"poles": (-10.0,) * 4, "integrator": "rk4"})
    exact, heavy = run(spec(None), model), run(spec({"m2": 2 * model.params.arm.m2}), model)
    assert np.abs(exact.q_ref - exact.q).max() < 1e-3
    assert np.abs(heavy.q_ref - heavy.q).max() > 10 * np.abs(exact.q_ref - exact.q).max()
    assert heavy.spec.controller.model is model
    # the observer's model is the nominal one: it estimates the exact run well, the heavy one not
    est_err = [np.abs(r.v_obs - r.v).max() for r in (exact, heavy)]
    assert est_err[1] > 3 * est_err[0]
