"""The stack plan's arm files: ``params_file`` and ``model_file`` from the stack file's launcher
block (relative to it) or the command line, every node but the recorder told the model."""
from pathlib import Path

import pytest
import yaml

from dd2lm.stack.launcher import StackError, launcher_settings, make_plan
from dd2lm_control import interface
from dd2lm_sim.params import DEFAULT_PARAMS_FILE

ROOT = Path(__file__).resolve().parents[2]


def _stack(tmp_path, launcher: dict) -> Path:
    (tmp_path / "arm.yaml").write_text("/**: {ros__parameters: {}}\n")
    (tmp_path / "model.yaml").write_text("name: m\n")
    f = tmp_path / "stack.yaml"
    f.write_text(yaml.safe_dump({"/dd2lm/launcher": {"ros__parameters": launcher}}))
    return f


def test_the_dd2lm_is_the_default_arm(tmp_path):
    plan = make_plan(ROOT / "config" / "stack" / "computed_torque.yaml", 1.0)
    assert (plan.params_file, plan.model_file) == (DEFAULT_PARAMS_FILE, None)
    settings = launcher_settings(plan, tmp_path / "bag", tmp_path / "ready")
    assert not any("model_file" in b["ros__parameters"] for b in settings.values())


def test_the_launcher_block_names_the_arm_relative_to_the_stack_file(tmp_path):
    plan = make_plan(_stack(tmp_path, {"params_file": "arm.yaml", "model_file": "model.yaml"}), 1.0)
    assert (plan.params_file, plan.model_file) == (tmp_path / "arm.yaml", tmp_path / "model.yaml")
    settings = launcher_settings(plan, tmp_path / "bag", tmp_path / "ready")
    told = {n for n in plan.nodes if "model_file" in settings[f"/dd2lm/{n}"]["ros__parameters"]}
    assert told == set(plan.nodes) - {interface.RECORDER_NODE}


def test_the_command_line_wins_and_a_missing_file_is_named(tmp_path):
    stack = _stack(tmp_path, {"model_file": "model.yaml"})
    other = tmp_path / "other.yaml"
    other.write_text("name: o\n")
    assert make_plan(stack, 1.0, model_file=other).model_file == other
    with pytest.raises(StackError, match="model_file .*nowhere.yaml does not exist"):
        make_plan(stack, 1.0, model_file=tmp_path / "nowhere.yaml")
    with pytest.raises(StackError, match=r"launcher.params_file = \[1\] must be a file name"):
        make_plan(_stack(tmp_path, {"params_file": [1]}), 1.0)
