"""The ROS 2 stack end to end: one process per node, as `dd2lm stack` runs it.

Lockstep runs of every config/stack file (deterministic, sim time), read back
from the bag with rosbags' AnyReader; real-time fail-safes (controller killed,
bad commands); a run-time controller switch without a voltage jump.
"""
import json
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from stack_probe import Probe

from dd2lm.stack.launcher import make_plan, run_stack
from dd2lm.stack.summary import summarize
from dd2lm_control import interface
from dd2lm_control.bag import TYPESTORE
from dd2lm_control.interface import ns, parse_label, stamp_field

ROOT = Path(__file__).resolve().parents[2]
STACK = ROOT / "config" / "stack"
DURATION = 2.0  # s of sim time per lockstep run
RATE = 1000.0

#: RMS tracking-error bound per joint [rad] over the first 2 s (measured values in comments).
RMS_BOUND = {
    "independent_joint": (0.20, 0.15),          # ~0.15, 0.10: PD lags on the ramps
    "pd_velocity_ff": (0.06, 0.16),             # ~0.04, 0.12
    "feedforward": (0.02, 0.05),                # ~0.008, 0.03: the inverse model does the work
    "computed_torque": (0.03, 0.10),            # ~0.012, 0.045 (bond-graph inverse model)
    "computed_torque_pinocchio": (0.03, 0.10),  # ~0.012, 0.045 (demanding profile, ±0.8 rad)
    "computed_torque_friction": (0.01, 0.01),   # ~0.005, 0.004 (7.6 s): identified friction compensated
    "observer_pd": (0.22, 0.20),                # ~0.16, 0.14
}
_RUNS: dict = {}


def read(bag: Path) -> dict:
    """Every message of the bag by topic: (bag time, deserialised message)."""
    out: dict[str, list] = {}
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return out


def unique_stamps(items) -> list[int]:
    return sorted({ns(m.header.stamp.sec, m.header.stamp.nanosec) for _, m in items})


def applied_ticks(items) -> list[tuple[int, int | None, str, np.ndarray]]:
    """(tick, state stamp, mode, volts) per tick, first copy of each, without the shutdown entry."""
    seen, out = set(), []
    for _, m in items:
        f = parse_label(m.layout.dim[0].label)
        tick = stamp_field(f, "tick_ns")
        if f["mode"] != "shutdown" and tick not in seen:
            seen.add(tick)
            out.append((tick, stamp_field(f), f["mode"], np.array(m.data)))
    return out


def lockstep_run(name: str, tmp_path_factory, duration: float = DURATION):
    """The lockstep run of config/stack/NAME.yaml for ``duration`` [s] of sim time (cached): the
    result, its summary and every message of its bag."""
    key = (name, duration)
    if key not in _RUNS:
        bag = tmp_path_factory.mktemp(name) / "bag"
        plan = make_plan(STACK / f"{name}.yaml", duration, RATE, bag, lockstep=True)
        result = run_stack(plan)
        assert result.ok, "\n".join(result.failures)
        _RUNS[key] = (result, summarize(bag, RATE), read(bag))
    return _RUNS[key]


@pytest.mark.parametrize("name", sorted(RMS_BOUND))
def test_lockstep_run_of_each_stack_file(name, tmp_path_factory):
    result, summary, msgs = lockstep_run(name, tmp_path_factory)
    ticks = int(round(DURATION * RATE)) + 1
    observed = interface.OBSERVER_NODE in result.plan.nodes
    assert observed == (name in ("computed_torque", "computed_torque_pinocchio", "computed_torque_friction",
                                 "observer_pd"))
    # every topic at the expected count (a lockstep start may repeat its first sample)
    assert len(unique_stamps(msgs[interface.topic_name(interface.JOINT_STATES)])) == ticks
    # references: one for every tick, on the sample grid, and at most 2 bursts ahead
    from dd2lm_control.interface import REFERENCE_BURST
    refs = unique_stamps(msgs[interface.topic_name(interface.REFERENCE)])
    period = round(1e9 / RATE)
    assert refs == [k * period for k in range(len(refs))]
    assert ticks + 1 <= len(refs) <= ticks + 2 * REFERENCE_BURST
    if observed:
        assert len(unique_stamps(msgs[interface.topic_name(interface.OBSERVED_JOINT_STATES)])) == ticks + 1
    else:
        assert interface.topic_name(interface.OBSERVED_JOINT_STATES) not in msgs
    applied = applied_ticks(msgs[interface.topic_name(interface.APPLIED_VOLTAGE)])
    assert len(applied) == ticks
    commands = {stamp_field(parse_label(m.layout.dim[0].label)) for _, m in msgs[interface.topic_name(interface.VOLTAGE_COMMAND)]}
    assert len(commands) == ticks  # one command per state, the last one included
    assert set(json_nodes(msgs)) == {f"/dd2lm/{n}" for n in result.plan.nodes}
    assert msgs[interface.DIAGNOSTICS]
    # the controller's own count: a command for every state, on its own reference and
    # estimate (lockstep never stands in), none left out
    counts = last_values(msgs[interface.DIAGNOSTICS], "dd2lm_controller: inputs")
    assert int(counts["commands"]) == ticks
    assert int(counts["stand_in_commands"]) == int(counts["without_stand_in"]) == 0
    assert int(counts["uncommanded_states"]) == 0
    # the controller's model cross-check ran (every 10 samples by default) and the two inverse
    # models agreed, on record in the bag
    check = last_values(msgs[interface.DIAGNOSTICS], "dd2lm_controller: model cross-check")
    assert int(check["checks"]) >= 1 and float(check["largest_discrepancy_nm"]) < 1e-9
    # lockstep: every tick after the first applies the command for the previous tick's state
    assert summary["on_time_fraction"] == 1.0 and summary["gaps"] == 0
    assert [mode for _, _, mode, _ in applied[1:]] == ["command"] * (ticks - 1)
    assert all(state == prev for (_, state, _, _), (prev, _, _, _) in zip(applied[1:], applied))
    assert summary["achieved_rate_hz"] == pytest.approx(RATE, rel=1e-9)
    # closed-loop tracking within the bound, inside the amplifier's range
    rms = summary["rms_tracking_error_rad"]
    assert rms[0] < RMS_BOUND[name][0] and rms[1] < RMS_BOUND[name][1], rms
    assert max(summary["peak_applied_voltage_V"]) <= 24.0


def last_values(diagnostics, name: str) -> dict:
    """The key/values of the last status called ``name`` on /diagnostics."""
    found = [{kv.key: kv.value for kv in st.values}
             for _, arr in diagnostics for st in arr.status if st.name == name]
    assert found, f"no {name} status on /diagnostics"
    return found[-1]


def json_nodes(msgs) -> list[str]:
    return [json.loads(m.data)["node"] for _, m in msgs[interface.topic_name(interface.CONFIG)]]


def test_model_based_control_tracks_far_better_than_pd(tmp_path_factory):
    """§6.4.3's finding in the stack: the inverse model beats independent-joint PD."""
    pd = lockstep_run("independent_joint", tmp_path_factory)[1]["rms_tracking_error_rad"]
    ff = lockstep_run("feedforward", tmp_path_factory)[1]["rms_tracking_error_rad"]
    assert ff[0] * 3 < pd[0] and ff[1] * 3 < pd[1]


def test_lockstep_runs_are_deterministic(tmp_path_factory):
    """Same seed, same sim time: the shorter run is a prefix of the longer one, exactly."""
    long = applied_ticks(lockstep_run("pd_velocity_ff", tmp_path_factory)[2][interface.topic_name(interface.APPLIED_VOLTAGE)])
    short = applied_ticks(lockstep_run("pd_velocity_ff", tmp_path_factory, 0.5)[2][interface.topic_name(interface.APPLIED_VOLTAGE)])
    assert len(short) == 501
    assert np.array_equal(np.array([v for *_, v in short]), np.array([v for *_, v in long[:501]]))


def real_time_plan(tmp_path, name="pd_velocity_ff", duration=2.5, rate=250.0):
    plan = make_plan(STACK / f"{name}.yaml", duration, rate, tmp_path / "bag")
    plan.run_dir = tmp_path / "run"  # (a run that fails on purpose keeps its logs: here, not in /tmp)
    return plan


def test_controller_killed_mid_run_gives_zero_volts_within_the_timeout(tmp_path):
    plan = real_time_plan(tmp_path)
    state = {}

    def kill_controller(stack):
        state.setdefault("t0", time.monotonic())
        if "killed" not in state and time.monotonic() - state["t0"] > 1.0:
            os.kill(stack.procs[interface.CONTROLLER_NODE].pid, signal.SIGKILL)
            state["killed"] = True

    result = run_stack(plan, during=kill_controller)
    assert any(f.startswith("dd2lm_controller exited with code -9") for f in result.failures), \
        result.failures
    msgs = read(result.bag)
    # bag time is when DDS delivered the sample to the recorder: after its sampling
    # stamp (one machine, one clock) and well within the recorder's 10 ms poll + load
    delays = [t - ns(m.header.stamp.sec, m.header.stamp.nanosec) for t, m in msgs[interface.topic_name(interface.JOINT_STATES)]]
    assert 0 < min(delays) and max(delays) < 0.5e9, (min(delays), max(delays))
    ticks = applied_ticks(msgs[interface.topic_name(interface.APPLIED_VOLTAGE)])
    modes = [mode for _, _, mode, _ in ticks]
    last = max(i for i, m in enumerate(modes) if m == "command")
    assert last < len(ticks) - 25, "the run went on after the kill"
    # the last new command, then at most 3 periods of holding it, then 0 V to the end
    first_new = min(i for i, t in enumerate(ticks) if t[1] == ticks[last][1])
    zero = last + 1
    assert zero - first_new <= 4, modes[first_new:zero + 1]
    assert set(modes[zero:]) == {"timeout"}
    assert all(np.all(v == 0.0) for *_, v in ticks[zero:])
    period = 1e9 / plan.rate_hz
    print(f"0 V {(ticks[zero][0] - ticks[first_new][0]) / period:.2f} periods after the last new command")


def paused_at(tmp_path: Path, name: str, pause_at: float) -> Path:
    """config/stack/<name>.yaml with the hardware node's lockstep clock pausing at ``pause_at`` [s]."""
    import yaml

    doc = yaml.safe_load((STACK / f"{name}.yaml").read_text())
    doc.setdefault("/dd2lm/dd2lm_hw", {}).setdefault("ros__parameters", {})["pause_at"] = pause_at
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_bad_commands_are_rejected_while_the_node_stays_up(tmp_path):
    """Junk on voltage_command from another participant, in lockstep so every one arrives:
    the clock holds at 0.5 s (pause_at) until the probe has delivered all 70, however fast
    the run. The probe, a /clock reader, sees the sim time go on from there."""
    plan = make_plan(paused_at(tmp_path, "pd_velocity_ff", 0.5), 1.0, RATE, tmp_path / "bag",
                     lockstep=True)
    bad = [[float("nan"), 0.0], [0.0, float("inf")], [1.0], [1.0, 2.0, 3.0], [], [500.0, 0.0],
           [-1e9, 1.0]] * 10
    state = {}

    def inject(stack):
        if "sent" not in state:
            probe = Probe(int(stack.env["ROS_DOMAIN_ID"]))
            try:
                probe.wait_paused()
                state["clock"] = probe.watch_clock()
                state["sent"] = probe.publish_commands(bad, ["state_stamp_ns=1"] * len(bad), matched=2)
                state["resumed"] = probe.set_parameter(interface.HW_NODE, "pause_at", 0.0)
                probe.spin_for(1.0)
            finally:
                probe.close()

    result = run_stack(plan, during=inject)
    assert result.ok, result.failures
    assert result.exit_codes[interface.HW_NODE] == 0
    summary = summarize(result.bag, plan.rate_hz)
    assert state["sent"] == len(bad) and state["resumed"].successful
    assert summary["rejected_commands"] == len(bad), summary
    volts = np.array([v for *_, v in applied_ticks(read(result.bag)[interface.topic_name(interface.APPLIED_VOLTAGE)])])
    assert np.all(np.isfinite(volts)) and np.abs(volts).max() <= 24.0
    assert summary["on_time_fraction"] == 1.0  # the loop never noticed
    clock = state["clock"]      # sim time, one step of 1 ms at a time, past the pause
    assert clock and all(b > a for a, b in zip(clock, clock[1:])), clock[:20]
    assert all(t % 1_000_000 == 0 and 500_000_000 < t <= 1_000_000_000 for t in clock), clock[:20]


SWITCH_CONFIG = """\
/dd2lm/dd2lm_hw:
  ros__parameters:
    sim_noise: false
    sim_friction: viscous
    pause_at: 0.6  # the switch is made while the clock holds there
/dd2lm/dd2lm_trajectory:
  ros__parameters:
    profile: smooth
/dd2lm/dd2lm_controller:
  ros__parameters:
    controller: pd_velocity_ff
    velocity_source: measured
"""


def test_controller_switched_at_run_time_without_a_voltage_jump(tmp_path, params):
    from dd2lm_control.controllers import make_controller
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.signals import JointState, Reference

    config = tmp_path / "switch.yaml"
    config.write_text(SWITCH_CONFIG)
    # the lockstep clock holds at 0.6 s (pause_at) while the switch is made, then goes on:
    # the new law takes over at the next state, 0.601 s, however fast the host
    plan = make_plan(config, 2.0, RATE, tmp_path / "bag", lockstep=True)
    state = {}

    def switch(stack):
        if "done" not in state:
            probe = Probe(int(stack.env["ROS_DOMAIN_ID"]))
            try:
                state["paused"] = probe.wait_paused()  # the arm is moving by then
                state["bogus"] = probe.set_parameter(interface.CONTROLLER_NODE, "controller", "bogus")
                state["done"] = probe.set_parameter(interface.CONTROLLER_NODE, "controller", "computed_torque")
                state["resumed"] = probe.set_parameter(interface.HW_NODE, "pause_at", 0.0)
            finally:
                probe.close()

    result = run_stack(plan, during=switch)
    assert result.ok, result.failures
    assert state["paused"]["sim_time_s"] == "0.600000"
    assert not state["bogus"].successful and "'bogus'" in state["bogus"].reason
    assert "one of independent_joint" in state["bogus"].reason
    assert state["done"].successful and state["resumed"].successful
    msgs = read(result.bag)
    q = {ns(m.header.stamp.sec, m.header.stamp.nanosec): (np.array(m.position), np.array(m.velocity))
         for _, m in msgs[interface.topic_name(interface.JOINT_STATES)]}
    refs = {ns(m.header.stamp.sec, m.header.stamp.nanosec): m.points[0] for _, m in msgs[interface.topic_name(interface.REFERENCE)]}
    cmds = sorted({stamp_field(parse_label(m.layout.dim[0].label)): np.array(m.data)
                   for _, m in msgs[interface.topic_name(interface.VOLTAGE_COMMAND)]}.items())
    pd = make_controller("pd_velocity_ff", build_arm_model(params))
    ct = make_controller("computed_torque", build_arm_model(params, "pinocchio"))
    laws = []
    present = [(stamp, u) for stamp, u in cmds if stamp in refs and stamp in q]
    assert len(present) >= 0.99 * len(cmds)
    for stamp, u in present:
        p = refs[stamp]
        s, r = JointState(*q[stamp]), Reference(np.array(p.positions), np.array(p.velocities),
                                                  np.array(p.accelerations))
        laws.append((u, pd.law(0.0, s, r), ct.law(0.0, s, r)))
    before = [np.allclose(u, a, atol=1e-9) for u, a, _ in laws]
    k = before.index(False)  # the first command of the new law
    assert all(before[:k]) and present[k][0] == 601_000_000, (k, present[k][0])
    u_prev, u_sw = laws[k - 1][0], laws[k][0]
    naive_jump = np.abs(laws[k][2] - laws[k][1]).max()
    assert naive_jump > 0.5, "the two laws agree at the switch: the test shows nothing"
    assert np.abs(u_sw - u_prev).max() < 0.1 * naive_jump
    steps = np.abs(np.diff([u for u, _, _ in laws], axis=0)).max(axis=1)
    assert steps[k - 1] <= 2.0 * steps[max(0, k - 50):k - 1].max() + 1e-3
    # after the switch: the computed-torque law plus the jump as an offset decaying with
    # the switch's time constant (blend, 0.2 s)
    offset = laws[k - 1][0] - laws[k][2]
    t_k = present[k][0]
    for (stamp, u), (_, _, ct_law) in list(zip(present, laws))[k::100]:
        expected = ct_law + offset * np.exp(-(stamp - t_k) * 1e-9 / 0.2)
        assert np.allclose(u, np.clip(expected, -24, 24), atol=1e-9)
    configs = [json.loads(m.data) for _, m in msgs[interface.topic_name(interface.CONFIG)]]
    assert any(c["node"] == "/dd2lm/dd2lm_controller" and c["parameters"]["controller"] ==
               "computed_torque" for c in configs)  # the switch is on record


def test_the_bag_opens_with_foxglove_decoders_with_the_arm_and_its_frames(tmp_path_factory, params):
    """Foxglove's own readers (PyPI mcap, mcap-ros2-support) decode every message of every
    topic; robot_description is the URDF; /tf (at the recorder's default 100 Hz: the samples on
    each 10 ms of sample time) and /tf_static give every link."""
    import xml.etree.ElementTree as ET

    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from dd2lm_sim.rigid_body import urdf

    result, _, msgs = lockstep_run("computed_torque", tmp_path_factory)
    decoded: dict[str, list] = {}
    for split in sorted(result.bag.glob("*.mcap")):
        with open(split, "rb") as f:
            for _, channel, _, message in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                decoded.setdefault(channel.topic, []).append(message)
    assert {t: len(v) for t, v in decoded.items()} == {t: len(v) for t, v in msgs.items()}
    [description] = decoded[interface.topic_name(interface.ROBOT_DESCRIPTION)]
    assert description.data == urdf(params)
    links = {link.get("name") for link in ET.fromstring(description.data).findall("link")}
    # /tf: the joint-state samples at each 10 ms of sample time (lockstep stamps: 1 ms from 0),
    # stamped with them, with each moving link's frame
    states = {ns(m.header.stamp.sec, m.header.stamp.nanosec): m for _, m in msgs[interface.topic_name(interface.JOINT_STATES)]}
    tf = decoded[interface.TF]
    tf_stamps = [ns(m.transforms[0].header.stamp.sec, m.transforms[0].header.stamp.nanosec) for m in tf]
    assert tf_stamps == sorted(s for s in states if s % 10_000_000 == 0)
    assert len(tf) == len(states) // 10 + 1
    children = set()
    for m in tf:
        stamps = {ns(t.header.stamp.sec, t.header.stamp.nanosec) for t in m.transforms}
        [stamp] = stamps
        q = states[stamp].position
        frames = {(t.header.frame_id, t.child_frame_id): t.transform for t in m.transforms}
        assert set(frames) == {("base", "link1"), ("link1", "link2")}
        for (parent, child), angle in zip(sorted(frames), q):  # a rotation about z by the joint angle
            r = frames[(parent, child)].rotation
            assert 2 * np.arctan2(r.z, r.w) == pytest.approx(np.arctan2(np.sin(angle), np.cos(angle)), abs=1e-9)
        assert frames[("link1", "link2")].translation.x == pytest.approx(params.arm.l1)
        children |= {c for _, c in frames}
    [static] = decoded[interface.TF_STATIC]
    children |= {t.child_frame_id for t in static.transforms}
    assert children | {"base"} == links


def test_the_three_link_arm_runs_in_the_stack_sized_from_its_model_file(tmp_path_factory):
    """Issue 16's second arm: config/stack/three_link.yaml (model and parameters from its
    launcher block) in lockstep for 4 s: every node sized from the model (three joints with the
    URDF's names on every message), every tick commanded, tracking within 0.05 rad RMS on every
    joint, and the URDF it was imported from on robot_description with /tf for its three links."""
    result, summary, msgs = lockstep_run("three_link", tmp_path_factory, 4.0)
    ticks = 4001
    states = msgs[interface.topic_name(interface.JOINT_STATES)]
    assert len(unique_stamps(states)) == ticks
    assert {tuple(m.name) for _, m in states} == {("joint1", "joint2", "joint3")}
    assert {len(m.position) for _, m in msgs[interface.topic_name(interface.OBSERVED_JOINT_STATES)]} == {3}
    assert {tuple(m.joint_names) for _, m in msgs[interface.topic_name(interface.REFERENCE)]} == {
        ("joint1", "joint2", "joint3")}
    applied = applied_ticks(msgs[interface.topic_name(interface.APPLIED_VOLTAGE)])
    assert [mode for _, _, mode, _ in applied[1:]] == ["command"] * (ticks - 1)
    assert {v.shape for *_, v in applied} == {(3,)}
    rms = summary["rms_tracking_error_rad"]
    assert len(rms) == 3 and max(rms) < 0.05, rms   # measured 0.0049, 0.0037, 0.0060
    assert max(summary["peak_applied_voltage_V"]) <= 24.0
    [description] = msgs[interface.topic_name(interface.ROBOT_DESCRIPTION)]
    assert description[1].data == (ROOT / "config" / "models" / "three_link.urdf").read_text()
    assert len(msgs[interface.TF]) == (ticks - 1) // 10 + 1     # 100 Hz of the 1 kHz samples
    assert {(t.header.frame_id, t.child_frame_id) for _, m in msgs[interface.TF] for t in m.transforms} == {
        ("base", "link1"), ("link1", "link2"), ("link2", "link3")}   # the revolute joints, each frame
    [(_, static)] = msgs[interface.TF_STATIC]
    assert {(t.header.frame_id, t.child_frame_id) for t in static.transforms} == {
        ("link1", "motor2"), ("link2", "motor3"), ("link3", "tip")}   # the fixed ones, once
    # the configuration recorded is the one in force: gains not given are the laws' own for
    # three joints, and the laws without any (the DD2lm's volt-gain tables) are not there
    configs = {c["node"]: c["parameters"] for c in (json.loads(m.data) for _, m in msgs[interface.topic_name(interface.CONFIG)])}
    ctl = configs[f"{interface.NAMESPACE}/{interface.CONTROLLER_NODE}"]
    assert ctl["computed_torque.ki"] == [0.0] * 3 and len(ctl["computed_torque.i_max"]) == 3
    assert not any(k.startswith(("independent_joint.", "pd_velocity_ff.")) for k in ctl)
    assert configs[f"{interface.NAMESPACE}/{interface.OBSERVER_NODE}"]["poles"] == [-40.0]  # as given
