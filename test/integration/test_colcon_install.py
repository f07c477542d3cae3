"""The install a ROS user does: ``colcon build`` of this package in a fresh workspace.

The sources (the checkout's files that git tracks or would add) are copied to
``<tmp>/src/dd2lm`` and built with colcon (PyPI colcon-common-extensions and
colcon-ros, ament_python); the install space must hold the five node
executables in ``lib/dd2lm``, ``share/dd2lm/package.xml``, the ament index
marker, the launch file, the configs, the Foxglove layout and the bond-graph
model file; its modules import from there (and find their data there, not in
the checkout); and the hardware node started from it with ``--ros-args``
publishes joint states.
"""
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fault_harness import domain

from dd2lm_control import interface

ROOT = Path(__file__).resolve().parents[2]
NODES = ("dd2lm_hw_node", "dd2lm_observer_node", "dd2lm_controller_node", "dd2lm_trajectory_node",
         "dd2lm_recorder_node", "dd2lm_composed")  # (the last: the composed stack's middle)
SITE = f"lib/python{sys.version_info.major}.{sys.version_info.minor}/site-packages"


def _sources() -> list[str]:
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout.split("\n")
    return [f for f in out if f and (ROOT / f).is_file()]


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    colcon = Path(sys.executable).parent / "colcon"
    if shutil.which("git") is None or not colcon.exists():
        pytest.fail("needs git and colcon (requirements/lock.txt: colcon-common-extensions, colcon-ros)")
    ws = tmp_path_factory.mktemp("colcon_ws")
    src = ws / "src" / "dd2lm"
    for f in _sources():
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, src / f)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([str(colcon), "build", "--merge-install", "--base-paths", "src",
                        "--event-handlers", "console_direct-"], cwd=ws, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "Summary: 1 package finished" in r.stdout, r.stdout
    return ws / "install"


def install_env(prefix: Path, **extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(PYTHONPATH=str(prefix / SITE), AMENT_PREFIX_PATH=str(prefix), **extra)
    return env


def test_the_install_space_has_the_executables_package_files_and_data(install):
    for name in NODES:
        exe = install / "lib" / "dd2lm" / name
        assert exe.is_file() and os.access(exe, os.X_OK), exe
    share = install / "share" / "dd2lm"
    assert (share / "package.xml").read_text() == (ROOT / "package.xml").read_text()
    assert (install / "share" / "ament_index" / "resource_index" / "packages" / "dd2lm").is_file()
    assert (share / "launch" / "dd2lm.launch.py").read_text() == (ROOT / "launch" / "dd2lm.launch.py").read_text()
    for rel in ("config/dd2lm.yaml", "config/models/dd2lm.yaml", "config/foxglove/dd2lm.json",
                *(f"config/stack/{p.name}" for p in (ROOT / "config" / "stack").glob("*.yaml")),
                *(f"config/identified/{p.name}" for p in (ROOT / "config" / "identified").glob("*.yaml"))):
        assert (share / rel).read_bytes() == (ROOT / rel).read_bytes(), rel


def test_the_installed_modules_import_from_the_install_space_and_find_their_data_there(install, tmp_path):
    code = ("import dd2lm, dd2lm_sim, dd2lm_hw, dd2lm_control, dd2lm.nodes.hw_node, dd2lm.stack.launcher\n"
            "from dd2lm_sim.params import DEFAULT_PARAMS_FILE\n"
            "from dd2lm_sim.bondgraph.model import DEFAULT_MODEL_FILE\n"
            "for m in (dd2lm, dd2lm_sim, dd2lm_hw, dd2lm_control): print(m.__file__)\n"
            "print(DEFAULT_PARAMS_FILE); print(DEFAULT_MODEL_FILE)\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=install_env(install),
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.split()
    for line in lines[:4]:
        assert Path(line).is_relative_to(install / SITE), line
    assert lines[4:] == [str(install / "share" / "dd2lm" / "config" / "dd2lm.yaml"),
                         str(install / "share" / "dd2lm" / "config" / "models" / "dd2lm.yaml")]


def test_a_node_started_from_the_install_space_publishes_joint_states(install, tmp_path):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from dd2lm.ros import qos

    d = domain()
    log = open(tmp_path / "hw.log", "wb")
    proc = subprocess.Popen([str(install / "lib" / "dd2lm" / "dd2lm_hw_node"), "--ros-args",
                             "-p", "autostart:=true", "-p", "rate_hz:=100.0", "-p", "rt_priority:=0"],
                            cwd=tmp_path, env=install_env(install, ROS_DOMAIN_ID=str(d)),
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=d)
    node = rclpy.create_node("dd2lm_install_probe", namespace=interface.NAMESPACE, context=context)
    stamps = []
    node.create_subscription(JointState, interface.JOINT_STATES,
                             lambda m: stamps.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec),
                             qos.profile(interface.recorder_qos()))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        end = time.monotonic() + 60
        while len(stamps) < 20 and time.monotonic() < end and proc.poll() is None:
            executor.spin_once(timeout_sec=0.05)
        assert len(stamps) >= 20, (tmp_path / "hw.log").read_text()
        assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        code = proc.wait(30)
        log.close()
    assert code == 0, (tmp_path / "hw.log").read_text()
