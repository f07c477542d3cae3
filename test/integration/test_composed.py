"""The composed stack (``dd2lm stack --compose``): trajectory, observer and controller in one
process on one executor. Its lockstep bag equals the per-process stack's, sample for sample;
the composed process stops cleanly on SIGINT, every node closed and its messages flushed."""
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from dd2lm.stack.launcher import COMPOSED, claim_domain, make_plan, run_stack, stack_env
from dd2lm_control import interface
from dd2lm_control.bag import TYPESTORE
from dd2lm_control.interface import ns
from dd2lm_sim.params import DEFAULT_PARAMS_FILE

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "config" / "stack" / "computed_torque.yaml"  # all three composable nodes
DURATION = 1.0  # s of sim time
RATE = 1000.0
#: samples of a topic a recorder may miss on a loaded host (its own loss, not the stack's)
MISSED = 3
#: the control-path topics whose samples must agree
TOPICS = (interface.JOINT_STATES, interface.APPLIED_VOLTAGE, interface.VOLTAGE_COMMAND,
          interface.OBSERVED_JOINT_STATES, interface.REFERENCE)


def _values(topic: str, m) -> tuple[object, tuple]:
    """(key, values) of one message: its stamp (or label) and every number it carries."""
    if topic in (interface.JOINT_STATES, interface.OBSERVED_JOINT_STATES):
        return ns(m.header.stamp.sec, m.header.stamp.nanosec), (*m.position, *m.velocity)
    if topic == interface.REFERENCE:
        p = m.points[0]
        return (ns(m.header.stamp.sec, m.header.stamp.nanosec),
                (*p.positions, *p.velocities, *p.accelerations))
    return m.layout.dim[0].label, tuple(m.data)  # the label holds the tick and state stamps


def samples(bag: Path) -> dict[str, dict]:
    """Per control-path topic: key -> values of its samples (a lockstep start repeats its first
    sample: every copy must be equal)."""
    names = {interface.topic_name(t): t for t in TOPICS}
    out: dict[str, dict] = {t: {} for t in TOPICS}
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for conn, _, raw in reader.messages():
            topic = names.get(conn.topic)
            if topic is None:
                continue
            key, values = _values(topic, reader.deserialize(raw, conn.msgtype))
            assert out[topic].setdefault(key, values) == values, (topic, key)
    return out


def test_composed_lockstep_bag_equals_the_per_process_one(tmp_path):
    bags, results = {}, {}
    for compose in (False, True):
        bag = tmp_path / f"compose-{compose}" / "bag"
        plan = make_plan(CONFIG, DURATION, RATE, bag, lockstep=True, compose=compose)
        results[compose] = result = run_stack(plan)
        assert result.ok, "\n".join(result.failures)
        bags[compose] = samples(bag)
    # the composed run really ran composed: one process for the three nodes, exited 0 on SIGINT
    assert COMPOSED in results[True].exit_codes and results[True].exit_codes[COMPOSED] == 0
    assert not {interface.CONTROLLER_NODE, interface.OBSERVER_NODE} & set(results[True].exit_codes)
    ticks = int(round(DURATION * RATE)) + 1
    per_process, composed = bags[False], bags[True]
    for topic in TOPICS:
        # every sample in both bags, but for what a recorder on a loaded host missed (seen:
        # the first state): a handful at most, never a value that differs
        both = per_process[topic].keys() & composed[topic].keys()
        assert len(both) >= ticks - MISSED, (topic, len(both))
        assert len(per_process[topic].keys() ^ composed[topic].keys()) <= MISSED, topic
        a = np.array([per_process[topic][k] for k in sorted(both)])
        b = np.array([composed[topic][k] for k in sorted(both)])
        assert np.array_equal(a, b), f"{topic}: max difference {np.abs(a - b).max()}"


def _probe_seen(domain: int, names: set[str], timeout: float) -> tuple[set, set]:
    """Spin a reliable reader of ``config`` and ``/diagnostics`` until every node of ``names``
    has sent both (or ``timeout``); returns (nodes with a config, nodes with a diagnostic)."""
    import json

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import String

    from dd2lm.ros import qos

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node("dd2lm_compose_probe", namespace=interface.NAMESPACE, context=context)
    configs, diagnostics = set(), set()
    node.create_subscription(String, interface.CONFIG,
                             lambda m: configs.add(json.loads(m.data)["node"].rsplit("/", 1)[1]),
                             qos.profile(interface.config_qos(10)))  # three writers
    node.create_subscription(DiagnosticArray, interface.DIAGNOSTICS,
                             lambda m: diagnostics.update(s.name.split(":")[0] for s in m.status),
                             qos.profile(interface.diagnostics_qos()))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    end = time.monotonic() + timeout
    try:
        while not (names <= configs and names <= diagnostics) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return configs, diagnostics


def test_composed_process_stops_cleanly_on_sigint(tmp_path):
    """Alone on its domain (no hardware node: its inputs are stale), the composed process
    publishes each node's config and /diagnostics; on SIGINT it closes every node, flushes,
    and exits 0 within a few seconds."""
    domain, lock = claim_domain()
    names = {interface.TRAJECTORY_NODE, interface.OBSERVER_NODE, interface.CONTROLLER_NODE}
    cmd = [sys.executable, "-m", "dd2lm.nodes.composed", "--ros-args", "--params-file",
           str(DEFAULT_PARAMS_FILE), "--params-file", str(CONFIG)]
    log = tmp_path / "composed.log"
    try:
        with open(log, "wb") as out:
            proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=stack_env(domain),
                                    cwd=ROOT)
        try:
            configs, diagnostics = _probe_seen(domain, names, timeout=90.0)
            assert names <= configs and names <= diagnostics, (configs, diagnostics, log.read_text())
            assert proc.poll() is None, log.read_text()
            t0 = time.monotonic()
            proc.send_signal(signal.SIGINT)
            code = proc.wait(15.0)
            stopped = time.monotonic() - t0
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    finally:
        lock.close()
    text = log.read_text()
    assert code == 0, text
    assert stopped < 6.0, f"took {stopped:.1f} s to stop"  # 3 s of flush at most, then teardown
    for name in names:  # every node's close ran, after the spin loop
        assert f"[{interface.NAMESPACE.strip('/')}.{name}]: closed" in text, text
    assert "error" not in text.lower(), text
