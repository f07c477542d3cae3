"""The identification experiments of §4.2.3 as `dd2lm simulate` scenarios.

Three test configurations, each one motor driving its link along the
figure 4.3 set point under a PD controller tuned near critical damping:
``identification-joint1`` (first motor, first link only),
``identification-joint1-motor2`` (first link with the second motor on it)
and ``identification-joint2`` (second motor, second link). The thesis took
the links apart; the simulated arm keeps them, so a link that is absent is
made (almost) massless and the joint not under test is held still by a
stiction band far above any torque it sees. The runs use the simulated
hardware (quantised, noisy sensors, stiction) unless ``--arm model``.
"""
from __future__ import annotations

import numpy as np

from dd2lm_sim.signals import Reference

#: Arm-parameter overrides that hold the other joint still.
HOLD_JOINT1 = {"f1_1": 100.0, "f2_1": 100.0}
HOLD_JOINT2 = {"f1_2": 100.0, "f2_2": 100.0}

#: name -> (description, joint, arm overrides, (kp, kv) [V/rad, V·s/rad])
CONFIGURATIONS = {
    "identification-joint1": ("§4.2.3 tests 1-2: first motor with the first link only, figure 4.3 set point",
                              1, {"mm": 0.0, "m2": 1e-6, **HOLD_JOINT2}, (13.0, 3.0)),
    "identification-joint1-motor2": ("§4.2.3 tests 3-4: first motor, first link and second motor attached",
                                     1, {"m2": 1e-6, **HOLD_JOINT2}, (60.0, 14.0)),
    "identification-joint2": ("§4.2.3 tests 5-6: second motor with the second link, figure 4.3 set point",
                              2, dict(HOLD_JOINT1), (39.0, 6.0)),
}


class IdentificationSetPoint:
    """Figure 4.3-like set point for one joint [rad]: 0 for 1 s from a start at −1.2 rad (a fast
    move at high voltage), then a slow 0.8 rad sine of 5 s period with a 1 s dwell at 8 s
    (low speeds in both directions for the stiction levels); the other joints (of
    ``n_joints``) stay at 0. ``joint`` is 1-based."""

    name = "identification"
    duration = 12.0
    start = -1.2

    def __init__(self, joint: int, n_joints: int = 2):
        self.joint = joint
        self.n_joints = n_joints

    def _one(self, t: float):
        w = 2 * np.pi / 5.0
        if t < 1.0:
            return 0.0, 0.0, 0.0
        phase = (min(t, 8.0) - 1.0) if t <= 9.0 else t - 2.0
        if 8.0 < t <= 9.0:
            return 0.8 * np.sin(w * phase), 0.0, 0.0
        return 0.8 * np.sin(w * phase), 0.8 * w * np.cos(w * phase), -0.8 * w * w * np.sin(w * phase)

    def sample(self, t: float) -> Reference:
        q, v, a = np.zeros(self.n_joints), np.zeros(self.n_joints), np.zeros(self.n_joints)
        q[self.joint - 1], v[self.joint - 1], a[self.joint - 1] = self._one(float(t))
        return Reference(q, v, a)


def _builder(name: str):
    def build(model, opts):
        from dd2lm_control.controllers import make_controller
        from dd2lm_control.experiments.arms import ArmSpec, MeasurementNoise
        from dd2lm_control.experiments.loop import RunSpec

        _, joint, overrides, (kp, kv) = CONFIGURATIONS[name]
        gains = {"kp": [0.0, 0.0], "kv": [0.0, 0.0]}
        gains["kp"][joint - 1], gains["kv"][joint - 1] = kp, kv
        q0 = [0.0, 0.0]
        q0[joint - 1] = IdentificationSetPoint.start
        arm = ArmSpec(kind=opts.arm or "daq", friction="stiction", noise=MeasurementNoise())
        return [RunSpec(label=name.replace("identification-", ""), profile=IdentificationSetPoint(joint),
                        controller=make_controller("independent_joint", model, **gains),
                        feedback="measured", arm=arm, q0=tuple(q0),
                        rate=opts.rate or opts.chosen.identification_rate,
                        duration=opts.duration, seed=opts.seed, overrides=dict(overrides))]
    return build


SCENARIOS = {name: (cfg[0], _builder(name)) for name, cfg in CONFIGURATIONS.items()}
