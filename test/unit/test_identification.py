"""Identification of joint inertia and friction (§4.2) on simulated bags with noise and stiction."""
import json

import numpy as np
import pytest
from joint_sim import Joint, interval, simulate, write_bag

from dd2lm.cli.main import main
from dd2lm_control import interface
from dd2lm_control.bag import BagError, BagWriter, joint_state_msg
from dd2lm_control.identification import (
    IdentificationError,
    MotorConstants,
    identify,
    make_record,
    record_from_bag,
)

pytestmark = pytest.mark.xdist_group("identification")  # its module fixtures run once

# Joint 1 with the first link only (I = m1·l1²/3) and joint 2 with link 2, table 4.4 friction.
JOINT1 = Joint(I=0.36 * 0.34 ** 2 / 3, B=0.005, f1=0.04, f2=0.055, k2=0.23, ra=3.4)
JOINT2 = Joint(I=0.33 * 0.355 ** 2 / 3, B=0.0, f1=0.015, f2=0.015, k2=0.044, ra=5.0)
GAINS2 = dict(kp=39.0, kd=15.0, noise=(0.002, 0.08, 0.02))


def motor(j):
    return MotorConstants(j.k2, j.k2, j.ra)


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("ident")
    runs = {1: simulate(JOINT1, seed=1), 2: simulate(JOINT2, seed=2, **GAINS2)}
    paths = {}
    for joint, run in runs.items():
        paths[joint] = root / f"joint{joint}"
        write_bag(paths[joint], run, joint=joint)
    return paths, runs


def test_simulator_slides_like_the_closed_form_and_sticks_below_break_away():
    j = JOINT1
    u, h = 6.0, 0.05
    q, w = interval(j, 0.0, 1.0, u, h)
    a = (j.B + j.k2 ** 2 / j.ra) / j.I
    w_ss = (j.k2 / j.ra * u - j.f1) / (j.B + j.k2 ** 2 / j.ra)
    assert w == pytest.approx(w_ss + (1.0 - w_ss) * np.exp(-a * h), rel=1e-8)
    assert q == pytest.approx(w_ss * h + (1.0 - w_ss) * (1 - np.exp(-a * h)) / a, rel=1e-8)
    held = 0.99 * j.f1 * j.ra / j.k2           # motor torque just below f1
    assert interval(j, 0.3, 0.0, held, h) == (0.3, 0.0)
    assert interval(j, 0.3, 0.0, -1.01 * j.f2 * j.ra / j.k2, h)[1] < 0
    q, w = interval(j, 0.0, 0.5, 0.0, 1.0)      # coasts to rest and stays there
    assert w == 0.0 and q > 0


@pytest.mark.parametrize("joint, true", [(1, JOINT1), (2, JOINT2)])
def test_svf_and_svd_recover_inertia_and_stiction(bags, joint, true):
    paths, runs = bags
    assert np.mean(runs[joint].w == 0) > 0.01      # stiction really held the link
    record = record_from_bag(paths[joint], joint)
    svf, svd = (identify(record, motor(true), m) for m in ("svf", "svd"))
    for r in (svf, svd):
        assert r.I == pytest.approx(true.I, rel=0.05)
        assert r.f1 == pytest.approx(true.f1, rel=0.15)
        assert r.f2 == pytest.approx(true.f2, rel=0.15)
        # held by stiction ~170/214 of ~1000 samples; well conditioned (measured 3.7-15) and
        # fitting (relative residual measured 0.004-0.077): bounds with a 2-3× margin
        assert r.stationary_samples > 50 and r.condition_number < 50 and 0 < r.residual < 0.15
    assert svf.I == pytest.approx(svd.I, rel=0.05)
    assert svf.f1 == pytest.approx(svd.f1, rel=0.15) and svf.f2 == pytest.approx(svd.f2, rel=0.15)


@pytest.mark.parametrize("joint, true", [(1, JOINT1), (2, JOINT2)])
def test_linear_method_mistakes_stiction_for_viscous_friction(bags, joint, true):
    paths, _ = bags
    record = record_from_bag(paths[joint], joint)
    linear = identify(record, motor(true), "linear")
    svf = identify(record, motor(true), "svf")
    assert linear.f1 is None and linear.f2 is None
    # The Coulomb levels end up in B: several times the true slope (B_1 = 0.005, B_2 = 0).
    assert linear.B > true.B + 0.01 and linear.B > 3 * max(svf.B, 0.003)
    assert linear.residual > 1.3 * svf.residual     # and fits the data worse


def test_linear_method_recovers_viscous_friction_without_stiction():
    true = Joint(I=JOINT1.I, B=0.03, f1=0.0, f2=0.0, k2=0.23, ra=3.4)
    run = simulate(true, seed=3)
    r = identify(make_record(1, run.t, run.q_m, run.w_m, run.t, run.u_m), motor(true), "linear")
    assert r.I == pytest.approx(true.I, rel=0.05)
    assert r.B == pytest.approx(true.B, rel=0.15)


def test_gaps_unequal_sample_times_and_a_second_clock(tmp_path):
    run = simulate(JOINT1, seed=4)
    path = tmp_path / "gappy"
    write_bag(path, run, drop=[(4.0, 4.6)], voltage_delay=0.003)
    r = identify(record_from_bag(path, 1), motor(JOINT1), "svd")
    assert r.segments == 2
    assert r.I == pytest.approx(JOINT1.I, rel=0.05) and r.f2 == pytest.approx(JOINT1.f2, rel=0.15)
    # jittered motion samples on their own time base, resampled onto a uniform grid
    rng = np.random.default_rng(0)
    t = run.t + rng.uniform(-2e-3, 2e-3, len(run.t))
    t[0] = 0.0
    rec = make_record(1, t, run.q_m, run.w_m, run.t, run.u_m)
    r = identify(rec, motor(JOINT1), "svf")
    assert r.I == pytest.approx(JOINT1.I, rel=0.05) and r.f1 == pytest.approx(JOINT1.f1, rel=0.15)


def test_angle_only_recording_is_differentiated(tmp_path):
    run = simulate(JOINT1, seed=5, noise=(0.0005, 0.02, 0.02))
    path = tmp_path / "angle_only"
    write_bag(path, run, with_velocity=False)
    record = record_from_bag(path, 1)
    assert record.v is None
    r = identify(record, motor(JOINT1), "svd")
    assert r.I == pytest.approx(JOINT1.I, rel=0.05) and r.f1 == pytest.approx(JOINT1.f1, rel=0.15)


def run_cli(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_json_and_plots(bags, tmp_path, capsys):
    paths, _ = bags
    code, out, err = run_cli(["identify", str(paths[1]), "--joint", "1", "--method", "svd", "--json",
                              "--plot", str(tmp_path / "plots")], capsys)
    assert code == 0, err
    result = json.loads(out)
    assert result["I"] == pytest.approx(JOINT1.I, rel=0.05)
    assert {"B", "f1", "f2", "condition_number", "residual"} <= result.keys()
    assert result["k2"] == 0.23 and result["ra"] == 3.4       # from config/dd2lm.yaml
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "joint1_svd_data.png", "joint1_svd_simulation.png"]
    code, out, _ = run_cli(["identify", str(paths[2]), "--joint", "2", "--method", "linear"], capsys)
    assert code == 0 and "I  =" in out and "f1" not in out


def test_cli_errors_name_the_problem(bags, tmp_path, capsys):
    paths, _ = bags
    code, _, err = run_cli(["identify", str(paths[1]), "--joint", "3"], capsys)
    assert code == 2 and "joint 3 is out of range: must be 1..2 (/dd2lm/joint_states has 2 positions" in err
    code, _, err = run_cli(["identify", str(paths[1]), "--joint", "0"], capsys)
    assert code == 2 and "--joint 0 is out of range: must be 1..n" in err
    one_joint = tmp_path / "one_joint"
    with BagWriter(one_joint) as bag:
        bag.write(interface.JOINT_STATES, 0.0, joint_state_msg(0.0, [0.0], [0.0]))
        from dd2lm_control.bag import array_msg
        bag.write(interface.APPLIED_VOLTAGE, 0.0, array_msg([0.0]))
    with pytest.raises(IdentificationError, match=r"joint 2 is out of range: must be 1\.\.1 "
                                                   r"\(/dd2lm/joint_states has 1 positions"):
        record_from_bag(one_joint, 2)
    no_voltage = tmp_path / "no_voltage"
    with BagWriter(no_voltage) as bag:
        bag.write(interface.JOINT_STATES, 0.0, joint_state_msg(0.0, [0.0, 0.0], [0.0, 0.0]))
    code, _, err = run_cli(["identify", str(no_voltage), "--joint", "1"], capsys)
    assert code == 2 and "no topic /dd2lm/applied_voltage" in err
    empty = tmp_path / "empty"
    with BagWriter(empty):
        pass
    with pytest.raises(BagError, match="no topic /dd2lm/joint_states .*it has: no topics"):
        record_from_bag(empty, 1)
    code, _, err = run_cli(["identify", str(tmp_path / "absent"), "--joint", "1"], capsys)
    assert code == 2 and "does not exist" in err


def test_too_few_samples_and_bad_values():
    t = np.arange(10) * 0.01
    with pytest.raises(IdentificationError, match="too few samples: 10 motion samples, need at least 20"):
        identify(make_record(1, t, t, t, t, t), motor(JOINT1))
    t = np.arange(200) * 0.01
    still = np.zeros_like(t)
    with pytest.raises(IdentificationError, match="too few samples"):
        identify(make_record(1, t, still, still, t, still), motor(JOINT1), "svd")
    bad = still.copy()
    bad[7] = np.nan
    with pytest.raises(IdentificationError, match=r"voltage.voltage: sample 7 \(t = 0.07 s\) is NaN"):
        make_record(1, t, still, still, t, bad)
    run = simulate(JOINT1, duration=3.0, seed=6)
    rec = make_record(1, run.t, run.q_m, run.w_m, run.t, run.u_m)
    with pytest.raises(IdentificationError, match="cutoff = 60 Hz is out of range.*Nyquist frequency 50 Hz"):
        identify(rec, motor(JOINT1), cutoff=60.0)
    with pytest.raises(IdentificationError, match="method 'ls' is not one of svf, svd, linear"):
        identify(rec, motor(JOINT1), "ls")
    with pytest.raises(IdentificationError, match="do not overlap"):
        identify(make_record(1, run.t, run.q_m, run.w_m, run.t + 100, run.u_m), motor(JOINT1))


def test_topic_without_messages_is_named(tmp_path):
    path = tmp_path / "silent_voltage"
    with BagWriter(path) as bag:
        bag.write(interface.JOINT_STATES, 0.0, joint_state_msg(0.0, [0.0, 0.0], [0.0, 0.0]))
        bag._connection(interface.APPLIED_VOLTAGE, None)          # a recorder that never received a message
    with pytest.raises(BagError, match="topic /dd2lm/applied_voltage has no messages"):
        record_from_bag(path, 1)


def test_voltage_is_the_exact_interval_mean_at_any_rate():
    from dd2lm_control.identification.joint_record import interval_mean
    t_u = np.arange(0, 1.0, 1e-3) + 2e-4                  # 1 kHz commands, 0.2 ms latency
    u = np.sin(2 * np.pi * 3 * t_u)
    t = np.arange(0.01, 0.9, 0.01)                          # 100 Hz motion grid
    mean = interval_mean(t_u, u, t)
    for k in (0, 17, 50):
        fine = np.linspace(t[k], t[k + 1], 20001)[:-1]
        held = u[np.searchsorted(t_u, fine, side="right") - 1]
        assert mean[k] == pytest.approx(held.mean(), abs=1e-4)


def test_nonphysical_estimates_are_flagged_with_the_reason(bags, capsys):
    """Joint 2 has no viscous friction (B_2 = 0): the fit's B comes out slightly negative,
    which no joint can have; it is flagged, in the text and in the JSON, not passed silently."""
    paths, _ = bags
    code, out, err = run_cli(["identify", str(paths[2]), "--joint", "2", "--json"], capsys)
    assert code == 0, err
    result = json.loads(out)
    assert -0.005 < result["B"] < 0                   # measured -0.0016: noise about B_2 = 0
    assert [f["parameter"] for f in result["nonphysical"]] == ["B"]
    assert "feed energy into the joint" in result["nonphysical"][0]["reason"]
    code, out, _ = run_cli(["identify", str(paths[2]), "--joint", "2"], capsys)
    assert "N*m*s/rad  NON-PHYSICAL" in out and "non-physical B = " in out
    code, out, _ = run_cli(["identify", str(paths[1]), "--joint", "1", "--json"], capsys)
    assert json.loads(out)["nonphysical"] == []       # joint 1: B_1 = 0.005, all physical


def test_every_kind_of_nonphysical_estimate_is_named():
    from dd2lm_control.identification import IdentificationResult
    r = IdentificationResult("svf", 1, I=-1e-3, B=0.01, f1=-0.01, f2=0.02, condition_number=1e6,
                             residual=0.1, residual_rms=0.1, samples=100, stationary_samples=0,
                             segments=1, stationary_threshold=0.1, theta=())
    flagged = {f["parameter"]: f["reason"] for f in r.nonphysical()}
    assert set(flagged) == {"I", "f1"}
    assert "inertia must be > 0" in flagged["I"] and "condition number 1e+06" in flagged["I"]
    assert "opposes w > 0" in flagged["f1"]


def test_motor_constants_are_those_the_run_recorded(tmp_path, capsys):
    """A stack bag's hardware node records the arm it ran; identify takes its k2 and ra
    (here those of config/dd2lm.yaml scaled) unless --params/--set are given."""
    from stack_bag import node_records
    records = node_records(True)
    records[-1]["parameters"].update({"motor.k2_1": 0.25, "motor.ra_1": 3.5})
    write_bag(tmp_path / "bag", simulate(JOINT1, seed=1), joint=1, config=records)
    code, out, err = run_cli(["identify", str(tmp_path / "bag"), "--joint", "1", "--json"], capsys)
    assert code == 0, err
    result = json.loads(out)
    assert (result["k2"], result["ra"]) == (0.25, 3.5)
    assert result["parameters_from"] == "the bag's config (dd2lm_hw's parameters)"
    code, out, _ = run_cli(["identify", str(tmp_path / "bag"), "--joint", "1", "--json", "--set", "ra_1=3.4"],
                           capsys)
    assert (json.loads(out)["k2"], json.loads(out)["ra"]) == (0.23, 3.4)


def test_a_record_that_cannot_determine_the_joint_is_refused():
    """Constant speed: no acceleration, so the inertia column of the regressor is zero and any
    I fits (the fit once answered I = 3e12 kg·m²); refused, naming the condition number."""
    t = np.arange(300) * 1e-3
    rec = make_record(1, t, 0.5 * t, np.full_like(t, 0.5), t, np.full_like(t, 1.0))
    with pytest.raises(IdentificationError, match=r"regressor is singular \(condition number"):
        identify(rec, motor(JOINT1), "svd")
