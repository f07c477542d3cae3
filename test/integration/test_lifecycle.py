"""The hardware node as a managed (lifecycle) node, driven through its standard services.

The node runs alone (simulated arm, real time at 100 Hz, no autostart); a probe
participant publishes a command answering the newest state every 5 ms all the
time, and walks the node through unconfigured -> inactive -> active -> inactive
-> unconfigured -> inactive -> finalized with ``/dd2lm/dd2lm_hw/change_state``,
reading ``get_state`` after each step: nothing comes out unconfigured,
inactive publishes joint states at 0 V, only active applies the commands,
and deactivate gives 0 V within 3 periods.
"""
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from fault_harness import domain

from dd2lm_control import interface
from dd2lm_control.interface import format_label, parse_label, stamp_field

ROOT = Path(__file__).resolve().parents[2]
RATE = 100.0
T_NS = int(1e9 / RATE)
VOLTS = (3.0, -2.0)


def _resolution() -> np.ndarray:
    """Per motor [V]: one DAC step through the amplifier plus one monitor ADC step."""
    from dd2lm_sim.params import load_params

    p = load_params()
    dac = 2 * p.daq.dac_range / 2 ** p.daq.dac_bits * p.amplifier.gain
    monitor = 2 * np.array(p.daq.adc_range) / 2 ** p.daq.adc_bits / np.array(p.sensors.vmon_divider)
    return dac + monitor
HW = f"{interface.NAMESPACE}/{interface.HW_NODE}"


class Probe:
    """Lifecycle clients, a command publisher answering the newest state, and recorders of
    ``joint_states`` and ``applied_voltage`` (arrival wall time [ns], stamp or label)."""

    def __init__(self, domain_id: int):
        import rclpy
        from lifecycle_msgs.srv import ChangeState, GetState
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from dd2lm.ros import qos

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("dd2lm_lifecycle_probe", namespace="/dd2lm", context=self.context)
        self.change = self.node.create_client(ChangeState, f"{HW}/change_state")
        self.get = self.node.create_client(GetState, f"{HW}/get_state")
        self.states: list[tuple[int, int]] = []
        self.applied: list[tuple[int, dict, np.ndarray]] = []
        self.lock = threading.Lock()
        profile = qos.profile(interface.recorder_qos())
        self.node.create_subscription(JointState, interface.JOINT_STATES, self._state, profile)
        self.node.create_subscription(Float64MultiArray, interface.APPLIED_VOLTAGE, self._applied, profile)
        self.pub = self.node.create_publisher(Float64MultiArray, interface.VOLTAGE_COMMAND,
                                              qos.profile(interface.publisher_qos()))
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.sent = 0
        self._stop = False
        self._spin = threading.Thread(target=self._spin_loop, daemon=True)
        self._spin.start()
        self._cmd = threading.Thread(target=self._command_loop, daemon=True)
        self._cmd.start()

    def _spin_loop(self):
        while not self._stop:
            self.executor.spin_once(timeout_sec=0.02)

    def _command_loop(self):
        from std_msgs.msg import Float64MultiArray, MultiArrayDimension
        while not self._stop:
            with self.lock:
                stamp = self.states[-1][1] if self.states else 0
            msg = Float64MultiArray(data=list(VOLTS))
            msg.layout.dim = [MultiArrayDimension(label=format_label(state_stamp_ns=stamp), size=2, stride=2)]
            self.pub.publish(msg)
            self.sent += 1
            time.sleep(0.005)

    def _state(self, msg):
        with self.lock:
            self.states.append((time.time_ns(), msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec))

    def _applied(self, msg):
        with self.lock:
            self.applied.append((time.time_ns(), parse_label(msg.layout.dim[0].label), np.array(msg.data)))

    def _call(self, client, request, timeout=60.0):
        assert client.wait_for_service(timeout_sec=timeout), f"{client.srv_name} does not answer"
        future = client.call_async(request)
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end:
            time.sleep(0.005)
        assert future.done(), f"{client.srv_name}: no response within {timeout} s"
        return future.result()

    def state(self) -> str:
        from lifecycle_msgs.srv import GetState
        return self._call(self.get, GetState.Request()).current_state.label

    def transition(self, label: str) -> bool:
        from lifecycle_msgs.srv import ChangeState
        request = ChangeState.Request()
        request.transition.label = label
        return self._call(self.change, request).success

    def since(self, t_ns: int):
        """(states, applied) that arrived after wall time ``t_ns``."""
        with self.lock:
            return ([s for s in self.states if s[0] > t_ns], [a for a in self.applied if a[0] > t_ns])

    def close(self):
        self._stop = True
        self._cmd.join(2)
        self._spin.join(2)
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def wait_for(predicate, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.02)
    return False


@pytest.fixture
def hw_node(tmp_path):
    d = domain()
    params = tmp_path / "hw.yaml"
    params.write_text(f"{HW}:\n  ros__parameters:\n    rate_hz: {RATE}\n    rt_priority: 0\n"
                      "    diagnostics_period: 0.2\n")
    env = dict(os.environ, ROS_DOMAIN_ID=str(d))
    log = open(tmp_path / "hw.log", "wb")
    proc = subprocess.Popen([sys.executable, "-m", "dd2lm.nodes.hw_node", "--ros-args", "--params-file",
                             str(ROOT / "config" / "dd2lm.yaml"), "--params-file", str(params)],
                            stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    probe = Probe(d)
    try:
        yield proc, probe, tmp_path / "hw.log"
    finally:
        probe.close()
        if proc.poll() is None:
            proc.kill()
        proc.wait(10)
        log.close()


def test_lifecycle_states_only_active_applies_commands_and_deactivate_gives_0v(hw_node):
    proc, probe, log = hw_node
    assert probe.state() == "unconfigured"
    time.sleep(0.5)
    states, applied = probe.since(0)
    assert probe.sent > 20 and not states and not applied, "unconfigured: no output at all"

    assert probe.transition("configure") and probe.state() == "inactive"
    t = time.time_ns()
    assert wait_for(lambda: len(probe.since(t)[1]) >= 30), log.read_text()
    states, applied = probe.since(t)
    assert states, "inactive: joint states are published"
    assert {a[1]["mode"] for a in applied} == {"inactive"}
    assert all(np.all(a[2] == 0.0) for a in applied), "inactive: 0 V whatever the commands say"

    assert probe.transition("activate") and probe.state() == "active"
    t = time.time_ns()
    assert wait_for(lambda: sum(a[1]["mode"] == "command" for a in probe.since(t)[1]) >= 30)
    commanded = [a for a in probe.since(t)[1] if a[1]["mode"] == "command"]
    # applied_voltage is the monitors' reading: the command within the DAC's and the monitor ADC's steps
    assert all(np.all(np.abs(a[2] - VOLTS) <= _resolution()) for a in commanded), "active: the commands are applied"

    t_request = time.time_ns()
    assert probe.transition("deactivate") and probe.state() == "inactive"
    assert wait_for(lambda: len(probe.since(t_request)[1]) >= 10)
    after = [(stamp_field(a[1], "tick_ns"), a[1]["mode"], a[2]) for a in probe.since(t_request)[1]]
    late = [(tick, mode, v) for tick, mode, v in after if tick > t_request + 3 * T_NS]
    assert late and all(m == "inactive" and np.all(v == 0.0) for _, m, v in late), after[:5]
    print(f"deactivate: {sum(np.any(v != 0) for _, _, v in after)} tick(s) with volts after the request")

    assert probe.transition("cleanup") and probe.state() == "unconfigured"
    time.sleep(0.3)
    t = time.time_ns()
    time.sleep(0.5)
    assert probe.since(t) == ([], []), "unconfigured again: nothing published"
    assert probe.transition("configure") and probe.state() == "inactive", "configure again reopens"
    t = time.time_ns()
    assert wait_for(lambda: len(probe.since(t)[0]) >= 5)

    assert probe.transition("shutdown")
    assert proc.wait(20) == 0, log.read_text()
    last = probe.applied[-1]
    assert last[1]["mode"] == "shutdown" and np.all(last[2] == 0.0)
    assert "Traceback" not in log.read_text()
