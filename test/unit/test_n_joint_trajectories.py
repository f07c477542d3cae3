"""Profiles for n joints: per-joint amplitudes and offsets, the antiphase pattern, the
identification profile of any joint, the feasibility check on the 3-link arm."""
import numpy as np
import pytest

from dd2lm_control.trajectories import check_feasible, make_profile
from three_link import three_link_arm


def test_demanding_profile_on_three_joints_with_amplitudes_and_offsets():
    p = make_profile("demanding", amplitude=[0.8, 0.4, 0.2], offset=[0.0, 0.5, -0.3])
    assert p.n_joints == 3
    t = np.arange(0.0, p.duration, 1e-3)
    q, v, a = p.sample_many(t)
    assert q.shape == v.shape == a.shape == (len(t), 3)
    centre = np.array([0.0, 0.5, -0.3])
    np.testing.assert_allclose(q.max(axis=0) - centre, [0.8, 0.4, 0.2], atol=1e-12)
    np.testing.assert_allclose(q.min(axis=0) - centre, [-0.8, -0.4, -0.2], atol=1e-12)
    np.testing.assert_allclose(q[0], centre)
    np.testing.assert_allclose(q[-1], centre)
    # joint 2 in antiphase with joints 1 and 3, each a quartic ramp of peak velocity 2·(2A)/T
    assert np.all(np.sign(q[:, 1] - 0.5) * np.sign(q[:, 0]) <= 0)
    assert np.all(np.sign(q[:, 2] + 0.3) * np.sign(q[:, 0]) >= 0)
    np.testing.assert_allclose(np.abs(v).max(axis=0), 2 * 2 * np.array([0.8, 0.4, 0.2]) / 1.1, rtol=1e-3)
    # the velocity is the derivative of the position (and the acceleration of the velocity)
    np.testing.assert_allclose(np.gradient(q, t, axis=0)[1:-1], v[1:-1], atol=2e-5)
    np.testing.assert_allclose(np.gradient(v, t, axis=0)[1:-1], a[1:-1], atol=0.1)
    ref, many = p.sample(1.234), p.sample_many([1.234])
    np.testing.assert_array_equal([ref.q, ref.v, ref.a], [m[0] for m in many])


def test_profile_sizes_and_bad_values():
    assert make_profile("smooth", n_joints=4).n_joints == 4
    assert make_profile("square", amplitude=0.3, n_joints=3).sample(0.6).q.tolist() == [0.3, -0.3, 0.3]
    assert make_profile("smooth").n_joints == 2                     # the DD2lm's
    with pytest.raises(ValueError, match=r"amplitude = \[0.1, 0.2\]: 2 values for 3 joints"):
        make_profile("demanding", amplitude=[0.1, 0.2], n_joints=3)
    with pytest.raises(ValueError, match=r"offset = \[0.0, 0.0, 0.0\]: 3 values for 2 joints"):
        make_profile("smooth", amplitude=[0.1, 0.2], offset=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="offset = .* must be finite"):
        make_profile("smooth", offset=np.nan)


def test_identification_profile_of_joint_3_of_4():
    p = make_profile("identification", joint=2, n_joints=4)
    q, v, _ = p.sample_many(np.arange(0.0, p.duration, 0.01))
    assert np.all(q[:, [0, 1, 3]] == 0.0) and np.all(v[:, [0, 1, 3]] == 0.0)
    assert q[:, 2].max() == pytest.approx(1.5) and q[:, 2].min() == pytest.approx(0.5)
    with pytest.raises(ValueError, match=r"joint = 4 must be 0 .. 3 \(of 4 joints\)"):
        make_profile("identification", joint=4, n_joints=4)


def test_feasibility_on_the_3_link_arm():
    """The 3-link arm's weak second motor (k2 = 0.044 N·m/A, holding links 2 and 3 against link
    1's accelerations) cannot follow 0.8 rad reversals within ±24 V; 0.3 rad on every joint it can."""
    arm = three_link_arm()
    with pytest.warns(UserWarning, match="profile 'demanding' needs"):
        hard = check_feasible(make_profile("demanding", n_joints=3), arm)
    assert not hard.feasible and hard.peak_voltage[1] > 24.0 and hard.peak_voltage.shape == (3,)
    mild = check_feasible(make_profile("demanding", amplitude=[0.3, 0.3, 0.3]), arm, warn=False)
    assert mild.feasible and mild.peak_voltage[1] > 10.0          # still demanding
