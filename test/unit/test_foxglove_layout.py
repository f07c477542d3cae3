"""config/foxglove/dd2lm.json: a Foxglove layout whose panels read what a stack bag holds."""
import json
import re
from pathlib import Path

from dd2lm_control import interface

LAYOUT = Path(__file__).resolve().parents[2] / "config" / "foxglove" / "dd2lm.json"


def _panels(node):
    if isinstance(node, str):
        yield node
    else:
        yield from _panels(node["first"])
        yield from _panels(node["second"])


def test_the_layout_shows_the_arm_and_plots_positions_set_points_and_voltages():
    layout = json.loads(LAYOUT.read_text())
    panels = layout["configById"]
    assert set(_panels(layout["layout"])) == set(panels)
    three_d = [c for name, c in panels.items() if name.startswith("3D!")]
    [urdf] = [layer for c in three_d for layer in c["layers"].values() if layer["layerId"] == "foxglove.Urdf"]
    assert (urdf["sourceType"], urdf["topic"]) == ("topic", interface.topic_name(interface.ROBOT_DESCRIPTION))
    assert three_d[0]["followTf"] == "base"
    paths = [p["value"] for name, c in panels.items() if name.startswith("Plot!") for p in c["paths"]]
    recorded = {interface.topic_name(t) for t in interface.RECORDED}
    for p in paths:
        assert re.match(r"^(/[a-z0-9_]+)+\.", p) and p.split(".")[0] in recorded, p
    for topic in (interface.JOINT_STATES, interface.REFERENCE, interface.APPLIED_VOLTAGE,
                  interface.VOLTAGE_COMMAND):
        for joint in (0, 1):
            assert any(p.startswith(interface.topic_name(topic)) and p.endswith(f"[{joint}]") for p in paths)
