"""The dd2lm stack on a real ROS 2 install: ``ros2 launch dd2lm dd2lm.launch.py``.

Arguments: ``config`` (a stack file, default config/stack/computed_torque.yaml),
``arm`` (default config/dd2lm.yaml), ``rate_hz`` (default: the file's),
``lockstep`` (true/false), ``bag`` (directory; default runs/<time>). The same
nodes and parameters as ``dd2lm stack`` (which this machine uses, having no
``ros2 launch``), from the same planning code; the run lasts until Ctrl-C,
and the stack shuts down when the hardware node exits.
"""
import time
from pathlib import Path

import yaml
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def _nodes(context):
    from dd2lm.stack.launcher import launcher_settings, make_plan
    from dd2lm_control.interface import HW_NODE, NAMESPACE

    share = Path(FindPackageShare("dd2lm").perform(context))
    arg = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    config = Path(arg("config") or share / "config" / "stack" / "computed_torque.yaml")
    arm = Path(arg("arm") or share / "config" / "dd2lm.yaml")
    rate = float(arg("rate_hz")) if arg("rate_hz") else None
    bag = Path(arg("bag") or f"runs/{time.strftime('%Y%m%d-%H%M%S')}")
    plan = make_plan(config, 1.0, rate, bag, arg("lockstep").lower() == "true")
    settings = launcher_settings(plan, bag, Path())
    hw = settings[f"{NAMESPACE}/{HW_NODE}"]["ros__parameters"]
    hw.update(duration=0.0, ready_file="")  # run until stopped
    settings_file = Path(f"/tmp/dd2lm-launch-{time.time_ns()}.yaml")
    settings_file.write_text(yaml.safe_dump(settings))
    return [Node(package="dd2lm", executable=f"{name}_node", name=name, namespace=NAMESPACE,
                 parameters=[str(arm), str(config), str(settings_file)], output="screen",
                 on_exit=Shutdown() if name == HW_NODE else None)
            for name in plan.nodes]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("config", default_value="", description="stack parameter file"),
        DeclareLaunchArgument("arm", default_value="", description="arm parameter file"),
        DeclareLaunchArgument("rate_hz", default_value="", description="sample rate [Hz]"),
        DeclareLaunchArgument("lockstep", default_value="false", description="lockstep sim time"),
        DeclareLaunchArgument("bag", default_value="", description="bag directory"),
        OpaqueFunction(function=_nodes),
    ])
