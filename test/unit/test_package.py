"""package.xml declares what the code needs, and the license it names ships with it."""
import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("dd2lm", "dd2lm_sim", "dd2lm_hw", "dd2lm_control")
#: third-party top-level module -> its rosdep key
ROSDEP = {"numpy": "python3-numpy", "scipy": "python3-scipy", "sympy": "python3-sympy", "yaml": "python3-yaml",
          "matplotlib": "python3-matplotlib", "PIL": "python3-matplotlib",  # Pillow comes with matplotlib
          "pinocchio": "pinocchio", "rosbags": "python3-rosbags-pip", "graphviz": "python3-graphviz",
          "rclpy": "rclpy", "builtin_interfaces": "builtin_interfaces", "std_msgs": "std_msgs",
          "sensor_msgs": "sensor_msgs", "trajectory_msgs": "trajectory_msgs",
          "diagnostic_msgs": "diagnostic_msgs", "rosgraph_msgs": "rosgraph_msgs",
          "rcl_interfaces": "rcl_interfaces", "launch": "launch", "launch_ros": "launch_ros"}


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
