"""Reference runs of the whole arm for validation tests, integrated independently of
dd2lm_control.validation: scipy's solve_ivp (tight tolerances) over each sample
interval with the voltage held, friction-free or viscous."""
from __future__ import annotations

import json

import numpy as np
from scipy.integrate import solve_ivp

from dd2lm_control import interface
from dd2lm_control.bag import BagWriter, array_msg, joint_state_msg, reference_msg, string_msg
from dd2lm_sim.arm_model import build_arm_model


class PD:
    """Independent-joint PD, V = kp(θd − θ) − kv·θ̇, clamped to ±24 V (a test-local controller)."""

    def __init__(self, kp=(40.0, 10.0), kv=(8.0, 1.0)):
        self.kp, self.kv = np.array(kp), np.array(kv)

    def reset(self):
        pass

    def update(self, t, state, ref):
        return np.clip(self.kp * (ref.q - state.q) - self.kv * state.v, -24.0, 24.0)


def reference(t):
    """A smooth two-joint move (θd, θ̇d, θ̈d) with strong interaction."""
    w = 2 * np.pi / 2.5
    amp = np.array([1.0, -1.5])
    return amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w * w * np.sin(w * t)


def simulate_arm(params, friction="viscous", duration=2.0, rate=100.0, controller=None):
    """Closed-loop run: t, q, v at the samples and the voltage u held after each."""
    from dd2lm_sim.signals import JointState, Reference
    model = build_arm_model(params, "pinocchio")
    controller = controller or PD()
    n = int(round(duration * rate)) + 1
    t = np.arange(n) / rate
    x = np.zeros(4)
    q, v, u = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    for k in range(n):
        q[k], v[k] = x[:2], x[2:]
        u[k] = controller.update(t[k], JointState(q[k], v[k]), Reference(*reference(t[k])))
        if k + 1 < n:
            def xdot(_, y, uk=u[k]):
                return np.concatenate([y[2:], model.forward_from_voltage(y[:2], y[2:], uk, friction)])
            sol = solve_ivp(xdot, (t[k], t[k + 1]), x, method="DOP853", rtol=1e-11, atol=1e-12)
            x = sol.y[:, -1]
    return t, q, v, u


def write_arm_bag(path, t, q, v, u, config=None, t0=50.0):
    with BagWriter(path) as bag:
        if config is not None:
            bag.write(interface.CONFIG, t0, string_msg(json.dumps(config)))
        for k, tk in enumerate(t):
            bag.write(interface.JOINT_STATES, t0 + tk, joint_state_msg(t0 + tk, q[k], v[k]))
            bag.write(interface.REFERENCE, t0 + tk, reference_msg(t0 + tk, *reference(tk)))
            bag.write(interface.APPLIED_VOLTAGE, t0 + tk, array_msg(u[k]))
