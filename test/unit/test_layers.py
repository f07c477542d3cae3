"""The packages are layers: each module imports only from its own layer and those below it,
and nothing below the ROS layer imports ROS (docs/architecture.md)."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: Bottom to top; a module may import its own layer and any layer before it.
LAYERS = ("dd2lm_sim", "dd2lm_hw", "dd2lm_control", "dd2lm.ros", "dd2lm.nodes", "dd2lm.stack",
          "dd2lm.cli")
#: The first layer allowed to import ROS client libraries and message packages.
ROS_FROM = LAYERS.index("dd2lm.ros")
ROS_PACKAGES = {"rclpy", "rcl_interfaces", "rosgraph_msgs", "builtin_interfaces", "std_msgs",
                "sensor_msgs", "trajectory_msgs", "diagnostic_msgs", "lifecycle_msgs",
                "launch", "launch_ros"}


def layer_of(module: str) -> int | None:
    """Index in LAYERS of a dotted module name, None for a third-party or stdlib module."""
    best = None
    for i, name in enumerate(LAYERS):
        if module == name or module.startswith(name + "."):
            best = i  # the longest prefix wins: dd2lm.ros before a bare dd2lm
    if best is None and (module == "dd2lm" or module.startswith("dd2lm.")):
        return len(LAYERS)  # the dd2lm package itself or an unlisted part of it: top
    return best


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path):
    """Every module ``path`` imports (function-level imports too), relative ones resolved."""
    package = module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            yield ".".join(base + ([node.module] if node.module else []))


def modules():
    for top in ("dd2lm_sim", "dd2lm_hw", "dd2lm_control", "dd2lm"):
        yield from sorted((ROOT / top).rglob("*.py"))


def test_every_package_module_sits_in_a_layer():
    orphans = [module_name(p) for p in modules() if layer_of(module_name(p)) == len(LAYERS)
               and module_name(p) != "dd2lm"]
    assert not orphans, f"modules outside every layer of LAYERS: {orphans}"


@pytest.mark.parametrize("path", list(modules()), ids=lambda p: module_name(p))
def test_no_upward_import_and_no_ros_below_the_ros_layer(path):
    mine = layer_of(module_name(path))
    for name in imports(path):
        theirs = layer_of(name)
        assert theirs is None or theirs <= mine, \
            f"{module_name(path)} ({LAYERS[mine]}) imports {name}, a higher layer"
        if mine < ROS_FROM:
            assert name.split(".")[0] not in ROS_PACKAGES, \
                f"{module_name(path)} ({LAYERS[mine]}) imports {name}: ROS below {LAYERS[ROS_FROM]}"


def test_the_layer_check_catches_an_upward_import(tmp_path):
    """The check itself: an import of the ROS layer from the simulator is found."""
    src = ROOT / "dd2lm_sim" / "_probe_upward.py"
    src.write_text("def f():\n    from dd2lm.ros import wire\n")
    try:
        with pytest.raises(AssertionError, match="a higher layer"):
            test_no_upward_import_and_no_ros_below_the_ros_layer(src)
    finally:
        src.unlink()
