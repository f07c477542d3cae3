"""The ROS package as a ROS user gets it: package.xml against the code's imports (ROS and
third-party), the license it names, and the launch
file's description, evaluated with stand-ins of the launch and launch_ros classes it uses
(this machine has no ros2 launch), so a broken launch file fails here."""
import ast
import importlib.metadata
import re
import sys
import types
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from dd2lm_control import interface

ROOT = Path(__file__).resolve().parents[2]
CODE = [p for top in ("dd2lm", "dd2lm_sim", "dd2lm_hw", "dd2lm_control", "launch")
        for p in sorted((ROOT / top).rglob("*.py"))]
#: ROS Python packages with no wheel here (the launch system), known by name.
ROS_WITHOUT_WHEEL = {"launch", "launch_ros"}
MESSAGE_TYPE = re.compile(r"""["']([a-z][a-z0-9_]*)/(?:msg|srv|action)/[A-Z]\w*["']""")


def imported_tops(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            out.add(node.module.split(".")[0])
    return out


def ros_packages_used() -> dict[str, set[str]]:
    """ROS package -> the files that import it or name one of its message types."""
    dists = importlib.metadata.packages_distributions()
    used: dict[str, set[str]] = {}
    for path in CODE:
        names = {m for m in imported_tops(path)
                 if m in ROS_WITHOUT_WHEEL or any(d.lower().startswith("ros-") for d in dists.get(m, ()))}
        names |= {m for m in MESSAGE_TYPE.findall(path.read_text())  # (not a docstring's 'pkg/msg/Name')
                  if m.endswith(("_msgs", "_interfaces")) or m in dists}
        for name in names:
            used.setdefault(name, set()).add(str(path.relative_to(ROOT)))
    return used


def declared() -> set[str]:
    root = ET.parse(ROOT / "package.xml").getroot()
    return {e.text.strip() for e in root if e.tag in ("depend", "exec_depend", "build_depend")}


def test_package_xml_declares_every_ros_package_the_code_uses():
    used = ros_packages_used()
    # (the check sees what it must: rclpy, messages by import and by type name, the launch system)
    assert {"rclpy", "std_msgs", "lifecycle_msgs", "tf2_msgs", "launch_ros"} <= set(used), sorted(used)
    missing = {name: sorted(files) for name, files in used.items() if name not in declared()}
    assert not missing, f"package.xml lacks exec_depend for {missing}"


# --- the launch file, evaluated with stand-ins ------------------------------------------------
class Action:
    """Stand-in of a launch action or event: keeps its arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


def _stand_ins(share: Path) -> dict[str, types.ModuleType]:
    def module(name, **attrs):
        m = types.ModuleType(name)
        m.__dict__.update(attrs)
        return m

    def cls(name):
        return type(name, (Action,), {})

    class LaunchConfiguration(Action):
        def perform(self, context):
            return context[self.args[0]]

    class FindPackageShare(Action):
        def perform(self, context):
            assert self.args == ("dd2lm",)
            return str(share)

    return {
        "launch": module("launch", LaunchDescription=cls("LaunchDescription")),
        "launch.actions": module("launch.actions", **{n: cls(n) for n in (
            "DeclareLaunchArgument", "EmitEvent", "OpaqueFunction", "RegisterEventHandler", "Shutdown")}),
        "launch.event_handlers": module("launch.event_handlers", OnProcessStart=cls("OnProcessStart"),
                                        OnShutdown=cls("OnShutdown")),
        "launch.events": module("launch.events", matches_action=lambda action: ("matches", action)),
        "launch.substitutions": module("launch.substitutions", LaunchConfiguration=LaunchConfiguration),
        "launch_ros": module("launch_ros"),
        "launch_ros.actions": module("launch_ros.actions", Node=cls("Node"), LifecycleNode=cls("LifecycleNode")),
        "launch_ros.event_handlers": module("launch_ros.event_handlers", OnStateTransition=cls("OnStateTransition")),
        "launch_ros.events": module("launch_ros.events"),
        "launch_ros.events.lifecycle": module("launch_ros.events.lifecycle", ChangeState=cls("ChangeState")),
        "launch_ros.substitutions": module("launch_ros.substitutions", FindPackageShare=FindPackageShare),
    }


def evaluate_launch_file(monkeypatch, arguments: dict) -> tuple[dict, list]:
    """The launch file's description: its declared arguments' defaults and the actions its
    OpaqueFunction builds for ``arguments`` (the rest at their defaults)."""
    for name, mod in _stand_ins(ROOT).items():
        monkeypatch.setitem(sys.modules, name, mod)
    namespace: dict = {"__file__": str(ROOT / "launch" / "dd2lm.launch.py"), "__name__": "dd2lm_launch"}
    exec(compile((ROOT / "launch" / "dd2lm.launch.py").read_text(), "dd2lm.launch.py", "exec"), namespace)
    description = namespace["generate_launch_description"]()
    [entities] = description.args
    defaults = {a.args[0]: a.kwargs["default_value"] for a in entities
                if type(a).__name__ == "DeclareLaunchArgument"}
    [opaque] = [a for a in entities if type(a).__name__ == "OpaqueFunction"]
    return defaults, opaque.kwargs["function"]({**defaults, **arguments})


def _transition_of(emit) -> int:
    event = emit.kwargs["event"]
    assert type(event).__name__ == "ChangeState"
    return event.kwargs["transition_id"]


@pytest.mark.parametrize("config, lockstep, compose", [("computed_torque", "true", "false"),
                                                     ("pd_velocity_ff", "false", "false"),
                                                     ("computed_torque", "false", "true"),
                                                     ("pd_velocity_ff", "true", "true"),
                                                     ("computed_torque_friction", "true", "false"),
                                                     ("computed_torque_friction", "false", "true")])
def test_launch_file_declares_the_nodes_parameter_files_and_lifecycle_transitions(monkeypatch, tmp_path,
                                                                                  config, lockstep, compose):
    from lifecycle_msgs.msg import Transition

    from dd2lm.stack.launcher import COMPOSABLE, COMPOSED, MODEL_NODES, make_plan

    defaults, actions = evaluate_launch_file(monkeypatch, {
        "config": str(ROOT / "config" / "stack" / f"{config}.yaml"), "lockstep": lockstep,
        "bag": str(tmp_path / "bag"), "compose": compose})
    assert set(defaults) == {"config", "arm", "model", "rate_hz", "lockstep", "bag", "compose",
                             "params_overlay"}
    assert defaults["compose"] == "false"
    nodes = [a for a in actions if type(a).__name__ in ("Node", "LifecycleNode")]
    plan = make_plan(ROOT / "config" / "stack" / f"{config}.yaml", 1.0, lockstep=lockstep == "true")
    composed = [n for n in nodes if n.kwargs["executable"] == COMPOSED]
    if compose == "true":  # one process for the trajectory (observer) and controller nodes
        [process] = composed
        k = process.kwargs
        assert "name" not in k  # a __node:= rename would rename every node in the process
        assert (k["package"], k["namespace"]) == ("dd2lm", interface.NAMESPACE)
        assert (ROOT / "setup.py").read_text().count(f'"{COMPOSED} = dd2lm.nodes.composed:main"') == 1
        members = [n for n in plan.nodes if n in COMPOSABLE]
        assert k["arguments"] == ["--nodes", ",".join(members)]
        assert (interface.OBSERVER_NODE in members) is config.startswith("computed_torque")
        assert [n.kwargs["name"] for n in nodes if n is not process] == [
            n for n in plan.nodes if n not in COMPOSABLE]
        assert nodes.index(process) == 1  # where the trajectory node starts per process
    else:
        assert not composed
        assert [n.kwargs["name"] for n in nodes] == plan.nodes
    for node in nodes:
        k = node.kwargs
        assert (k["package"], k["namespace"]) == ("dd2lm", interface.NAMESPACE)
        assert k.get("remappings") is None  # the topics are the interface's own names
        arm, stack, *overlays, settings = map(Path, k["parameters"])
        assert arm == ROOT / "config" / "dd2lm.yaml" and stack.name == f"{config}.yaml"
        members = [k["name"]] if node not in composed else k["arguments"][1].split(",")
        # the stack file's overlays go to the model nodes only (computed_torque_friction's identified friction)
        model = bool(set(members) & set(MODEL_NODES))
        assert overlays == (plan.overlays if model else [])
        assert bool(overlays) is (config == "computed_torque_friction" and model)
        doc = yaml.safe_load(settings.read_text())
        for name in members:
            block = doc[f"{interface.NAMESPACE}/{name}"]["ros__parameters"]
            assert block["lockstep"] is (lockstep == "true")
        if node in composed:
            continue
        assert (ROOT / "setup.py").read_text().count(f'"{k["executable"]} = dd2lm.nodes.') == 1
        managed = k["name"] == interface.HW_NODE
        assert (type(node).__name__ == "LifecycleNode") is managed
        if managed:
            assert block["autostart"] is False and block["duration"] == 0.0
            assert type(k["on_exit"]).__name__ == "Shutdown"
    hw = nodes[-1]
    handlers = [a.args[0] for a in actions if type(a).__name__ == "RegisterEventHandler"]
    by_kind = {type(h).__name__: h for h in handlers}
    assert set(by_kind) == {"OnProcessStart", "OnStateTransition", "OnShutdown"}
    start = by_kind["OnProcessStart"]
    assert start.kwargs["target_action"] is hw
    [configure] = start.kwargs["on_start"]
    assert _transition_of(configure) == Transition.TRANSITION_CONFIGURE
    assert configure.kwargs["event"].kwargs["lifecycle_node_matcher"] == ("matches", hw)
    configured = by_kind["OnStateTransition"]
    assert configured.kwargs["target_lifecycle_node"] is hw
    assert (configured.kwargs["start_state"], configured.kwargs["goal_state"]) == ("configuring", "inactive")
    assert [_transition_of(e) for e in configured.kwargs["entities"]] == [Transition.TRANSITION_ACTIVATE]
    assert [_transition_of(e) for e in by_kind["OnShutdown"].kwargs["on_shutdown"]] == [Transition.TRANSITION_DEACTIVATE]


# --- third-party dependencies and the license -------------------------------------------------
PACKAGES = ("dd2lm", "dd2lm_sim", "dd2lm_hw", "dd2lm_control")
#: third-party top-level module -> its rosdep key
ROSDEP = {"numpy": "python3-numpy", "scipy": "python3-scipy", "sympy": "python3-sympy", "yaml": "python3-yaml",
          "matplotlib": "python3-matplotlib", "PIL": "python3-matplotlib",  # Pillow comes with matplotlib
          "pinocchio": "pinocchio", "rosbags": "python3-rosbags-pip", "graphviz": "python3-graphviz",
          "rclpy": "rclpy", "builtin_interfaces": "builtin_interfaces", "std_msgs": "std_msgs",
          "sensor_msgs": "sensor_msgs", "trajectory_msgs": "trajectory_msgs",
          "diagnostic_msgs": "diagnostic_msgs", "rosgraph_msgs": "rosgraph_msgs",
          "rcl_interfaces": "rcl_interfaces", "lifecycle_msgs": "lifecycle_msgs", "tf2_msgs": "tf2_msgs",
          "launch": "launch", "launch_ros": "launch_ros"}


def _third_party_imports() -> dict[str, set[str]]:
    """Top-level modules imported by the package's code (function-level too) -> the files."""
    out: dict[str, set[str]] = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    top = name.split(".")[0]
                    if top not in sys.stdlib_module_names and top not in PACKAGES:
                        out.setdefault(top, set()).add(str(path.relative_to(ROOT)))
    return out


def test_every_third_party_import_is_declared():
    declared = {e.text for e in ET.parse(ROOT / "package.xml").getroot()
                if e.tag in ("exec_depend", "depend", "build_depend")}
    imports = _third_party_imports()
    assert "graphviz" in imports          # bondgraph/draw.py
    unknown = {m: files for m, files in imports.items() if m not in ROSDEP}
    assert not unknown, f"add these imports to ROSDEP and package.xml: {unknown}"
    missing = {ROSDEP[m]: sorted(f) for m, f in imports.items() if ROSDEP[m] not in declared}
    assert not missing, f"package.xml lacks: {missing}"


def test_the_declared_license_ships():
    root = ET.parse(ROOT / "package.xml").getroot()
    assert root.find("license").text == "Apache-2.0"
    text = (ROOT / "LICENSE").read_text()
    assert "Apache License" in text and "Version 2.0, January 2004" in text
    assert "END OF TERMS AND CONDITIONS" in text and "9. Accepting Warranty or Additional Liability." in text
