"""Identification bags from the full simulated arm (dd2lm_sim.plant.Plant with stiction behind
dd2lm_sim.daq.SimulatedDaq, read through dd2lm_hw.calibration.Calibration).

The thesis identified each joint with the other motor or link detached
(§4.2.3). Here the joint not under test is held by a stiction band far
above any torque it sees, and a detached link is a near-massless one.
"""
from __future__ import annotations

import numpy as np

from dd2lm_control.bag import BagWriter, array_msg, joint_state_msg
from joint_sim import set_point

HELD = {"f1_1": 100.0, "f2_1": 100.0}, {"f1_2": 100.0, "f2_2": 100.0}


def configuration(params, name: str):
    """Parameters of one §4.2.3 test configuration: 'joint1', 'joint1-motor2' or 'joint2'."""
    if name == "joint1":
        return params.replace(mm=0.0, m2=1e-6, **HELD[1])
    if name == "joint1-motor2":
        return params.replace(m2=1e-6, **HELD[1])
    if name == "joint2":
        return params.replace(**HELD[0])
    raise ValueError(name)


def plant_run(params, joint: int, path, duration=12.0, rate=100.0, kp=13.0, kd=3.0, seed=0):
    """PD run of one joint on the simulated arm, written to a bag as the stack records it;
    returns the true plant states (t, q, v)."""
    from dd2lm_hw.calibration import Calibration
    from dd2lm_sim.daq import SimulatedDaq
    from dd2lm_sim.plant import Plant

    j = joint - 1
    plant = Plant(params, friction="stiction", backend="closed_form", integrator="rk4", substeps=10)
    q0 = np.zeros(2)
    q0[j] = -1.2
    plant.reset(q0, (0.0, 0.0))
    daq = SimulatedDaq(plant, params, seed=seed)
    cal = Calibration(params)
    n = int(round(duration * rate)) + 1
    true = np.empty((n, 2, 2))
    with BagWriter(path) as bag:
        for k in range(n):
            t = k / rate
            true[k] = plant.q, plant.v
            ai = daq.read_inputs()
            meas = cal.to_joint_state(ai)
            bag.write("joint_states", t, joint_state_msg(t, meas.q, meas.v))
            u = np.zeros(2)
            u[j] = np.clip(kp * (set_point(t) - meas.q[j]) - kd * meas.v[j], -24.0, 24.0)
            daq.write_outputs(cal.motor_to_dac(u))
            daq.advance(1.0 / rate)
            # the voltage the amplifier applied over the interval, as its monitor reads it
            bag.write("applied_voltage", t, array_msg(cal.motor_voltage(daq.read_inputs())))
    daq.close()
    return np.arange(n) / rate, true[:, 0], true[:, 1]
