"""The §4.2.3 identification experiments as scenarios: simulate, then identify from the bag."""
import pytest

from dd2lm_control.experiments import ScenarioOptions, build_runs, run_scenario
from dd2lm_control.identification import identify, motor_constants, record_from_bag

# (scenario, joint, velocity signal, true I [kg·m²] from the parameters, f tolerance)
CASES = [
    ("identification-joint1", 1, "measured", lambda a: a.m1 * a.l1 ** 2 / 3, 0.15),
    # heavy link at one speed level: B and the Coulomb levels trade off (B < 0, f high)
    ("identification-joint1-motor2", 1, "measured", lambda a: a.m1 * a.l1 ** 2 / 3 + a.mm * a.l1 ** 2, 0.25),
    # the second tachometer is too noisy: differentiate the angle (§4.2.4)
    ("identification-joint2", 2, "angle", lambda a: a.m2 * a.l2 ** 2 / 3, 0.15),
]


@pytest.mark.parametrize("scenario, joint, velocity, inertia, f_tol", CASES)
def test_scenario_bag_identifies_its_joint(params, model, tmp_path, scenario, joint, velocity, inertia, f_tol):
    report, _ = run_scenario(scenario, model, ScenarioOptions(rate=100.0), tmp_path, plots=False)
    bag = next(f for f in report["runs"][0]["files"] if f.endswith("bag"))
    spec = build_runs(scenario, model, ScenarioOptions(rate=100.0))[0]
    arm_params = params.replace(**spec.overrides)
    assert report["runs"][0]["config"]["arm_overrides"] == spec.overrides
    j = joint - 1
    for method in ("svf", "svd"):
        r = identify(record_from_bag(bag, joint), motor_constants(arm_params, joint), method, velocity=velocity)
        assert r.I == pytest.approx(inertia(params.arm), rel=0.05)
        assert r.f1 == pytest.approx(params.friction.f1[j], rel=f_tol)
        assert r.f2 == pytest.approx(params.friction.f2[j], rel=f_tol)
    linear = identify(record_from_bag(bag, joint), motor_constants(arm_params, joint), "linear", velocity=velocity)
    assert linear.B > params.friction.B[j] + 0.01


def test_other_joint_is_held_still(model):
    from dd2lm_control.experiments import run
    for scenario, joint, *_ in CASES:
        spec = build_runs(scenario, model, ScenarioOptions(rate=100.0, duration=3.0))[0]
        result = run(spec, model)
        other = 2 - joint
        assert abs(result.q[:, other]).max() == 0.0
        assert abs(result.q[:, joint - 1]).max() > 0.5
