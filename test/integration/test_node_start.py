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
     "parameter 'computed_torque.kp' = [25.0, 5.0, 5.0] is invalid (length 3): must be one number or "
     "a list of 2, one per joint of the model"),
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


def test_help_prints_the_parameters_and_exits_0_without_starting_the_node():
    env = dict(os.environ, ROS_DOMAIN_ID="231")
    r = subprocess.run([sys.executable, "-m", "dd2lm.nodes.controller_node", "--help"],
                       capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("usage: dd2lm_controller_node [-h] [--ros-args")
    assert ("  controller: one of independent_joint, pd_velocity_ff, feedforward, computed_torque; "
            "default independent_joint, settable\n") in r.stdout
    assert "  computed_torque.kp: a list of numbers in [0, 1e+06] 1/s^2; default" in r.stdout
    assert "clock started" not in r.stdout + r.stderr


def test_an_unknown_p_parameter_fails_at_start_naming_it():
    env = dict(os.environ, ROS_DOMAIN_ID="231")
    r = subprocess.run([sys.executable, "-m", "dd2lm.nodes.hw_node", "--ros-args", "--params-file",
                        str(ARM), "-p", "command_timout:=0.01"],
                       capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert ("dd2lm_hw_node: error: /dd2lm/dd2lm_hw: unknown parameter 'command_timout' (given with -p); "
            "this node has: ") in r.stderr


def test_nodes_started_at_mismatched_rates_say_so(tmp_path):
    """The hardware node at 1000 Hz, controller and trajectory node started by hand at 250 Hz:
    each of the three warns in its log and on /diagnostics that its input comes at another
    period than its own."""
    import signal
    import time

    from fault_harness import LiveProbe, domain, values

    d = domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(d))
    stack = tmp_path / "stack.yaml"
    stack.write_text("/dd2lm/dd2lm_controller:\n  ros__parameters:\n    controller: pd_velocity_ff\n")
    runs = {"dd2lm.nodes.hw_node": ["-p", "autostart:=true"],  # (a managed node: no manager here)
            "dd2lm.nodes.controller_node": ["-p", "rate_hz:=250.0"],
            "dd2lm.nodes.trajectory_node": ["-p", "rate_hz:=250.0"]}
    procs, logs = {}, {}
    probe = LiveProbe(d)
    try:
        for module, extra in runs.items():
            logs[module] = tmp_path / f"{module}.log"
            with open(logs[module], "wb") as out:
                procs[module] = subprocess.Popen(
                    [sys.executable, "-m", module, "--ros-args", "--params-file", str(ARM),
                     "--params-file", str(stack), *extra],
                    stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        want = {"dd2lm_controller: inputs": "joint_states", "dd2lm_trajectory: inputs": "applied_voltage",
                "dd2lm_hw: sample clock": "voltage_command"}
        found = {}
        end = time.monotonic() + 120
        while set(found) != set(want) and time.monotonic() < end:
            for _, s in list(probe.diagnostics):
                stale = (s.level if isinstance(s.level, int) else ord(s.level)) == 3  # (start-up: an input not yet in)
                if s.name in want and not stale and want[s.name] in values(s).get("rate_mismatch", "").split(","):
                    found.setdefault(s.name, s)
            time.sleep(0.2)
        assert set(found) == set(want), ({n: values(s) for n, s in found.items()},
                                         {m: (p.poll(), logs[m].read_text()[-2000:])
                                          for m, p in procs.items()})
    finally:
        probe.close()
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs.values():
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
    levels = {n: s.level if isinstance(s.level, int) else ord(s.level) for n, s in found.items()}
    assert set(levels.values()) == {1}, levels  # WARN (rclpy's level is a byte)
    assert "but this node runs every 4 ms (250 Hz, rate_hz)" in found["dd2lm_controller: inputs"].message
    # the states come every 1 ms; a node that takes them at 250 Hz from a newest-only inbox
    # sees every k-th one or so (k = 1 to 3, and between on a host that stalls: 1.16 ms was
    # seen): clearly off its own 4 ms. A host on which the hardware clock overruns (skips
    # ticks: its /diagnostics say so) sends them at a multiple of 1 ms (5 ms was seen), and the
    # commands answering them come as they do: then only the lower bound holds.
    hw = values(found["dd2lm_hw: sample clock"])
    overran = bool(hw.get("overrun"))
    seen = float(values(found["dd2lm_controller: inputs"])["joint_states_period_ms"])
    assert 0.9 <= seen and (overran or seen <= 3.5), (seen, hw.get("overrun"))
    assert overran or abs(float(hw["voltage_command_period_ms"]) - 4.0) < 0.2, hw
    import re
    log = logs["dd2lm.nodes.controller_node"].read_text()
    # (the warning gives the period it first saw; the settled one is on /diagnostics, above)
    assert re.search(r"WARN.*joint_states comes every \d+(\.\d+)? ms \(\d+ Hz\) but this node runs every "
                     r"4 ms \(250 Hz, rate_hz\): give every node of the stack the same rate_hz", log), log
    assert re.search(r"WARN.*applied_voltage comes every \d+(\.\d+)? ms .* but this node runs every 4 ms",
                     logs["dd2lm.nodes.trajectory_node"].read_text())
    assert re.search(r"WARN.*voltage_command comes every 4(\.\d+)? ms .* but this node runs every 1 ms \(1000 Hz",
                     logs["dd2lm.nodes.hw_node"].read_text())
