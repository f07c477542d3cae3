"""The dd2lm stack on a real ROS 2 install: ``ros2 launch dd2lm dd2lm.launch.py``.

Arguments: ``config`` (a stack file, default config/stack/computed_torque.yaml),
``arm`` (the arm's parameter file; default: the stack file's launcher.params_file, else
config/dd2lm.yaml), ``model`` (the arm's bond-graph model file; default: the stack file's
launcher.model_file, else the DD2lm's), ``rate_hz`` (default: the file's),
``lockstep`` (true/false), ``bag`` (directory; default runs/<time>), ``compose``
(true/false: the trajectory, observer and controller nodes in one process,
``dd2lm_composed``, on one executor; the hardware node and the recorder
stay apart), ``params_overlay`` (comma-separated parameter overlays for the
controller and observer, after those the stack file's launcher block names). The same
nodes and parameters as ``dd2lm stack`` (which this machine uses, having no
``ros2 launch``), from the same planning code; the run lasts until Ctrl-C,
and the stack shuts down when the hardware node exits.

The hardware node is a managed node (``LifecycleNode``): configured once its
process has started (it then waits for its readers to match before its
clock starts, as under ``dd2lm stack``), activated once configured, and
deactivated (0 V) when the launch shuts down, before the others stop.
"""
import time
from pathlib import Path

import yaml
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler, Shutdown
from launch.event_handlers import OnProcessStart, OnShutdown
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
from launch_ros.substitutions import FindPackageShare
from lifecycle_msgs.msg import Transition


def _transition(node, transition_id):
    return EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(node),
                                       transition_id=transition_id))


def _nodes(context):
    from dd2lm.stack.launcher import COMPOSED, MODEL_NODES, launcher_settings, make_plan
    from dd2lm_control.interface import HW_NODE, NAMESPACE

    share = Path(FindPackageShare("dd2lm").perform(context))
    arg = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    config = Path(arg("config") or share / "config" / "stack" / "computed_torque.yaml")
    rate = float(arg("rate_hz")) if arg("rate_hz") else None
    bag = Path(arg("bag") or f"runs/{time.strftime('%Y%m%d-%H%M%S')}")
    overlays = [f for f in arg("params_overlay").split(",") if f]
    plan = make_plan(config, 1.0, rate, bag, arg("lockstep").lower() == "true", overlays=overlays,
                     compose=arg("compose").lower() == "true", params_file=arg("arm") or None,
                     model_file=arg("model") or None)
    settings = launcher_settings(plan, bag, Path())
    hw = settings[f"{NAMESPACE}/{HW_NODE}"]["ros__parameters"]
    hw.update(duration=0.0, ready_file="", autostart=False)  # run until stopped; managed here
    settings_file = Path(f"/tmp/dd2lm-launch-{time.time_ns()}.yaml")
    settings_file.write_text(yaml.safe_dump(settings))

    def files_for(members):
        """The parameter files of a process running ``members``: the overlays for the model nodes."""
        overlays = map(str, plan.overlays) if set(members) & set(MODEL_NODES) else ()
        return [str(plan.params_file), str(config), *overlays, str(settings_file)]

    actions = []
    for name, members in plan.processes().items():
        if name == COMPOSED:  # no name=: a __node:= rename would apply to every node in it
            actions.append(Node(package="dd2lm", executable=COMPOSED, namespace=NAMESPACE,
                                arguments=["--nodes", ",".join(members)], parameters=files_for(members),
                                output="screen"))
            continue
        kind = LifecycleNode if name == HW_NODE else Node
        actions.append(kind(package="dd2lm", executable=f"{name}_node", name=name, namespace=NAMESPACE,
                            parameters=files_for([name]), output="screen",
                            on_exit=Shutdown() if name == HW_NODE else None))
    hw_node = actions[-1]
    return actions + [
        RegisterEventHandler(OnProcessStart(target_action=hw_node,
                                            on_start=[_transition(hw_node, Transition.TRANSITION_CONFIGURE)])),
        RegisterEventHandler(OnStateTransition(target_lifecycle_node=hw_node, start_state="configuring",
                                               goal_state="inactive",
                                               entities=[_transition(hw_node, Transition.TRANSITION_ACTIVATE)])),
        RegisterEventHandler(OnShutdown(on_shutdown=[_transition(hw_node, Transition.TRANSITION_DEACTIVATE)])),
    ]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("config", default_value="", description="stack parameter file"),
        DeclareLaunchArgument("arm", default_value="", description="arm parameter file"),
        DeclareLaunchArgument("model", default_value="", description="arm bond-graph model file"),
        DeclareLaunchArgument("rate_hz", default_value="", description="sample rate [Hz]"),
        DeclareLaunchArgument("lockstep", default_value="false", description="lockstep sim time"),
        DeclareLaunchArgument("bag", default_value="", description="bag directory"),
        DeclareLaunchArgument("compose", default_value="false",
                              description="trajectory, observer and controller in one process"),
        DeclareLaunchArgument("params_overlay", default_value="",
                              description="comma-separated parameter overlays of the controller and observer"),
        OpaqueFunction(function=_nodes),
    ])
