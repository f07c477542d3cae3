"""Parameter overlays: what identify writes, loaded after the base file (issue 18 §1)."""
import json

import pytest

from dd2lm_control.identification.overlay import read_overlay, write_overlay
from dd2lm_control.identification.result import IdentificationResult
from dd2lm_sim.params import DEFAULT_PARAMS_FILE, ParamError, load_params


def _result(joint, B, f1, f2, method="svf"):
    return IdentificationResult(method=method, joint=joint, I=0.0139, B=B, f1=f1, f2=f2, condition_number=5.0,
                                residual=0.01, residual_rms=0.001, samples=100, stationary_samples=10,
                                segments=1, stationary_threshold=0.02, theta=(0.0,))


def test_overlay_round_trip_only_the_identified_keys(tmp_path, params):
    path = tmp_path / "o.yaml"
    write_overlay(path, _result(1, 0.0049, 0.041, 0.056), "bags/j1", "state variable filter")
    write_overlay(path, _result(2, -0.0003, 0.0154, 0.0153), "bags/j2", "state variable filter")
    got = read_overlay(path)
    assert set(got) == {"friction.B_1", "friction.f1_1", "friction.f2_1", "friction.B_2", "friction.f1_2",
                        "friction.f2_2"}
    assert got["friction.f1_1"][0] == 0.041 and "joint 1, svf" in got["friction.f1_1"][1]
    assert "bags/j1" in got["friction.f1_1"][1] and "bags/j2" in got["friction.f2_2"][1]
    assert got["friction.B_2"][0] == 0.0 and "non-physical" in got["friction.B_2"][1]
    text = path.read_text()
    assert "# joint 1: I = 0.0139" in text and "# joint 2: I = 0.0139" in text
    merged = load_params([DEFAULT_PARAMS_FILE, path])
    assert merged.friction.f1 == (0.041, 0.0154) and merged.friction.f2 == (0.056, 0.0153)
    assert merged.friction.B == (0.0049, 0.0)
    assert merged.friction.b == params.friction.b and merged.arm == params.arm and merged.motor == params.motor
    write_overlay(path, _result(1, 0.01, None, None, method="linear"), "bags/j1", "linear")
    assert load_params([DEFAULT_PARAMS_FILE, path]).friction.b[0] == 0.01


def test_an_overlay_alone_or_a_bad_one_is_refused_by_name(tmp_path):
    path = tmp_path / "o.yaml"
    write_overlay(path, _result(1, 0.005, 0.04, 0.055), "b", "svf")
    with pytest.raises(ParamError, match="missing parameter group 'arm'"):
        load_params(path)
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    friction:\n      f1_1: -1.0\n")
    with pytest.raises(ParamError, match=r"f1_1.*-1"):
        load_params([DEFAULT_PARAMS_FILE, bad])


def test_identify_write_params_and_params_take_several_files(tmp_path, capsys):
    """identify --write-params on a simulated identification bag, then --params BASE OVERLAY."""
    from dd2lm.cli.main import main
    from dd2lm_control.experiments import ScenarioOptions, run_scenario
    from dd2lm_sim.arm_model import build_arm_model

    report, _ = run_scenario("identification-joint1", build_arm_model(load_params()),
                             ScenarioOptions(seed=0, duration=6.0), tmp_path, plots=False)
    bag = report["runs"][0]["files"][0]
    overlay = tmp_path / "id.yaml"
    assert main(["identify", bag, "--joint", "1", "--write-params", str(overlay), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["written"]) == {"friction.B_1", "friction.f1_1", "friction.f2_1"}
    p = load_params([DEFAULT_PARAMS_FILE, overlay])
    assert p.friction.f1[0] == pytest.approx(0.04, rel=0.2) and p.friction.f2[0] == pytest.approx(0.055, rel=0.2)
    import argparse

    from dd2lm.cli.common import add_param_args, params_from_args
    parser = argparse.ArgumentParser()
    add_param_args(parser)
    args = parser.parse_args(["--params", str(DEFAULT_PARAMS_FILE), str(overlay), "--set", "f2_2=0.02"])
    assert params_from_args(args) == p.replace(f2_2=0.02)


def test_the_stack_gives_the_overlays_to_the_model_nodes_only(tmp_path, monkeypatch):
    """`dd2lm stack --params-overlay F` and the stack file's launcher block: the controller and the
    observer read them after the stack file; the hardware node (the simulated arm) never does."""
    import subprocess

    from dd2lm.stack import launcher
    from dd2lm_control import interface

    stack_file = launcher.DEFAULT_PARAMS_FILE.parent / "stack" / "computed_torque_friction.yaml"
    extra = tmp_path / "extra.yaml"
    write_overlay(extra, _result(2, 0.0, 0.02, 0.02), "b", "svf")
    plan = launcher.make_plan(stack_file, 1.0, domain_id=7, overlays=[extra])
    shipped = (stack_file.parent.parent / "identified" / "dd2lm_friction.yaml").resolve()
    assert plan.overlays == [shipped, extra.resolve()]
    commands = {}
    monkeypatch.setattr(subprocess, "Popen", lambda cmd, **kw: commands.setdefault(cmd[2], cmd))
    plan.run_dir = tmp_path / "run"
    stack = launcher.Stack(plan)
    for name in plan.nodes:
        stack.launch(name)
    files = {m: [c[i + 1] for i, w in enumerate(c) if w == "--params-file"] for m, c in commands.items()}
    model = files[launcher.MODULES[interface.CONTROLLER_NODE]]
    assert model[:2] == [str(launcher.DEFAULT_PARAMS_FILE), str(stack_file.resolve())]
    assert model[2:4] == [str(shipped), str(extra.resolve())]
    assert files[launcher.MODULES[interface.OBSERVER_NODE]] == model
    assert not {str(shipped), str(extra.resolve())} & set(files[launcher.MODULES[interface.HW_NODE]])
    with pytest.raises(launcher.StackError, match="overlay .*missing.yaml does not exist"):
        launcher.make_plan(stack_file, 1.0, overlays=[tmp_path / "missing.yaml"])
