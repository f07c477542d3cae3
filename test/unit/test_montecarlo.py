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
    worst, stuck_samples, releases = 0.0, 0, 0
    before = np.zeros((4, 2), bool)
    for k in range(1500):
        t = k * 1e-3
        u = 3.0 * np.sin(2 * np.pi * np.array([1.0, 1.7]) * t + phase) + rng.normal(size=(4, 2)) * 0.3
        batch.step(1e-3, u)
        for i, plant in enumerate(plants):
            plant.step(1e-3, u[i])
        stuck = np.array([p.stuck for p in plants])
        np.testing.assert_array_equal(batch.stuck, stuck)
        worst = max(worst, np.max(np.abs(np.array([p.state for p in plants]).T - batch._x)))
        stuck_samples += stuck.sum()
        releases += (before & ~stuck).sum()
        before = stuck
    assert stuck_samples > 100 and releases > 5      # the test goes through stick and slip
    assert worst <= 1e-9
    np.testing.assert_allclose(batch.applied_voltage, [p.applied_voltage for p in plants], atol=1e-9)


def test_batch_plant_follows_the_scalar_amplifier_limits_per_arm():
    """Large demands: each arm's current reserve runs empty (limit 10 A -> 2 A) at its own time,
    as the scalar plant's does."""
    from dd2lm_sim.plant import Plant
    from dd2lm_sim.plant_batch import BatchPlant

    _, params = _arms(3, 6)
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


@pytest.mark.parametrize("scenario", ["ct-observed-stiction", "ct-noise-w2"])
def test_batch_run_equals_the_scalar_runs(scenario):
    """A handful of samples: the vectorised plant, observer and controller give each arm's
    scalar run (its parameters, its noise seed) to 1e-9."""
    from dd2lm_control.experiments import ScenarioOptions, build_runs, run
    from dd2lm_control.experiments.batch_loop import run_batch

    model = build_arm_model(P)
    spec = build_runs(scenario, model, ScenarioOptions(rate=1000.0, duration=0.8))[0]
    over, params = _arms(3, 5)
    seeds = [7, 8, 9]
    got = run_batch(spec, model, params, seeds, record=True)
    for i in range(3):
        want = run(replace(spec, overrides=over[i], seed=seeds[i]), model)
        np.testing.assert_allclose(got.q[i], want.q, atol=1e-9, rtol=0)
        if want.q_obs is not None:
            np.testing.assert_allclose(got.q_obs[i], want.q_obs, atol=1e-9, rtol=0)
        rms = np.sqrt(np.mean((want.q_ref - want.q) ** 2, axis=0))
        np.testing.assert_allclose(got.rms_error[i], rms, rtol=1e-9)
    assert not np.allclose(got.q[0], got.q[1], atol=1e-4)     # the arms differ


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
