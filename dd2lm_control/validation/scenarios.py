"""The model-validation experiments of §4.3.1 (tests 7-10) as `dd2lm simulate` scenarios.

"Each test lasted for five seconds at a sample rate of 100Hz"; the links
follow four set-point trajectories (figure 4.13): tests 7, 8 and 9 "chosen
to induce high link interactions", test 10 "a more typical manipulator
move", under "a simple independent joint proportional and derivative (or
velocity) controller tuned to give an approximately critically damped
response for each joint". Figure 4.13 is not reproduced in the text, so the
set points here are a reconstruction of that description: fast antiphase
moves of both links (7), link 1 moving with link 2 held (8), link 2 moving
with link 1 held (9), a slower move of both the same way (10). The
controller is table 5.1's PD (the gains the thesis tuned the same way,
ζ ≈ 1 per joint) on the measured velocities through the 10 Hz tachometer
filters of §3.3 ("the apparent delay of the actual data ... is due to the
phase delay of the second order Butterworth filters", §4.3.2). The arm is
the simulated hardware with stiction.
"""
from __future__ import annotations

from dd2lm_control.trajectories import JointProfile, Move, SetPointSequence

DURATION = 5.0
#: test -> (description, joint 1 moves, joint 2 moves): (t0 [s], duration [s], target [rad])
TESTS = {
    7: ("antiphase moves of both links", [(0.5, 0.6, 1.0), (2.5, 0.6, 0.0)],
        [(0.5, 0.6, -1.2), (2.5, 0.6, 0.0)]),
    8: ("link 1 moves, link 2 holds", [(0.5, 0.6, -1.0), (2.5, 0.6, 0.5)], []),
    9: ("link 2 moves, link 1 holds", [], [(0.5, 0.5, 1.2), (2.5, 0.5, -0.6)]),
    10: ("a typical move of both links", [(0.5, 1.5, 0.6)], [(0.5, 1.5, 0.4)]),
}


def validation_profile(test: int) -> JointProfile:
    """The set points of validation test ``test`` (7-10), 5 s."""
    _, j1, j2 = TESTS[test]
    joints = [SetPointSequence(0.0, [Move(*m) for m in moves]) for moves in (j1, j2)]
    return JointProfile(f"validation-test{test}", joints, duration=DURATION)


def _builder(test: int):
    def build(model, opts):
        from dd2lm_control import gains as G
        from dd2lm_control.controllers import make_controller
        from dd2lm_control.experiments.arms import ArmSpec, MeasurementNoise
        from dd2lm_control.experiments.loop import RunSpec
        from dd2lm_control.filters import TACHOMETER_CUTOFF_HZ

        p = opts.chosen
        arm = ArmSpec(kind=opts.arm or "daq", friction="stiction", noise=MeasurementNoise())
        rate = opts.rate or p.validation_rate
        return [RunSpec(label=f"test {test}", profile=validation_profile(test),
                        controller=make_controller("independent_joint", model, **G.TABLE_5_1),
                        feedback="measured", arm=arm, rate=rate, duration=opts.duration,
                        seed=opts.seed, velocity_filter_hz=TACHOMETER_CUTOFF_HZ,
                        differentiate=tuple(opts.differentiate or (False, False)))]
    return build


SCENARIOS = {f"validation-test{k}": (f"§4.3.1 test {k}: {d}, table 5.1 PD, 10 Hz tachometer filters (fig 4.13)",
                                     _builder(k))
             for k, (d, _, _) in TESTS.items()}
