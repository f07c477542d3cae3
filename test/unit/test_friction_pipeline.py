"""Identify, then control with what was identified: the pipeline end to end, offline (issue 18 §1)."""
import json

import pytest


def test_identification_overlay_and_control_close_the_loop(tmp_path, params):
    from dd2lm_control.identification.pipeline import run_pipeline
    from dd2lm_sim.params import DEFAULT_PARAMS_FILE, load_params

    s = run_pipeline(tmp_path, seed=0)
    assert json.loads((tmp_path / "pipeline.json").read_text()) == s
    # identified from the bags of the arm's runs, near (not equal to) the simulated arm's friction
    for j, name in ((0, "joint1"), (1, "joint2")):
        got = s["identified"][name]
        assert got["f1"] == pytest.approx(params.friction.f1[j], rel=0.15)
        assert got["f2"] == pytest.approx(params.friction.f2[j], rel=0.15)
        assert got["f1"] != params.friction.f1[j]
    overlaid = load_params([DEFAULT_PARAMS_FILE, s["overlay"]])
    assert overlaid.friction.f1 == (s["identified"]["joint1"]["f1"], s["identified"]["joint2"]["f1"])
    # the demo's loop with the overlay: the targets, and far better than before
    before, after = s["before"], s["after"]
    assert max(after["rms_rad"]) <= 0.02 and max(after["final_rad"]) <= 0.005
    assert after["rms_rad"][1] < before["rms_rad"][1] / 5 and after["final_rad"][1] < before["final_rad"][1] / 5


def test_the_shipped_overlay_came_from_the_pipeline():
    """config/identified/dd2lm_friction.yaml: identified keys only, each with its provenance,
    and the demo's stack file names it."""
    import yaml

    from dd2lm.cli.demo import CONFIG
    from dd2lm.stack.launcher import make_plan
    from dd2lm_control.identification.overlay import read_overlay
    from dd2lm_sim.params import DEFAULT_PARAMS_FILE

    path = DEFAULT_PARAMS_FILE.parent / "identified" / "dd2lm_friction.yaml"
    entries = read_overlay(path)
    assert set(entries) == {f"friction.{k}_{j}" for k in ("B", "f1", "f2") for j in (1, 2)}
    assert all("svf" in note and "bag" in note for _, note in entries.values())
    assert list(yaml.safe_load(path.read_text())) == ["/**"]
    assert make_plan(CONFIG, 1.0).overlays == [path.resolve()]
    assert CONFIG.name == "computed_torque_friction.yaml"
