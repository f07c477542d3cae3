"""``dd2lm robustness``: halving and doubling arm parameters in a closed-loop scenario (§4.4)."""
import json

import pytest

from dd2lm.cli.main import main
from dd2lm_control.robustness import VARIATIONS, scaled


def test_scaled_parameters(params):
    p = scaled(params, "stiction 2", 2.0)
    assert (p.friction.f1_2, p.friction.f2_2) == (2 * params.friction.f1_2, 2 * params.friction.f2_2)
    assert p.friction.f1_1 == params.friction.f1_1
    assert scaled(params, "k2_2", 0.5).motor.k2_2 == 0.5 * params.motor.k2_2
    assert scaled(params, "mm", 0.5).arm.mm == 0.5 * params.arm.mm
    assert set(VARIATIONS) == {"mm", "m2", "k2_1", "k2_2", "stiction 1", "stiction 2"}


def test_sweep_in_parallel_matches_a_serial_run(params, tmp_path, capsys):
    from dd2lm_control.experiments import ScenarioOptions
    from dd2lm_control.robustness import _evaluate
    code = main(["robustness", "--scenario", "test2-smooth-measured", "--duration", "3",
                 "--parameters", "m2", "k2_2", "--jobs", "2", "--json", "--out", str(tmp_path)])
    text = capsys.readouterr()
    assert code == 0, text.err
    rows = json.loads(text.out)["table"]
    assert [(r["parameter"], r["factor"]) for r in rows] == [
        ("nominal", 1.0), ("m2", 0.5), ("m2", 2.0), ("k2_2", 0.5), ("k2_2", 2.0)]
    for r in rows[1:]:      # every change to the second link or motor moves the second link
        assert r["rms_from_nominal"][1] > 1e-3
    options = ScenarioOptions(rate=100.0, duration=3.0)
    serial = _evaluate(("test2-smooth-measured", options, (params, "bondgraph", None), "k2_2", 0.5, None))
    assert serial.rms_error.tolist() == pytest.approx(rows[3]["rms_error"], rel=1e-12)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robustness.json", "robustness_1.png"]
    assert main(["robustness", "--scenario", "no-such", "--form", "appendix-b"]) == 2
    assert "unknown scenario 'no-such'" in capsys.readouterr().err


def test_only_the_arm_gets_the_perturbed_parameters(params, monkeypatch):
    """The controller and the observer keep the nominal parameters (§4.4: a real controller
    keeps its own); the arm alone runs the variant's. A spy on what each part received."""
    from dd2lm_control import observer as observer_module
    from dd2lm_control.experiments import ScenarioOptions, loop
    from dd2lm_control.robustness import _evaluate
    received = {}
    build_arm, observer_form, run = loop.build_arm, observer_module.observer_form, loop.run

    def arm_spy(spec, model, seed):
        received["arm"] = model.params
        return build_arm(spec, model, seed)

    def observer_spy(p, *args, **kwargs):
        received["observer"] = p
        return observer_form(p, *args, **kwargs)

    def run_spy(spec, model):
        received["controller"] = spec.controller.model.params
        return run(spec, model)
    monkeypatch.setattr(loop, "build_arm", arm_spy)
    monkeypatch.setattr(observer_module, "observer_form", observer_spy)
    monkeypatch.setattr("dd2lm_control.experiments.run", run_spy)
    options = ScenarioOptions(rate=100.0, duration=0.5)
    # test1: PD on the observer's velocities, so the observer's model matters to the loop
    _evaluate(("test1-smooth-observed", options, (params, "bondgraph", None), "k2_2", 2.0, None))
    assert received["arm"].motor.k2_2 == 2 * params.motor.k2_2
    assert received["arm"].replace(k2_2=params.motor.k2_2) == params      # nothing else changed
    assert received["observer"] == params and received["controller"] == params
