"""The controller's run-time cross-check of its inverse model (issue 18 §5), ROS-free."""
import numpy as np
import pytest

from dd2lm_control.cores.model_check import ERROR, OK, OTHER, ModelCrossCheck
from dd2lm_sim.arm_model import build_arm_model

SAMPLES = [(np.array([0.3, -0.2]), np.array([0.5, 1.0]), np.array([2.0, -3.0])),
           (np.array([-1.1, 0.9]), np.array([-2.0, 0.4]), np.array([-5.0, 8.0]))]


def test_the_two_backends_agree_to_rounding(params, model):
    check = ModelCrossCheck(model, build_arm_model(params, OTHER[model.backend]), 1, 1e-6)
    for q, v, a in SAMPLES:
        assert check.sample(q, v, a) < 1e-10
    r = check.report()
    assert r.level == OK and check.checks == 2
    assert "bondgraph against pinocchio" in r.message


def test_a_wrong_model_raises_the_error_level(params, model):
    """The other model on a doubled link-2 mass (as a bad model file or overlay would give): a
    discrepancy of about m2·l2²/4·θ̈ N·m, far above the threshold, reported as ERROR."""
    wrong = build_arm_model(params.replace(m2=2 * params.arm.m2), "pinocchio")
    check = ModelCrossCheck(model, wrong, 1, 1e-6)
    q, v, a = SAMPLES[0]
    d = check.sample(q, v, a)
    assert d > 0.01
    r = check.report()
    assert r.level == ERROR and check.level == ERROR
    assert "disagree" in r.message and float(r.values["largest_discrepancy_nm"]) == pytest.approx(d, rel=1e-3)


def test_every_n_samples_and_off(params, model):
    other = build_arm_model(params, "pinocchio")
    check = ModelCrossCheck(model, other, 3, 1e-6)
    got = [check.sample(*SAMPLES[0]) is not None for _ in range(9)]
    assert got == [False, False, True] * 3 and check.checks == 3
    off = ModelCrossCheck(model, other, 0, 1e-6)
    assert all(off.sample(*SAMPLES[0]) is None for _ in range(5))
    assert off.report().level == OK and off.report().message == "model cross-check off"
    with pytest.raises(ValueError, match=r"cross_check_every = -1 .* >= 0"):
        ModelCrossCheck(model, other, -1, 1e-6)
    with pytest.raises(ValueError, match=r"cross_check_threshold = 0.0 is out of range: must be > 0 N\*m"):
        ModelCrossCheck(model, other, 1, 0.0)


def test_the_controller_node_default_schedules_it(params):
    """The node's default (every 10 samples) and its parameters build the check on the other backend."""
    from dd2lm.nodes.controller_node import CROSS_CHECK_EVERY, ControllerParameters, build_cross_check
    from dd2lm_sim.schema import build

    p = build(ControllerParameters, {"controller": "computed_torque"}, "test")
    assert p.cross_check_every == CROSS_CHECK_EVERY == 10
    model = build_arm_model(p.arm, p.model_backend)
    check = build_cross_check(p, model)
    assert check.other.backend == "pinocchio" and check.every == 10
