"""Monte-Carlo robustness (issue 18 §3): array code, the batch plant, observer, controllers and
loop against their scalar counterparts, and ``dd2lm robustness --samples``."""
import json
from dataclasses import replace

import numpy as np
import pytest

from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.params import load_params

P = load_params()


def _arms(n, seed):
    rng = np.random.default_rng(seed)
    over = [dict(mm=P.arm.mm * rng.uniform(0.7, 1.3), m2=P.arm.m2 * rng.uniform(0.7, 1.3),
                 k2_2=P.motor.k2_2 * rng.uniform(0.9, 1.1), f1_1=P.friction.f1[0] * rng.uniform(0.5, 2.0),
                 f2_2=P.friction.f2[1] * rng.uniform(0.5, 2.0)) for _ in range(n)]
    return over, [P.replace(**o) for o in over]


@pytest.mark.parametrize("form, fn, args", [("rigid_inverse", "mass_bias", ("x",)),
                                            ("inverse", "y", ("x", "u")),
                                            ("observer", "xdot", ("x", "u"))])
def test_array_code_evaluates_each_arm_as_the_scalar_code(form, fn, args):
    from dd2lm_sim.bondgraph.numeric import generated_form_module, load_array_functions, load_form

    _, params = _arms(5, 1)
    module = generated_form_module(form, arrays=True)
    assert module.ARRAYS is True
    arrays = getattr(load_array_functions(form, params), fn)
    rng = np.random.default_rng(2)
    inputs = [rng.normal(size=(len(module.VECTORS[a]), 5)) for a in args]
    got = np.array(np.broadcast_arrays(*arrays(*inputs)))
    for i, p in enumerate(params):
        scalar = getattr(load_form(form, p).fns, fn)
        want = np.array(scalar(*[v[:, i].tolist() for v in inputs]))
        np.testing.assert_allclose(got[:, i], want, rtol=1e-13, atol=1e-13)


def test_batch_plant_steps_each_arm_as_the_scalar_plant_through_stick_and_slip():
    from dd2lm_sim.plant import Plant
    from dd2lm_sim.plant_batch import BatchPlant

    _, params = _arms(4, 3)
    batch = BatchPlant(params, "stiction")
    plants = [Plant(build_arm_model(p), "stiction") for p in params]
    rng = np.random.default_rng(4)
    phase = rng.uniform(0.0, 6.0, (4, 2))
    volts = [3.0 * np.sin(2 * np.pi * np.array([1.0, 1.7]) * k * 1e-3 + phase) + rng.normal(size=(4, 2)) * 0.3
             for k in range(1500)]
    worst, stuck_samples, releases, _ = step_alongside(batch, plants, volts)
    assert stuck_samples > 100 and releases > 5      # the test goes through stick and slip
    assert worst <= 1e-9


def step_alongside(batch, plants, volts):
    """Step the batch plant and each arm's scalar plant with the (arms, joints) ``volts`` of each
    1-ms sample, the stuck joints equal at every sample; returns the largest state difference
    and the counts of stuck joint-samples, releases and samples with joints at rest together."""
    worst, stuck_samples, releases, together = 0.0, 0, 0, 0
    before = np.zeros(np.shape(volts[0]), bool)
    for u in volts:
        batch.step(1e-3, u)
        for i, plant in enumerate(plants):
            plant.step(1e-3, u[i])
        stuck = np.array([p.stuck for p in plants])
        np.testing.assert_array_equal(batch.stuck, stuck)
        worst = max(worst, np.max(np.abs(np.array([p.state for p in plants]).T - batch._x)))
        stuck_samples += stuck.sum()
        releases += (before & ~stuck).sum()
        together += (stuck.sum(axis=1) >= 2).sum()
        before = stuck
    np.testing.assert_allclose(batch.applied_voltage, [p.applied_voltage for p in plants], atol=1e-9)
    return worst, stuck_samples, releases, together


@pytest.mark.parametrize("amplifiers", [None, {"i_cont": [2.0, 1.5], "t_peak": [0.5, 0.4]}])
def test_batch_plant_follows_the_scalar_amplifier_limits_per_arm(amplifiers):
    """Large demands: each arm's current reserve runs empty (limit 10 A -> 2 A) at its own time,
    as the scalar plant's does; with one amplifier value per joint both take the n-joint
    equations (``make_equations_n``)."""
    from dd2lm_sim.plant import Plant
    from dd2lm_sim.plant_batch import BatchPlant

    _, params = _arms(3, 6)
    params = [p.replace(**amplifiers) for p in params] if amplifiers else params
    batch = BatchPlant(params, ("stiction", "viscous"))
    plants = [Plant(build_arm_model(p), ("stiction", "viscous")) for p in params]
    worst, limited = 0.0, np.zeros((3, 2), bool)
    for k in range(1200):
        u = np.array([[22.0, -20.0], [-24.0, 18.0], [15.0, 23.0]]) * (1.0 if (k // 300) % 2 == 0 else -1.0)
        batch.step(1e-3, u)
        for i, plant in enumerate(plants):
            plant.step(1e-3, u[i])
        want = np.array([p.current_limit for p in plants])
        np.testing.assert_array_equal(batch.current_limit, want)
        limited |= want < P.amplifier.i_peak
        worst = max(worst, np.max(np.abs(np.array([p.state for p in plants]).T - batch._x)))
    assert 2 <= limited.sum() < 6        # some reserves ran empty, not all: per arm
    assert worst <= 1e-9


@pytest.mark.parametrize("scenario", ["ct-observed-stiction", "ct-noise-w2", "ct-compensated"])
def test_batch_run_equals_the_scalar_runs(scenario):
    """A handful of samples: the vectorised plant, observer and controller give each arm's
    scalar run (its parameters, its noise seed) to 1e-9."""
    from dd2lm_control.experiments import ScenarioOptions, build_runs
    from dd2lm_control.experiments.batch_loop import run_batch

    model = build_arm_model(P)
    spec = build_runs(scenario, model, ScenarioOptions(rate=1000.0, duration=0.8))[0]
    over, params = _arms(3, 5)
    seeds = [7, 8, 9]
    got = run_batch(spec, model, params, seeds, record=True)
    assert_each_arm_is_its_scalar_run(got, spec, model, over, seeds)


def assert_each_arm_is_its_scalar_run(got, spec, model, overrides, seeds):
    """Arm i of the batch result ``got`` (recorded) is the scalar run of ``spec`` with
    ``overrides[i]`` and noise seed ``seeds[i]`` to 1e-9: angles, estimates, RMS error."""
    from dd2lm_control.experiments import run

    for i, seed in enumerate(seeds):
        want = run(replace(spec, overrides=overrides[i], seed=seed), model)
        np.testing.assert_allclose(got.q[i], want.q, atol=1e-9, rtol=0)
        if want.q_obs is not None:
            np.testing.assert_allclose(got.q_obs[i], want.q_obs, atol=1e-9, rtol=0)
        rms = np.sqrt(np.mean((want.q_ref - want.q) ** 2, axis=0))
        np.testing.assert_allclose(got.rms_error[i], rms, rtol=1e-9)
    assert not np.allclose(got.q[0], got.q[1], atol=1e-4)     # the arms differ


@pytest.mark.parametrize("law, gains", [("computed_torque", {"ki": 40.0, "i_max": 2.0, "coulomb": True}),
                                        ("feedforward", {"ki": 8.0, "i_max": 0.5, "coulomb": True})])
def test_batch_integral_action_equals_the_scalar_laws(law, gains):
    """The model-based laws' integral action (anti-windup clamp, conditional integration) for
    N arms gives each arm's scalar run to 1e-9, and it acts: the runs differ from ki = 0. From
    ct-feedback's (1, -1) rad error the outputs saturate and the integrals reach their clamp."""
    from dd2lm_control.controllers import make_controller
    from dd2lm_control.experiments import ScenarioOptions, build_runs
    from dd2lm_control.experiments.batch_loop import run_batch

    model = build_arm_model(P)
    spec = build_runs("ct-feedback", model, ScenarioOptions(rate=1000.0, duration=0.8))[0]
    spec = replace(spec, controller=make_controller(law, model, **gains),
                   arm=replace(spec.arm, friction="stiction"))
    over, params = _arms(3, 5)
    seeds = [7, 8, 9]
    got = run_batch(spec, model, params, seeds, record=True)
    assert_each_arm_is_its_scalar_run(got, spec, model, over, seeds)
    without = replace(spec, controller=make_controller(law, model, **dict(gains, ki=0.0)))
    assert np.abs(run_batch(without, model, params, seeds, record=True).q - got.q).max() > 1e-4


def test_batch_loop_refuses_what_it_does_not_run():
    from dd2lm_control.experiments import ScenarioOptions, build_runs
    from dd2lm_control.experiments.batch_loop import check_batchable

    model = build_arm_model(P)
    spec = build_runs("ct-observed-stiction", model, ScenarioOptions(rate=1000.0))[0]
    with pytest.raises(ValueError, match="arm.kind = 'daq'"):
        check_batchable(replace(spec, arm=replace(spec.arm, kind="daq")))
    with pytest.raises(ValueError, match="observer_voltage = 'sampled'"):
        check_batchable(replace(spec, observer_voltage="sampled"))


def test_draws_lie_within_their_spread_around_nominal():
    from dd2lm_control.montecarlo import draw, parse_spreads

    model = build_arm_model(P)
    spreads = parse_spreads(["mm=0.2", "f1_2=0.5"], model)
    drawn = draw(model, spreads, 400, seed=3)
    mm = np.array([d["mm"] for d in drawn]) / P.arm.mm
    f = np.array([d["f1_2"] for d in drawn]) / P.friction.f1[1]
    assert 0.8 <= mm.min() < 0.85 and 1.15 < mm.max() <= 1.2
    assert 0.5 <= f.min() < 0.6 and 1.4 < f.max() <= 1.5
    assert draw(model, spreads, 5, seed=3) == drawn[:5]      # the seed fixes the draws
    with pytest.raises(ValueError, match="fraction must be in"):
        parse_spreads(["mm=1.5"])
    with pytest.raises(ValueError, match="KEY=FRACTION"):
        parse_spreads(["mm"])
    with pytest.raises(ValueError, match="unknown parameter 'nope'"):
        parse_spreads(["nope=0.1"], model)


def test_dd2lm_default_draws_are_the_thesis_parameters():
    """The DD2lm's default spreads are §4.4's parameters (and the order the draws take)."""
    from dd2lm_control.montecarlo import default_spreads

    assert default_spreads(build_arm_model(P)) == {
        "mm": 0.2, "m2": 0.2, "k2_1": 0.1, "k2_2": 0.1, "f1_1": 0.5, "f2_1": 0.5, "f1_2": 0.5, "f2_2": 0.5}


def test_cli_monte_carlo_writes_samples_summary_and_plots(tmp_path, capsys):
    from dd2lm.cli.main import main

    code = main(["robustness", "--samples", "4", "--seed", "2", "--spread", "mm=0.3", "--spread", "f1_1=0.5",
                 "--duration", "0.8", "--jobs", "1", "--out", str(tmp_path), "--json"])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert len(report["samples"]) == 4 and set(report["spreads"]) == {"mm", "f1_1"}
    sample = report["samples"][0]
    assert set(sample["params"]) == {"mm", "f1_1"} and sample["seed"] == 3
    rms = np.array([s["metrics"]["rms_error"] for s in report["samples"]])
    assert rms.shape == (4, 2) and np.all(rms > 1e-5) and np.all(rms < 0.2)
    assert report["summary"]["rms_error"]["max"] == rms.max(axis=0).tolist()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["montecarlo.json", "montecarlo_hist.png",
                                                          "montecarlo_params.png"]


# ------------------------------------------------------------ the arm of a model file: three links
THREE_LINK = ("config/models/three_link.yaml", "config/three_link.yaml")
#: drawn around nominal: the model file's numbers (link masses, inertia, centre of mass), a motor
#: constant (the file's and the parameters') and stiction levels (the parameters')
THREE_LINK_SPREADS = {"m2": 0.3, "J2": 0.3, "m3": 0.3, "cx3": 0.2, "k2_2": 0.1, "k2_3": 0.1,
                      "f1_1": 0.5, "f2_2": 0.5, "f1_3": 0.5}


@pytest.fixture(scope="module")
def three_link():
    return build_arm_model(load_params(THREE_LINK[1]), "bondgraph", THREE_LINK[0])


def _three_link_arms(model, n, seed):
    """n drawn value sets of the three-link arm and their variants (parameters, model numbers)."""
    from dd2lm_control.montecarlo import draw
    from dd2lm_sim.arm_variant import arm_variant

    drawn = draw(model, THREE_LINK_SPREADS, n, seed)
    return drawn, [arm_variant(model, d) for d in drawn]


def test_three_link_batch_plant_steps_each_arm_as_the_scalar_plant_through_stick_and_slip(three_link):
    """Three joints with stiction: the 3^k rest choices, with two and three joints at rest at
    once, give each arm's scalar plant (built from the same drawn values) to 1e-9."""
    from dd2lm_sim.arm_variant import variant_model
    from dd2lm_sim.plant import Plant
    from dd2lm_sim.plant_batch import BatchPlant

    drawn, arms = _three_link_arms(three_link, 3, 11)
    batch = BatchPlant([a.params for a in arms], "stiction", model_file=THREE_LINK[0],
                       model_values=[a.model_values for a in arms])
    plants = [Plant(variant_model(three_link, d), "stiction") for d in drawn]
    assert plants[0].model.rigid.parameter_sources["m2"] == drawn[0]["m2"]   # the drawn arm
    rng = np.random.default_rng(12)
    phase = rng.uniform(0.0, 6.0, (3, 3))
    volts = [np.array([2.0, 1.5, 0.6]) * np.sin(2 * np.pi * np.array([1.3, 2.1, 2.9]) * k * 1e-3 + phase)
             + rng.normal(size=(3, 3)) * 0.1 for k in range(1000)]
    worst, stuck_samples, releases, together = step_alongside(batch, plants, volts)
    assert stuck_samples > 100 and releases > 5 and together > 20   # stick, slip, joints at rest together
    assert worst <= 1e-9


def test_three_link_batch_plant_follows_each_amplifier_limits(three_link):
    """Per-joint amplifiers (joint 3's: 3 A peak, 1 A continuous): each reserve runs empty at
    its own time, as the scalar plant's."""
    from dd2lm_sim.arm_variant import variant_model
    from dd2lm_sim.plant import Plant
    from dd2lm_sim.plant_batch import BatchPlant

    drawn, arms = _three_link_arms(three_link, 2, 13)
    batch = BatchPlant([a.params for a in arms], "viscous", model_file=THREE_LINK[0],
                       model_values=[a.model_values for a in arms])
    plants = [Plant(variant_model(three_link, d), "viscous") for d in drawn]
    worst, limited = 0.0, np.zeros((2, 3), bool)
    for k in range(900):
        u = np.array([[6.0, -3.0, 24.0], [-5.0, 2.0, -22.0]]) * (1.0 if (k // 300) % 2 == 0 else -1.0)
        batch.step(1e-3, u)
        for i, plant in enumerate(plants):
            plant.step(1e-3, u[i])
        want = np.array([p.current_limit for p in plants])
        np.testing.assert_array_equal(batch.current_limit, want)
        limited |= want < np.array([10.0, 10.0, 3.0])
        worst = max(worst, np.max(np.abs(np.array([p.state for p in plants]).T - batch._x)))
    assert limited[:, 2].all() and not limited[:, :2].any()     # joint 3's reserves ran empty
    assert worst <= 1e-9


@pytest.mark.parametrize("scenario", ["ct-observed-stiction", "ct-noise-w2", "ct-compensated"])
def test_three_link_batch_run_equals_the_scalar_runs(three_link, scenario):
    """The three-link arm's drawn samples: the vectorised plant, observer and controller give
    each arm's scalar run (its drawn values as the run's overrides, its noise seed) to 1e-9."""
    from dd2lm_control.experiments import ScenarioOptions, build_runs
    from dd2lm_control.experiments.batch_loop import run_batch

    spec = build_runs(scenario, three_link, ScenarioOptions(rate=1000.0, duration=0.5))[0]
    drawn, arms = _three_link_arms(three_link, 3, 5)
    seeds = [7, 8, 9]
    got = run_batch(spec, three_link, [a.params for a in arms], seeds, record=True,
                    model_values=[a.model_values for a in arms])
    assert got.q.shape == (3, 501, 3)
    assert_each_arm_is_its_scalar_run(got, spec, three_link, drawn, seeds)


def test_three_link_spreads_are_the_arms_parameters(three_link):
    """The default draws are the arm's own masses, motor constants and stiction levels; a key
    the arm does not have (the DD2lm's mm) is an error naming it and the allowed keys."""
    from dd2lm_control.montecarlo import default_spreads, parse_spreads

    assert default_spreads(three_link) == {
        "m2": 0.2, "m3": 0.2, "k2_1": 0.1, "k2_2": 0.1, "k2_3": 0.1,
        "f1_1": 0.5, "f2_1": 0.5, "f1_2": 0.5, "f2_2": 0.5, "f1_3": 0.5, "f2_3": 0.5}
    assert parse_spreads(["J3=0.2", "b_3=0.1"], three_link) == {"J3": 0.2, "b_3": 0.1}
    with pytest.raises(ValueError, match=r"--spread: unknown parameter 'mm' for the arm of "
                                         r"config/models/three_link.yaml; allowed: J1, .*cx3, .*f2_3"):
        parse_spreads(["mm=0.2"], three_link)


def test_arm_variant_sets_each_value_where_it_lives(three_link):
    """A model-file number reaches the equations, a motor constant both the file and the
    parameters (the consistency check holds); setting one alone still trips the check."""
    from dd2lm_sim.arm_variant import arm_variant, variant_model
    from dd2lm_sim.params import ParamError

    variant = arm_variant(three_link, {"m3": 0.09, "k2_3": 0.022, "f1_2": 0.02})
    assert variant.model_values == {"m3": 0.09, "k2_3": 0.022}
    assert variant.params.motor.k2[2] == 0.022 and variant.params.friction.f1[1] == 0.02
    arm = variant_model(three_link, {"m3": 0.09})
    m_nominal, m_varied = three_link.mass_matrix([0.0] * 3), arm.mass_matrix([0.0] * 3)
    cx3 = 0.06   # joint 3's centre of mass [m]: M33 = J3 + m3·cx3²
    assert m_varied[2, 2] - m_nominal[2, 2] == pytest.approx((0.09 - 0.06) * cx3 ** 2, rel=1e-9)
    with pytest.raises(ParamError, match="'k2_3' = 0.022 N\\*m/A but the parameters' motor.k2"):
        build_arm_model(three_link.params, "bondgraph", THREE_LINK[0], {"k2_3": 0.022})
    with pytest.raises(ValueError, match="model value 'mm' is not a parameter of "
                                         "config/models/three_link.yaml; its numbers: J1, J2"):
        build_arm_model(three_link.params, "bondgraph", THREE_LINK[0], {"mm": 1.0})
    with pytest.raises(ValueError, match="binds it to the parameter arm.mm"):
        build_arm_model(P, model_values={"mm": 1.0})


def test_cli_monte_carlo_of_the_three_link_arm(tmp_path, capsys):
    from dd2lm.cli.main import main

    code = main(["robustness", "--samples", "3", "--model", THREE_LINK[0], "--params", THREE_LINK[1],
                 "--spread", "m3=0.3", "--spread", "f1_3=0.5", "--duration", "0.3", "--jobs", "1",
                 "--out", str(tmp_path), "--json"])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert report["joints"] == ["joint1", "joint2", "joint3"] and report["nominal"] == {"m3": 0.06, "f1_3": 0.004}
    assert report["scenario"] == "ct-compensated"   # another arm's default: three_link.yaml's loop
    rms = np.array([s["metrics"]["rms_error"] for s in report["samples"]])
    assert rms.shape == (3, 3) and np.all(rms[:, :2] > 1e-8) and np.all(rms < 0.5)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["montecarlo.json", "montecarlo_hist.png",
                                                          "montecarlo_params.png"]
    code = main(["robustness", "--samples", "3", "--model", THREE_LINK[0], "--params", THREE_LINK[1],
                 "--spread", "mm=0.2"])
    assert code == 2
    err = capsys.readouterr().err
    assert "unknown parameter 'mm'" in err and "allowed: J1" in err
