"""Node parameters: declared with descriptors, validated, bad files fail at start naming the parameter."""
from pathlib import Path

import pytest

from dd2lm.ros.parameters import unknown_in_files
from dd2lm_control import interface
from dd2lm_sim.schema import ParamError, Spec, specs

ROOT = Path(__file__).resolve().parents[2]


def test_doubles_accept_integers_and_check_the_range():
    s = Spec("kp", "double", "gain", "V/rad", 0.0, 100.0, default=1.0)
    assert s.validate(10, "n") == 10.0 and isinstance(s.validate(10, "n"), float)
    with pytest.raises(ParamError, match=r"n: parameter 'kp' = 200 is invalid \(out of range\): "
                                         r"must be a number in \[0, 100\] V/rad \(gain\)"):
        s.validate(200, "n")
    with pytest.raises(ParamError, match=r"parameter 'kp' = 'x' is invalid \(wrong type\)"):
        s.validate("x", "n")
    with pytest.raises(ParamError, match=r"parameter 'kp' = True is invalid \(wrong type\)"):
        s.validate(True, "n")


def test_arrays_choices_and_integers():
    a = Spec("poles", "double_array", "poles", lo=-10.0, hi=0.0, length=2)
    assert a.validate([-2, -3], "n") == (-2.0, -3.0)
    with pytest.raises(ParamError, match=r"is invalid \(length 3\): must be a list of 2 numbers in \[-10, 0\]"):
        a.validate([-1, -1, -1], "n")
    with pytest.raises(ParamError, match=r"\(not finite\)"):
        a.validate([-1, float("nan")], "n")
    c = Spec("controller", "string", "law", choices=("a", "b"))
    with pytest.raises(ParamError, match=r"'z' is invalid \(unknown name\): must be one of a, b \(law\)"):
        c.validate("z", "n")
    i = Spec("seed", "integer", "seed", lo=0, hi=10)
    assert i.validate(3.0, "n") == 3 and isinstance(i.validate(3.0, "n"), int)
    with pytest.raises(ParamError, match=r"\(not an integer\): must be an integer in \[0, 10\]"):
        i.validate(1.5, "n")


def test_arm_parameters_have_ranges_from_the_typed_loader_and_the_shipped_defaults():
    from dd2lm.nodes.observer_node import ObserverParameters

    ra = {s.name: s for s in specs(ObserverParameters)}["motor.ra_1"]
    assert ra.default == 3.4 and ra.lo == 0.0 and ra.lo_open and ra.unit == "ohm" and ra.read_only
    assert ra.allowed() == "a number in (0, 10000] ohm"


def test_unknown_keys_are_found_in_node_blocks(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("/dd2lm/dd2lm_controller:\n  ros__parameters:\n    kpp: 1.0\n    controller: x\n")
    assert unknown_in_files([f], "/dd2lm/dd2lm_controller", {"controller"}) == [(f, "kpp")]
    assert unknown_in_files([f], "/dd2lm/dd2lm_hw", {"rate_hz"}) == []


def test_launch_file_compiles_and_plans_the_same_nodes(tmp_path):
    """launch/dd2lm.launch.py needs a ROS install to run; here: it compiles, and the
    planning it shares with `dd2lm stack` gives every node the launcher's settings."""
    import py_compile

    from dd2lm.stack.launcher import launcher_settings, make_plan

    py_compile.compile(str(ROOT / "launch" / "dd2lm.launch.py"), doraise=True)
    plan = make_plan(ROOT / "config" / "stack" / "computed_torque.yaml", 1.0)
    assert plan.nodes == [interface.RECORDER_NODE, interface.TRAJECTORY_NODE, interface.OBSERVER_NODE,
                          interface.CONTROLLER_NODE, interface.HW_NODE]
    settings = launcher_settings(plan, tmp_path / "bag", tmp_path / "ready")
    hw = settings["/dd2lm/dd2lm_hw"]["ros__parameters"]
    assert hw["wait_for_subscribers"] == 3 and hw["wait_for_applied_subscribers"] == 3
    # commands (hardware node, recorder) and estimates (controller, recorder) wait for their readers
    assert settings["/dd2lm/dd2lm_controller"]["ros__parameters"]["wait_for_subscribers"] == 2
    assert settings["/dd2lm/dd2lm_observer"]["ros__parameters"]["wait_for_subscribers"] == 2
    lockstep = launcher_settings(make_plan(plan.config, 1.0, lockstep=True), tmp_path / "b2",
                                 tmp_path / "r2")
    assert lockstep["/dd2lm/dd2lm_hw"]["ros__parameters"]["wait_for_subscribers"] == 4
    assert settings["/dd2lm/dd2lm_recorder"]["ros__parameters"]["bag"] == str(tmp_path / "bag")
    measured = make_plan(ROOT / "config" / "stack" / "independent_joint.yaml", 1.0)
    assert interface.OBSERVER_NODE not in measured.nodes


def test_an_inbox_keeps_its_own_name_and_the_topic_remaps(tmp_path):
    """ros2 launch renames a node with a global ``__node:=``; its inbox must not take that
    name too, while global topic remaps still reach the inbox's readers."""
    import rclpy
    from std_msgs.msg import String

    from dd2lm.ros.inbox import Inbox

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


def test_command_line_parameters_are_the_ones_for_this_node():
    from dd2lm.ros.parameters import command_line_parameters, wants_help

    argv = ["exe", "--ros-args", "-p", "rate_hz:=250.0", "--param", "dd2lm_hw:duration:=2",
            "-p", "/dd2lm/dd2lm_controller:blend:=1", "-p", "**:nice:=3", "-r", "a:=b",
            "--params-file", "f.yaml", "--", "-p", "outside:=1"]
    assert command_line_parameters(argv, "dd2lm_hw", "/dd2lm/dd2lm_hw") == ["rate_hz", "duration", "nice"]
    assert command_line_parameters(argv, "dd2lm_controller", "/dd2lm/dd2lm_controller") == [
        "rate_hz", "blend", "nice"]
    assert wants_help(["exe", "--help"]) and wants_help(["exe", "-h", "--ros-args", "-p", "x:=1"])
    assert not wants_help(["exe", "--ros-args", "-p", "x:=1"])


def test_an_unknown_parameter_given_with_p_is_fatal_as_in_a_file():
    import rclpy

    from dd2lm.nodes.recorder_node import RecorderParameters
    from dd2lm.ros.parameters import ParameterFileError, declare

    for args, ok in ((["-p", "poll_period:=0.02"], True), (["-p", "pol_period:=0.02"], False),
                     (["-p", "other_node:pol_period:=0.02"], True)):
        argv = ["x", "--ros-args", *args]
        context = rclpy.Context()
        rclpy.init(args=argv, context=context)
        try:
            node = rclpy.create_node("dd2lm_recorder", namespace="/dd2lm", context=context)
            if ok:
                declare(node, RecorderParameters, argv)
            else:
                with pytest.raises(ParameterFileError, match=r"/dd2lm/dd2lm_recorder: unknown parameter "
                                   r"'pol_period' \(given with -p\); this node has: lockstep, .*poll_period"):
                    declare(node, RecorderParameters, argv)
            node.destroy_node()
        finally:
            rclpy.shutdown(context=context)


@pytest.mark.parametrize("module", ["hw_node", "controller_node", "observer_node", "trajectory_node",
                                    "recorder_node"])
def test_help_lists_every_parameter_with_its_range_and_default_and_starts_nothing(module, capsys):
    import importlib

    import rclpy

    from dd2lm.ros.runtime import run

    mod = importlib.import_module(f"dd2lm.nodes.{module}")
    node_class = next(v for v in vars(mod).values()
                      if isinstance(v, type) and getattr(v, "PARAMETERS", None) and v.__module__ == mod.__name__)
    assert run(node_class, f"dd2lm_{module}", [f"dd2lm_{module}", "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: dd2lm_{module} [-h] [--ros-args")
    assert not rclpy.ok()  # no context was initialised, no node started
    for spec in specs(node_class.PARAMETERS):
        assert f"  {spec.name}: {spec.allowed()}; default " in out, spec.name
    if module == "hw_node":
        assert "  rate_hz: a number in [1, 10000] Hz; default 1000\n" in out
        assert "  command_timeout: a number in [0, 10] s; default 0, settable\n" in out
        assert "  motor.ra_1: a number in (0, 10000] ohm; default 3.4\n" in out
        assert "  joint_min: a list of numbers in [-100, 100] rad; default [-3.14159, -2.8], settable" in out
        assert "  initial_position: a list of numbers in [-100, 100] rad; default []\n" in out


def test_a_node_declares_the_three_link_arm_from_its_lists_and_the_dd2lm_joint_by_joint():
    import rclpy

    from dd2lm.nodes.observer_node import ObserverParameters
    from dd2lm.ros.parameters import declare
    from dd2lm_sim.paths import config_dir

    for path, n, names in ((config_dir() / "three_link.yaml", 3, ("motor.k2", "friction.f1")),
                           (config_dir() / "dd2lm.yaml", 2, ("motor.k2_1", "friction.f1_2"))):
        argv = ["x", "--ros-args", "--params-file", str(path), "-p", "motor.ra_3:=9.0"]
        if n == 2:
            argv = argv[:-2]
        context = rclpy.Context()
        rclpy.init(args=argv, context=context)
        try:
            node = rclpy.create_node("dd2lm_observer", namespace="/dd2lm", context=context)
            p = declare(node, ObserverParameters, argv).arm
            assert p.n_joints == n and all(node.has_parameter(name) for name in names)
            if n == 3:
                assert p.motor.ra == (3.4, 5.0, 9.0) and p.amplifier.i_peak == (10.0, 10.0, 3.0)
                assert not node.has_parameter("motor.k2_1")
            else:
                assert p.motor.ra == (3.4, 5.0) and not node.has_parameter("motor.k2")
            node.destroy_node()
        finally:
            rclpy.shutdown(context=context)
