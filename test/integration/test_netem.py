"""The stack split over two network namespaces joined by a lossy, delayed veth link.

"Host" A (namespace dd2lm-a, 10.231.0.1) runs the hardware node and the
recorder; "host" B (dd2lm-b, 10.231.0.2) runs the trajectory, observer and
controller nodes. ``tc netem`` on both ends adds 5 ms ± 2 ms delay and 10 %
loss. DDS discovers across the link (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
with static peers, UDP only so Fast DDS cannot short-cut through shared
memory). The hardware node's fail-safe must hold (every output finite and
within ±24 V, 0 V on lost commands), the deadline misses must be reported,
nothing may crash, and the bag (written on host A) must hold every tick.
The same split also runs over the clean link (no netem), so the two-host
set-up is tested on kernels without ``sch_netem``; the impaired case is
skipped there with the kernel's reason, as it is where namespaces are not
permitted.
"""
import shutil
import subprocess
import uuid

import numpy as np
import pytest
from fault_harness import (
    PrefixedStack,
    applied_ticks,
    domain,
    read_bag,
    stack_file,
    statuses,
    values,
)

from dd2lm.stack.launcher import make_plan
from dd2lm_control import interface

RATE = 250.0
A, B = "10.231.0.1", "10.231.0.2"


def _ip(*args, check=True):
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check)


@pytest.fixture(params=["clean", "netem"])
def two_hosts(request):
    if shutil.which("ip") is None or shutil.which("tc") is None:
        pytest.skip("needs iproute2 (ip, tc)")
    tag = uuid.uuid4().hex[:6]
    ns = (f"dd2lm-a-{tag}", f"dd2lm-b-{tag}")
    if _ip("netns", "add", ns[0], check=False).returncode != 0:
        pytest.skip("network namespaces are not permitted here (ip netns add failed)")
    try:
        _ip("netns", "add", ns[1])
        va, vb = f"va{tag}", f"vb{tag}"
        _ip("link", "add", va, "netns", ns[0], "type", "veth", "peer", "name", vb, "netns", ns[1])
        for n, dev, addr in ((ns[0], va, A), (ns[1], vb, B)):
            _ip("-n", n, "addr", "add", f"{addr}/24", "dev", dev)
            _ip("-n", n, "link", "set", dev, "up")
            _ip("-n", n, "link", "set", "lo", "up")
            _ip("-n", n, "route", "add", "224.0.0.0/4", "dev", dev)
            if request.param == "clean":
                continue
            tc = subprocess.run(["ip", "netns", "exec", n, "tc", "qdisc", "add", "dev", dev, "root",
                                 "netem", "delay", "5ms", "2ms", "loss", "10%"],
                                capture_output=True, text=True)
            if tc.returncode != 0:
                pytest.skip(f"tc netem is not available on this kernel: {tc.stderr.strip()}")
        yield ns, request.param == "netem"
    finally:
        for n in ns:
            _ip("netns", "del", n, check=False)


def test_stack_over_a_lossy_delayed_link(tmp_path, two_hosts):
    (ns_a, ns_b), impaired = two_hosts
    config = stack_file(tmp_path, "observer_pd")
    plan = make_plan(config, 4.0, RATE, tmp_path / "bag", domain_id=domain())
    plan.run_dir = tmp_path / "run"
    on_a = ["ip", "netns", "exec", ns_a]
    on_b = ["ip", "netns", "exec", ns_b]
    prefixes = {interface.HW_NODE: on_a, interface.RECORDER_NODE: on_a, interface.TRAJECTORY_NODE: on_b,
                interface.OBSERVER_NODE: on_b, interface.CONTROLLER_NODE: on_b}
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "ROS_STATIC_PEERS": f"{A};{B}",
           "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
    stack = PrefixedStack(plan, prefixes, env)
    try:
        stack.start()
        assert stack.wait_ready(), stack.failures
        stack.wait_hw(plan.duration + 30.0, None)
    finally:
        codes = stack.stop()
    assert not stack.failures, stack.failures
    assert set(codes.values()) == {0}, codes
    for name, log in stack.logs.items():
        assert "Traceback" not in log.read_text(errors="replace"), name

    msgs = read_bag(stack.bag)
    ticks = [t for t in applied_ticks(msgs[interface.topic_name(interface.APPLIED_VOLTAGE)]) if t[2] != "shutdown"]
    volts = np.array([v for *_, v in ticks])
    modes = [m for _, _, m, _ in ticks]
    assert np.all(np.isfinite(volts)) and np.abs(volts).max() <= 24.0
    # the fail-safe held: whenever no command came for 3 periods, exactly 0 V
    assert all(np.all(v == 0.0) for _, _, m, v in ticks
               if m in ("no_command", "timeout", "joint_limit", "shutdown"))
    assert modes.count("command") > 0.5 * len(ticks), "the loop did not run over the link"
    # the bag (on host A) holds every tick; commands came over the lossy link
    states = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in msgs[interface.topic_name(interface.JOINT_STATES)]}
    assert len(states) == len(ticks)
    hw = values([s for _, s in statuses(msgs[interface.DIAGNOSTICS], interface.HW_NODE)][-1])
    assert hw["final"] == "True"
    # 5 ms each way is ≥ 2.5 periods: almost no tick can apply the previous tick's command,
    # and the hardware node says so
    misses = int(hw["deadline_misses"])
    if impaired:
        assert misses > 0.5 * int(hw["ticks"]), hw
    print(f"{len(ticks)} ticks, {modes.count('command')} with a command, "
          f"{modes.count('timeout')} timed out to 0 V, deadline misses {misses}, "
          f"timeout ticks {hw['timeout_ticks']}")
