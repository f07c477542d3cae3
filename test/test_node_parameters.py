"""Node parameters: declared with descriptors, validated, bad files fail at start naming the parameter."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from dd2lm_control.nodes.parameters import ParameterFileError, Spec, arm_specs, unknown_in_files

ROOT = Path(__file__).resolve().parent.parent
ARM = ROOT / "config" / "dd2lm.yaml"


def test_doubles_accept_integers_and_check_the_range():
    s = Spec("kp", 1.0, "gain", "V/rad", 0.0, 100.0)
    assert s.validate(10, "n") == 10.0 and isinstance(s.validate(10, "n"), float)
    with pytest.raises(ParameterFileError, match=r"parameter 'kp' = 200 .*\[0, 100\] V/rad"):
        s.validate(200, "n")
    with pytest.raises(ParameterFileError, match="parameter 'kp' = 'x'"):
        s.validate("x", "n")
    with pytest.raises(ParameterFileError, match="kp"):
        s.validate(True, "n")


def test_arrays_choices_and_integers():
    a = Spec("poles", [-1.0, -1.0], "poles", lo=-10.0, hi=0.0, length=2)
    assert a.validate([-2, -3], "n") == [-2.0, -3.0]
    with pytest.raises(ParameterFileError, match="length 3"):
        a.validate([-1, -1, -1], "n")
    c = Spec("controller", "a", "law", choices=("a", "b"))
    with pytest.raises(ParameterFileError, match="one of a, b"):
        c.validate("z", "n")
    i = Spec("seed", 0, "seed", lo=0, hi=10)
    with pytest.raises(ParameterFileError, match="an integer"):
        i.validate(1.5, "n")


def test_arm_parameters_have_ranges_from_the_typed_loader():
    specs = {s.name: s for s in arm_specs()}
    ra = specs["motor.ra_1"]
    assert ra.default == 3.4 and ra.lo == 0.0 and ra.unit == "ohm" and ra.read_only


def test_unknown_keys_are_found_in_node_blocks(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("/dd2lm/dd2lm_controller:\n  ros__parameters:\n    kpp: 1.0\n    controller: x\n")
    assert unknown_in_files([f], "/dd2lm/dd2lm_controller", {"controller"}) == [(f, "kpp")]
    assert unknown_in_files([f], "/dd2lm/dd2lm_hw", {"rate_hz"}) == []


def run_node(module, *files, timeout=60):
    env = dict(os.environ, ROS_DOMAIN_ID="231")
    cmd = [sys.executable, "-m", module, "--ros-args"]
    for f in files:
        cmd += ["--params-file", str(f)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)


@pytest.mark.parametrize("module, block, text, expected", [
    ("dd2lm_control.nodes.controller_node", "dd2lm_controller", "controller: bogus",
     "parameter 'controller' = 'bogus' is invalid: must be one of independent_joint"),
    ("dd2lm_control.nodes.controller_node", "dd2lm_controller", "computed_torque:\n      kp: [25, 5, 5]",
     "parameter 'computed_torque.kp' = [25, 5, 5] is invalid (length 3): must be a list of 2"),
    ("dd2lm_control.nodes.controller_node", "dd2lm_controller", "computed_torque:\n      kp: [25, x]",
     "bad.yaml'. Error: Sequence should be of same type"),
    ("dd2lm_hw.hw_node", "dd2lm_hw", "rate_hz: -5.0", "parameter 'rate_hz' = -5.0"),
    ("dd2lm_hw.hw_node", "dd2lm_hw", "command_timout: 0.01", "unknown parameter 'command_timout'"),
    ("dd2lm_hw.hw_node", "dd2lm_hw", "backend: comedi\n    comedi_device: /dev/nonexistent_comedi",
     "comedi device /dev/nonexistent_comedi does not exist"),
])
def test_bad_parameter_file_fails_at_start_naming_the_parameter(tmp_path, module, block, text, expected):
    f = tmp_path / "bad.yaml"
    f.write_text(f"/dd2lm/{block}:\n  ros__parameters:\n    {text}\n")
    r = run_node(module, ARM, f)
    assert r.returncode == 2, r.stderr
    assert expected in r.stderr, r.stderr


def test_bad_arm_value_is_named(tmp_path):
    f = tmp_path / "arm.yaml"
    f.write_text(ARM.read_text().replace("ra_1: 3.4", "ra_1: -3.4"))
    r = run_node("dd2lm_control.nodes.observer_node", f)
    assert r.returncode == 2 and "motor.ra_1" in r.stderr, r.stderr


def test_launch_file_compiles_and_plans_the_same_nodes(tmp_path):
    """launch/dd2lm.launch.py needs a ROS install to run; here: it compiles, and the
    planning it shares with `dd2lm stack` gives every node the launcher's settings."""
    import py_compile

    from dd2lm_control.stack.launcher import launcher_settings, make_plan

    py_compile.compile(str(ROOT / "launch" / "dd2lm.launch.py"), doraise=True)
    plan = make_plan(ROOT / "config" / "stack" / "computed_torque.yaml", 1.0)
    assert plan.nodes == ["dd2lm_recorder", "dd2lm_trajectory", "dd2lm_observer",
                          "dd2lm_controller", "dd2lm_hw"]
    settings = launcher_settings(plan, tmp_path / "bag", tmp_path / "ready")
    hw = settings["/dd2lm/dd2lm_hw"]["ros__parameters"]
    assert hw["wait_for_subscribers"] == 3 and hw["wait_for_applied_subscribers"] == 3
    lockstep = launcher_settings(make_plan(plan.config, 1.0, lockstep=True), tmp_path / "b2",
                                 tmp_path / "r2")
    assert lockstep["/dd2lm/dd2lm_hw"]["ros__parameters"]["wait_for_subscribers"] == 4
    assert settings["/dd2lm/dd2lm_recorder"]["ros__parameters"]["bag"] == str(tmp_path / "bag")
    measured = make_plan(ROOT / "config" / "stack" / "independent_joint.yaml", 1.0)
    assert "dd2lm_observer" not in measured.nodes


def test_an_inbox_keeps_its_own_name_and_the_topic_remaps(tmp_path):
    """ros2 launch renames a node with a global ``__node:=``; its inbox must not take that
    name too, while global topic remaps still reach the inbox's readers."""
    import rclpy
    from std_msgs.msg import String

    from dd2lm_control.nodes.inbox import Inbox

    context = rclpy.Context()
    rclpy.init(args=["x", "--ros-args", "-r", "__node:=renamed", "-r", "chatter:=talk"],
               context=context)
    try:
        node = rclpy.create_node("original", namespace="/dd2lm", context=context)
        inbox = Inbox(node)
        box = inbox.subscribe(String, "chatter", 10)
        assert node.get_fully_qualified_name() == "/dd2lm/renamed"
        assert inbox.fully_qualified_name == "/dd2lm/renamed_inbox"
        assert box.topic_name == "/dd2lm/talk"
        assert box.take() == []
        inbox.close()
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
