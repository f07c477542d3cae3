"""Open-loop simulation of one identified joint (§4.2.3 'Simulations').

As in the thesis the acceleration is computed at each voltage sample and
integrated by Euler's method, here with ``substeps`` Euler steps per sample
and stick-slip: a link at rest stays at rest while the motor torque lies in
[−f2, f1], and a velocity that would change sign within a step stops at zero.
"""
from __future__ import annotations

import numpy as np

from dd2lm_control.identification.result import IdentificationResult, MotorConstants


def simulate_joint(result: IdentificationResult, motor: MotorConstants, t, u, q0: float, v0: float,
                   substeps: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Angle [rad] and velocity [rad/s] at times t [s] for voltage u [V] held over each interval."""
    t, u = np.asarray(t, float), np.asarray(u, float)
    f1, f2 = result.f1 or 0.0, result.f2 or 0.0
    q, v = np.empty(len(t)), np.empty(len(t))
    q[0], v[0] = q0, v0
    qk, vk = q0, v0
    for k in range(len(t) - 1):
        h = (t[k + 1] - t[k]) / substeps
        for _ in range(substeps):
            tau = motor.k2 / motor.ra * (u[k] - motor.k3 * vk)
            if vk == 0.0 and -f2 <= tau <= f1:
                continue
            d = np.sign(vk) or np.sign(tau)
            a = (tau - result.B * vk - (f1 if d > 0 else -f2)) / result.I
            v_new = vk + a * h
            qk += h * vk
            vk = 0.0 if v_new * d < 0 else v_new
        q[k + 1], v[k + 1] = qk, vk
    return q, v
