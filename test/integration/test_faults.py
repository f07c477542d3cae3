"""Process faults and bad input in real-time runs of the stack (one process per node).

- kill -9 of the observer, the controller and the trajectory node in turn:
  the hardware node outputs 0 V within its command timeout (≤ 4 ticks after
  the last new command: 3 periods of holding it, then 0 V), and the
  restarted node rejoins: commands are applied again (a restarted
  trajectory node continues the profile from the run's start);
- kill -9 of the hardware node: the controller and observer report
  joint_states stale on /diagnostics, the controller stops
  commanding; a restarted hardware node brings the loop back;
- kill -9 of the recorder: the bag still reads with rosbags up to its last
  closed split; a cleanly stopped recorder's bag holds every tick;
- a burst of malformed voltage_command and reference messages: rejected,
  counted, never applied; every node stays up.

Runs are real time at 250 Hz on a loaded 2-core machine: the bounds are in
ticks and in generous wall-time margins, not exact timings.
"""
import math
import time

import numpy as np
import pytest
from fault_harness import (
    FaultRun,
    LiveProbe,
    applied_ticks,
    read_bag,
    stack_file,
    statuses,
    values,
    wait_for_bag,
)

from dd2lm_control import interface
from dd2lm_control.interface import ns, parse_label, stamp_field

RATE = 250.0
PERIOD_NS = int(1e9 / RATE)
SPLIT = 0.5  # s per bag split in these runs
EXTRA = f"""
/dd2lm/dd2lm_recorder:
  ros__parameters:
    split_period: {SPLIT}
"""


def _commands_may_outlive(name: str) -> float:
    """How long after a kill commands may still go out [ns]: 0.1 s, plus the references
    already sent ahead and the stand-ins the controller may use (at most STALE_SLOTS old)."""
    from dd2lm_control.cores.slots import STALE_SLOTS
    from dd2lm_control.interface import REFERENCE_BURST
    ahead = {interface.TRAJECTORY_NODE: REFERENCE_BURST + STALE_SLOTS, interface.OBSERVER_NODE: STALE_SLOTS}
    return 0.1e9 + ahead.get(name, 0) * PERIOD_NS


def _timeout_ticks(ticks, t_kill, t_back, name):
    """After a kill: the ticks until the restart that output 0 V, and how many ticks the last
    command was held before them (the timeout measured in ticks)."""
    after = [i for i, t in enumerate(ticks) if t_kill <= t[0] < t_back]
    assert after, "no tick between the kill and the restart"
    commanded = [i for i in after if ticks[i][2] == "command"]
    last = commanded[-1] if commanded else after[0] - 1
    held = [i for i in range(last + 1) if ticks[i][1] == ticks[last][1]]
    assert ticks[last][0] < t_kill + _commands_may_outlive(name), \
        "commands went on being applied after the kill"
    return [ticks[i] for i in after if i > last], last + 1 - held[0]


def _diagnostics_recorded_from(bag, node: str, since_ns: int) -> bool:
    """Has the recorder written a /diagnostics status of ``node`` received after ``since_ns``?"""
    return wait_for_bag(bag, interface.DIAGNOSTICS, lambda t, m: t > since_ns and any(
        s.name == f"{node}: inputs" for s in m.status), since=since_ns)


@pytest.mark.flaky(reruns=1)  # (kills and restarts of real-time processes on a shared 2-core host)
def test_each_node_killed_and_restarted(tmp_path):
    """Each step waits for what the next needs (a loaded host may take seconds for one, e.g.
    the recorder discovering a restarted node's writers), never for a fixed time."""
    config = stack_file(tmp_path, "observer_pd", EXTRA)
    events = {}
    # (the run lasts until stopped: its steps may take minutes on a loaded host)
    with FaultRun(config, tmp_path, duration=3600.0, rate=RATE) as run:
        bag = run.stack.bag
        probe = LiveProbe(run.domain_id)
        try:
            assert probe.wait_commands(0, n=100), "the loop never ran"
            for name in (interface.OBSERVER_NODE, interface.CONTROLLER_NODE, interface.TRAJECTORY_NODE):
                t_kill = run.kill(name)
                # the commands stop and the hardware node times out to 0 V
                assert probe.wait_modes(t_kill, "timeout", n=25), \
                    (f"no timeout after killing {name}", probe.mode_counts(t_kill))
                t_back = time.time_ns()
                run.restart(name)
                # (a second of commands: the checks below look at the run from 0.5 s on)
                assert probe.wait_commands(t_back, n=int(RATE), timeout=180.0), \
                    (f"{name} did not rejoin (alive: {run.alive(name)})", probe.mode_counts(t_back))
                events[name] = (t_kill, t_back)
            # the recorder has discovered the restarted nodes' /diagnostics writers
            for name in (interface.CONTROLLER_NODE, interface.OBSERVER_NODE):
                assert _diagnostics_recorded_from(bag, name, events[name][1]), \
                    f"no /diagnostics of the restarted {name} in the bag"
            t_kill = run.kill(interface.HW_NODE)
            for name in (interface.CONTROLLER_NODE, interface.OBSERVER_NODE):
                assert probe.wait_stale(name, interface.JOINT_STATES, t_kill), \
                    f"{name} did not report joint_states stale"
            t_back = time.time_ns()
            run.restart(interface.HW_NODE)
            assert probe.wait_commands(t_back, n=100, timeout=180.0), \
                ("the restarted hardware node got no commands", probe.mode_counts(t_back))
            events[interface.HW_NODE] = (t_kill, t_back)
            # the recorder, which may take seconds to discover the new writers, has closed a
            # split holding a tick of the restarted hardware node
            assert wait_for_bag(bag, interface.topic_name(interface.APPLIED_VOLTAGE), lambda t, m: (
                stamp_field(parse_label(m.layout.dim[0].label), "tick_ns") or 0) > t_back, since=t_back), \
                "the recorder recorded nothing from the restarted hardware node"
            t_rec = run.kill(interface.RECORDER_NODE)
        finally:
            probe.close()
        assert not [n for n in (interface.HW_NODE, interface.CONTROLLER_NODE, interface.OBSERVER_NODE,
                                interface.TRAJECTORY_NODE) if not run.alive(n)]
        codes = run.stop()
    assert all(codes[n] == 0 for n in (interface.HW_NODE, interface.CONTROLLER_NODE, interface.OBSERVER_NODE,
                                       interface.TRAJECTORY_NODE)), codes
    assert not run.tracebacks()

    # the killed recorder's bag reads up to its last closed split: it lost at most the
    # split open at the kill (bag time is when DDS received a message)
    msgs = read_bag(run.stack.bag)
    ticks = applied_ticks(msgs[interface.topic_name(interface.APPLIED_VOLTAGE)])
    last_received = max(t for t, _ in msgs[interface.topic_name(interface.APPLIED_VOLTAGE)])
    print(f"the killed recorder's bag ends {(t_rec - last_received) / 1e9:.2f} s before the kill")
    assert t_rec - last_received < (SPLIT + 1.0) * 1e9, (t_rec - last_received) / 1e9
    assert ticks[-1][0] > events[interface.HW_NODE][1]  # the run after the hardware restart is there

    # controller, observer or trajectory node dead: 0 V within the command timeout
    for name in (interface.OBSERVER_NODE, interface.CONTROLLER_NODE, interface.TRAJECTORY_NODE):
        t_kill, t_back = events[name]
        dead, ticks_to_zero = _timeout_ticks(ticks, t_kill, t_back, name)
        assert ticks_to_zero <= 4, (name, ticks_to_zero)
        assert dead and {m for _, _, m, _ in dead} == {"timeout"}, name
        assert all(np.all(v == 0.0) for *_, v in dead), name
        print(f"{name} killed: 0 V {ticks_to_zero} ticks after the last new command")
        # and the restarted node brought the commands back
        assert any(m == "command" for tk, _, m, _ in ticks if t_back < tk < t_back + 60e9)

    # the restarted trajectory node picked the profile up where the run was (start_ns)
    from dd2lm_control.trajectories import make_profile
    t_back, t_hw_kill = events[interface.TRAJECTORY_NODE][1], events[interface.HW_NODE][0]
    labels = [parse_label(m.layout.dim[0].label) for _, m in msgs[interface.topic_name(interface.APPLIED_VOLTAGE)]]
    starts = {stamp_field(f, "start_ns") for f in labels
              if t_back < (stamp_field(f, "tick_ns") or 0) < t_hw_kill} - {None}
    assert len(starts) == 1, starts
    start, profile = starts.pop(), make_profile("smooth")
    later = [(ns(m.header.stamp.sec, m.header.stamp.nanosec), m.points[0].positions)
             for _, m in msgs[interface.topic_name(interface.REFERENCE)]]
    later = [(stamp, q) for stamp, q in later if t_back + 0.5e9 < stamp < t_hw_kill]
    assert later
    for stamp, q in later:
        np.testing.assert_allclose(q, profile.sample((stamp - start) * 1e-9).q, atol=1e-12)

    # hardware node dead: stale inputs reported, no command sent, loop back after restart
    t_kill, t_back = events[interface.HW_NODE]
    diag = msgs[interface.DIAGNOSTICS]
    # (the trajectory node, which in real time runs on its own clock once it knows the
    # run's start, consumes nothing from the hardware node by then)
    for node, topic in ((interface.CONTROLLER_NODE, interface.JOINT_STATES), (interface.OBSERVER_NODE, interface.JOINT_STATES)):
        stale = [(t, s) for t, s in statuses(diag, f"{node}: inputs")
                 if t_kill < t < t_back and topic in values(s)["stale_inputs"].split(",")]
        assert stale, (f"{node} did not report {topic} stale",
                       [(t - t_kill, values(s)) for t, s in statuses(diag, node)
                        if t_kill - 2e9 < t < t_back + 1e9])
        assert stale[0][1].level == 3  # DiagnosticStatus.STALE
        delay = (stale[0][0] - t_kill) * 1e-9
        assert delay < 0.1 + 0.5, delay  # input_timeout + check period + a loaded machine
        print(f"{node}: {topic} reported stale {delay * 1e3:.0f} ms after the kill")
    commands = [t for t, _ in msgs[interface.topic_name(interface.VOLTAGE_COMMAND)] if t_kill + 0.2e9 < t < t_back]
    assert not commands, f"{len(commands)} commands sent while the hardware node was dead"
    assert any(m == "command" for tk, _, m, _ in ticks if tk > t_back)


BAD_COMMANDS = [[math.nan, 0.0], [0.0, math.inf], [1.0], [1.0, 2.0, 3.0], [], [500.0, 0.0],
                [-1e300, 1.0]]


def test_bad_messages_are_rejected_and_a_clean_bag_is_complete(tmp_path):
    from rclpy.duration import Duration
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    config = stack_file(tmp_path, "pd_velocity_ff", EXTRA)
    bad_refs = [(["joint1", "joint2"], [math.nan, 0.0]), (["joint1", "joint2"], [1e9, 0.0]),
                (["joint2", "joint1"], [0.5, 0.5]), (["a", "b"], [0.5, 0.5]), ([], [0.5, 0.5]),
                (["joint1", "joint2"], [0.5])]
    with FaultRun(config, tmp_path, rate=RATE) as run:
        probe = LiveProbe(run.domain_id)
        try:
            assert probe.wait_commands(0, n=100)
            cmd_pub = probe.publisher(Float64MultiArray, interface.VOLTAGE_COMMAND, matched=2)
            ref_pub = probe.publisher(JointTrajectory, interface.REFERENCE, matched=2)
            now = probe.node.get_clock().now()
            for k in range(20):
                for volts in BAD_COMMANDS:
                    m = Float64MultiArray(data=volts)
                    m.layout.dim = [MultiArrayDimension(label="state_stamp_ns=1", size=2, stride=2)]
                    cmd_pub.publish(m)
                    time.sleep(0.002)  # the hardware node keeps only the newest command
                for names, q in bad_refs:
                    r = JointTrajectory(joint_names=names, points=[JointTrajectoryPoint(
                        positions=q, velocities=[0.0, 0.0], accelerations=[0.0, 0.0])])
                    r.header.stamp = (now + Duration(nanoseconds=k * PERIOD_NS)).to_msg()
                    ref_pub.publish(r)
                time.sleep(0.004)
            t_burst = time.time_ns()
            assert probe.wait_commands(t_burst, n=200), "control did not go on after the burst"
        finally:
            probe.close()
        codes = run.stop()
    assert set(codes.values()) == {0}, codes
    assert not run.tracebacks()
    msgs = read_bag(run.stack.bag)
    ticks = applied_ticks(msgs[interface.topic_name(interface.APPLIED_VOLTAGE)])
    volts = np.array([v for *_, v in ticks])
    assert np.all(np.isfinite(volts)) and np.abs(volts).max() <= 24.0
    hw = [values(s) for _, s in statuses(msgs[interface.DIAGNOSTICS], interface.HW_NODE)]
    rejected = int(hw[-1]["rejected_commands"])
    # best-effort readers may drop some of the burst on a loaded machine; none is applied
    assert 0.25 * 20 * len(BAD_COMMANDS) <= rejected <= 20 * len(BAD_COMMANDS), rejected
    assert hw[-1]["final"] == "True"  # the hardware node's last word reached the bag
    # a cleanly stopped recorder: every tick from the first to the shutdown entry
    real = [t for t in ticks if t[2] != "shutdown"]
    gaps = np.diff([t for t, *_ in real]) / PERIOD_NS
    assert ticks[-1][2] == "shutdown"
    states = sorted({m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                     for _, m in msgs[interface.topic_name(interface.JOINT_STATES)]})
    assert len(states) == len(real), (len(states), len(real))
    print(f"{len(real)} ticks recorded, largest tick gap {gaps.max():.1f} periods, "
          f"{rejected} commands rejected")
