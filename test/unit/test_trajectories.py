"""Trajectories: fourth-order ramps with continuous position, velocity and acceleration."""
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dd2lm_control.trajectories import (
    PROFILES,
    Move,
    SetPointSequence,
    check_feasible,
    make_profile,
    quartic_ramp,
    smooth_profile,
)

SMOOTH_PROFILES = ("smooth", "demanding", "identification")


def test_quartic_ramp_is_a_fourth_order_polynomial_per_half_with_zero_end_rates():
    s = np.linspace(0, 0.5, 11)
    p = np.array([quartic_ramp(x)[0] for x in s])
    # a quartic through 11 points: the degree-4 fit is exact, a cubic is not
    assert np.abs(np.polyval(np.polyfit(s, p, 4), s) - p).max() < 1e-12
    assert np.abs(np.polyval(np.polyfit(s, p, 3), s) - p).max() > 1e-4
    assert quartic_ramp(0.0) == (0.0, 0.0, 0.0) and quartic_ramp(1.0) == (1.0, 0.0, 0.0)
    assert quartic_ramp(0.5)[1] == pytest.approx(2.0)   # peak velocity 2·Δθ/T


@pytest.mark.parametrize("name", SMOOTH_PROFILES)
def test_continuity_at_every_segment_joint(name):
    profile = make_profile(name)
    eps = 1e-7
    for j, seq in enumerate(profile.joints):
        if any(m.duration == 0.0 for m in seq.moves):
            seq = SetPointSequence(seq.moves[0].target, [m for m in seq.moves if m.duration > 0])
        for tj in seq.joints():
            left, right = np.array(seq.sample(tj - eps)), np.array(seq.sample(tj + eps))
            # position, velocity and acceleration agree across the joint (acceleration to jerk·2ε)
            assert np.abs(left - right)[:2].max() < 1e-5, (name, j, tj, left, right)
            assert abs(left[2] - right[2]) < 1e-4, (name, j, tj, left, right)


@pytest.mark.parametrize("name", SMOOTH_PROFILES)
def test_velocity_and_acceleration_are_the_derivatives_of_position(name):
    profile = make_profile(name)
    t = np.linspace(0.01, profile.duration - 0.01, 4001)
    q, v, a = profile.sample_many(t)
    dt = t[1] - t[0]
    smooth = ~np.any([np.abs(t - m.t0) < 2 * dt for s in profile.joints for m in s.moves if m.duration == 0], axis=0)
    np.testing.assert_allclose(np.gradient(q, dt, axis=0)[smooth][1:-1], v[smooth][1:-1], atol=2e-3)
    np.testing.assert_allclose(np.gradient(v, dt, axis=0)[smooth][1:-1], a[smooth][1:-1], atol=2e-2)


def test_square_profile_steps_between_levels_without_rates():
    profile = make_profile("square", amplitude=0.5, period=4.0, cycles=2)
    t = np.linspace(0, profile.duration, 1001)
    q, v, a = profile.sample_many(t)
    assert set(np.round(np.unique(q[t > 0.6, 0]), 12)) == {-0.5, 0.5}
    np.testing.assert_array_equal(q[:, 1], -q[:, 0])
    assert not v.any() and not a.any()


def test_feasibility_check_warns_only_beyond_the_amplifier(params, model):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        report = check_feasible(smooth_profile(), model)
    assert report.feasible and report.peak_voltage.max() < params.amplifier.v_max
    with pytest.warns(UserWarning, match="amplifier gives"):
        report = check_feasible(smooth_profile(amplitude=2.0, ramp=0.4), model)
    assert not report.feasible
    assert check_feasible(make_profile("demanding"), model).feasible


def test_bad_input_names_the_field():
    with pytest.raises(ValueError, match="unknown profile 'nope'"):
        make_profile("nope")
    with pytest.raises(ValueError, match="ramp = -1.0"):
        make_profile("smooth", ramp=-1)
    with pytest.raises(ValueError, match="before the previous move ends"):
        SetPointSequence(0.0, [Move(0.0, 2.0, 1.0), Move(1.0, 1.0, 0.0)])
    assert set(PROFILES) >= {"smooth", "demanding", "square", "identification"}


def test_identification_profile_is_a_step_then_slow_ramps():
    profile = make_profile("identification", step=1.0, amplitude=0.5, ramp=3.0, joint=1)
    t = np.linspace(0.0, profile.duration, 3001)
    q, v, _ = profile.sample_many(t)
    assert not q[:, 0].any()                               # the other joint holds
    assert q[1, 1] == 1.0 and not v[t < 2.0, 1].any()      # a set-point step at t = 0
    assert np.abs(v[:, 1]).max() <= 2 * 1.0 / 3.0 + 1e-9   # ramps of 2·0.5 rad in 3 s
    assert q[-1, 1] == pytest.approx(1.0)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.05, 2.0), st.floats(0.0, 1.0), st.floats(-3.0, 3.0)),
                min_size=1, max_size=6))
def test_random_ramp_chains_are_continuous_and_bounded(moves):
    t, seq_moves, previous = 0.0, [], 0.0
    for duration, gap, target in moves:
        seq_moves.append(Move(t, duration, target))
        t += duration + gap
    seq = SetPointSequence(0.0, seq_moves)
    starts = [0.0] + [m.target for m in seq_moves[:-1]]
    # the jerk is at most 48·|Δθ|/T³ (at a ramp's ends); twice that bounds the change of
    # acceleration over ±eps
    jerk = max(96 * abs(m.target - p0) / m.duration ** 3 for m, p0 in zip(seq_moves, starts))
    eps = 1e-9
    for m in seq_moves:
        for tj in (m.t0, m.t0 + m.duration / 2, m.t0 + m.duration):
            left, right = np.array(seq.sample(tj - eps)), np.array(seq.sample(tj + eps))
            assert np.abs(left - right)[:2].max() < 1e-6
            assert abs(left[2] - right[2]) <= 2 * eps * jerk + 1e-9
        mid = seq.sample(m.t0 + m.duration / 2)
        assert abs(mid[1]) == pytest.approx(2 * abs(m.target - previous) / m.duration, abs=1e-9)
        previous = m.target


@pytest.mark.parametrize("name", ["computed_torque", "computed_torque_pinocchio"])
def test_the_computed_torque_stack_files_run_the_demanding_profile_at_its_defaults(name, model):
    """What the demo runs: ±0.8 rad in 1.1 s ramps, for which the inverse model needs about
    17 V and 22 V (the files' comments), within the amplifiers' 24 V."""
    from pathlib import Path

    import yaml

    from dd2lm.nodes.trajectory_node import TrajectoryParameters, build_profile
    from dd2lm.stack.launcher import node_block
    from dd2lm_control import interface
    from dd2lm_sim.schema import build

    path = Path(__file__).resolve().parents[2] / "config" / "stack" / f"{name}.yaml"
    block = node_block(yaml.safe_load(path.read_text()), interface.TRAJECTORY_NODE)
    p = build(TrajectoryParameters, block, str(path))
    assert p.profile == "demanding" and p.profile_options() == {}
    report = check_feasible(build_profile(p), model, warn=False)
    assert report.feasible
    assert report.peak_voltage == pytest.approx([17.0, 21.6], abs=0.3)
