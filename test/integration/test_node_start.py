"""Nodes started with bad parameter files or values exit with status 2, naming the parameter."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from dd2lm_control import interface

ROOT = Path(__file__).resolve().parents[2]
ARM = ROOT / "config" / "dd2lm.yaml"


def run_node(module, *files, timeout=60):
    env = dict(os.environ, ROS_DOMAIN_ID="231")
    cmd = [sys.executable, "-m", module, "--ros-args"]
    for f in files:
        cmd += ["--params-file", str(f)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)


@pytest.mark.parametrize("module, block, text, expected", [
    ("dd2lm.nodes.controller_node", interface.CONTROLLER_NODE, "controller: bogus",
     "/dd2lm/dd2lm_controller: parameter 'controller' = 'bogus' is invalid (unknown name): must be one of "
     "independent_joint, pd_velocity_ff, feedforward, computed_torque (control law; "),
    ("dd2lm.nodes.controller_node", interface.CONTROLLER_NODE, "computed_torque:\n      kp: [25, 5, 5]",
     "parameter 'computed_torque.kp' = [25, 5, 5] is invalid (length 3): must be a list of 2"),
    ("dd2lm.nodes.controller_node", interface.CONTROLLER_NODE, "computed_torque:\n      kp: [25, x]",
     "bad.yaml'. Error: Sequence should be of same type"),
    ("dd2lm.nodes.hw_node", interface.HW_NODE, "rate_hz: -5.0",
     "/dd2lm/dd2lm_hw: parameter 'rate_hz' = -5.0 is invalid (out of range): must be a number in "
     "[1, 10000] Hz (sample rate of the hardware node's clock)"),
    ("dd2lm.nodes.hw_node", interface.HW_NODE, "command_timout: 0.01", "unknown parameter 'command_timout'"),
    # (the backend opens at configure: with autostart a node that cannot configure exits)
    ("dd2lm.nodes.hw_node", interface.HW_NODE,
     "backend: comedi\n    autostart: true\n    comedi_device: /dev/nonexistent_comedi",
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
    r = run_node("dd2lm.nodes.observer_node", f)
    assert r.returncode == 2 and "motor.ra_1" in r.stderr, r.stderr


# --- the same values through a real node start ----------------------------------------------
@pytest.mark.parametrize("key, text", [
    ("sim_seed", ".nan"),        # NaN for an integer
    ("rate_hz", ".inf"),
    ("joint_min", "low"),
    ("backend", "[1, 2]"),
])
def test_node_started_with_a_bad_value_exits_2_naming_it(tmp_path, key, text):
    f = tmp_path / "bad.yaml"
    f.write_text(f"/dd2lm/dd2lm_hw:\n  ros__parameters:\n    {key}: {text}\n")
    env = dict(os.environ, ROS_DOMAIN_ID="97")
    proc = subprocess.run([sys.executable, "-m", "dd2lm.nodes.hw_node", "--ros-args", "--params-file",
                           str(ROOT / "config" / "dd2lm.yaml"), "--params-file", str(f)],
                          capture_output=True, text=True, timeout=120, env=env)
    err = [line for line in (proc.stderr + proc.stdout).splitlines() if line.strip()]
    assert proc.returncode == 2, (proc.returncode, err)
    assert "Traceback" not in proc.stderr and len(err) == 1, err
    assert key in err[0], err[0]
