"""``dd2lm robustness``: halving and doubling arm parameters in a closed-loop scenario (§4.4)."""
import json

import pytest

from dd2lm.cli.main import main
from dd2lm_control.robustness import overrides, variations
from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.paths import config_dir

THREE_LINK = (str(config_dir() / "models" / "three_link.yaml"), config_dir() / "three_link.yaml")


def test_scaled_parameters(params):
    model = build_arm_model(params)
    assert overrides(model, "stiction 2", 2.0) == {"f1_2": 2 * params.friction.f1_2,
                                                   "f2_2": 2 * params.friction.f2_2}
    assert overrides(model, "k2_2", 0.5) == {"k2_2": 0.5 * params.motor.k2_2}
    assert overrides(model, "mm", 0.5) == {"mm": 0.5 * params.arm.mm}
    assert list(variations(model)) == ["mm", "m2", "k2_1", "k2_2", "stiction 1", "stiction 2"]


def test_a_model_files_arm_varies_its_own_parameters():
    from dd2lm_sim.params import load_params
    model = build_arm_model(load_params(THREE_LINK[1]), model_file=THREE_LINK[0])
    assert list(variations(model)) == ["m2", "m3", "k2_1", "k2_2", "k2_3",
                                       "stiction 1", "stiction 2", "stiction 3"]
    assert overrides(model, "m3", 2.0) == {"m3": 0.12}     # the file's number, 0.06 kg
    assert overrides(model, "stiction 3", 0.5) == {"f1_3": 0.002, "f2_3": 0.002}


def test_the_sweep_of_the_three_link_arm(tmp_path, capsys):
    """The sweep on the model file's arm: one parameter halved and doubled, three joints in the
    table and in the plot's columns; a parameter the arm does not have is named."""
    code = main(["robustness", "--scenario", "ct-compensated", "--duration", "1", "--rate", "1000",
                 "--model", THREE_LINK[0], "--params", str(THREE_LINK[1]), "--parameters", "m3",
                 "--jobs", "1", "--json", "--out", str(tmp_path)])
    text = capsys.readouterr()
    assert code == 0, text.err
    rows = json.loads(text.out)["table"]
    assert [(r["parameter"], r["factor"]) for r in rows] == [("nominal", 1.0), ("m3", 0.5), ("m3", 2.0)]
    assert all(len(r["rms_error"]) == 3 for r in rows)
    assert rows[1]["rms_from_nominal"][2] > 1e-4     # link 3's mass moves link 3
    assert main(["robustness", "--scenario", "ct-compensated", "--model", THREE_LINK[0],
                 "--params", str(THREE_LINK[1]), "--parameters", "mm"]) == 2
    assert "unknown parameter 'mm' for this arm; choose from m2, m3" in capsys.readouterr().err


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
