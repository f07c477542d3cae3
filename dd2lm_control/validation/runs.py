"""Open- and closed-loop simulations of a recorded run (§4.3.1) and their agreement with it.

The model is the simulated plant (:class:`dd2lm_sim.plant.Plant`, RK4 with
stick-slip located inside the step) on an arm model built once, driven by
the armature voltages themselves: :func:`validation_plant` builds it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from dd2lm_sim.plant import Plant
from dd2lm_sim.signals import JointState, Reference

if TYPE_CHECKING:
    from dd2lm_control.validation.arm_record import ArmRecord


@dataclass(frozen=True)
class Simulation:
    """Simulated angles q (N, n) [rad], velocities v (N, n) [rad/s] of the n joints at the
    record's joint_states times t [s], and the voltages u (N, n) [V] applied from each t."""
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    u: np.ndarray


def validation_plant(model, friction: str = "stiction", max_step: float = 1e-3) -> Plant:
    """The plant validation simulates: ``model`` (an ArmModel) with ``friction``, RK4 steps of
    at most ``max_step`` [s], the voltages applied to the armatures as given (a recorded
    armature voltage has already passed the amplifier: no limits again)."""
    return Plant(model, friction=friction, integrator="rk4", max_step=max_step, amplifier=False)


def _check_gaps(t: np.ndarray, source: str, factor: float = 5.0) -> None:
    dt = np.diff(t)
    med = float(np.median(dt))
    big = np.flatnonzero(dt > factor * med)
    if len(big):
        k = big[0]
        raise ValueError(f"{source}: joint_states has a gap of {dt[k]:.4g} s at t = {t[k]:.4g} s "
                         f"(median sample interval {med:.4g} s); validation needs a gap-free run")


def open_loop(rec: ArmRecord, plant: Plant) -> Simulation:
    """Drive ``plant`` with the recorded voltages from the first measured state.

    Integration runs through every voltage sample (held until the next) and
    the state is taken at the joint_states times.
    """
    _check_gaps(rec.t, rec.source)
    t_end = rec.t[-1]
    breaks = np.union1d(rec.t, rec.t_u[(rec.t_u > rec.t[0]) & (rec.t_u < t_end)])
    held = np.clip(np.searchsorted(rec.t_u, breaks, side="right") - 1, 0, len(rec.t_u) - 1)
    want = np.searchsorted(breaks, rec.t)
    plant.reset(rec.q[0], rec.v[0], t=float(breaks[0]))
    nj = rec.q.shape[1]
    qs, vs = np.empty((len(breaks), nj)), np.empty((len(breaks), nj))
    qs[0], vs[0] = plant.q, plant.v
    for k in range(len(breaks) - 1):
        plant.step(breaks[k + 1] - breaks[k], rec.u[held[k]])
        qs[k + 1], vs[k + 1] = plant.q, plant.v
    return Simulation(rec.t, qs[want], vs[want], rec.u[held[want]])


def closed_loop(rec: ArmRecord, plant: Plant, controller) -> Simulation:
    """Feed the recorded reference through ``controller`` (``reset()``,
    ``update(t, JointState, Reference) -> volts``) and ``plant``, one controller
    update per joint_states sample, voltages held in between (figure 4.14)."""
    _check_gaps(rec.t, rec.source)
    qd, vd, ad = rec.reference_at(rec.t)
    controller.reset()
    plant.reset(rec.q[0], rec.v[0], t=float(rec.t[0]))
    n = len(rec.t)
    nj = rec.q.shape[1]
    qs, vs, us = np.empty((n, nj)), np.empty((n, nj)), np.empty((n, nj))
    for k in range(n):
        qs[k], vs[k] = plant.q, plant.v
        us[k] = controller.update(float(rec.t[k]), JointState(plant.q, plant.v),
                                  Reference(qd[k], vd[k], ad[k]))
        if k + 1 < n:
            plant.step(rec.t[k + 1] - rec.t[k], us[k])
    return Simulation(rec.t, qs, vs, us)


def agreement(measured: np.ndarray, simulated: np.ndarray) -> dict:
    """Per joint: RMS error and variance accounted for, VAF = (1 − var(y − ŷ)/var(y))·100 %."""
    err = measured - simulated
    rms = np.sqrt(np.mean(err ** 2, axis=0))
    var = np.var(measured, axis=0)
    vaf = np.where(var > 0, 100.0 * (1.0 - np.var(err, axis=0) / np.where(var > 0, var, 1.0)), np.nan)
    return {"rms": rms.tolist(), "vaf": vaf.tolist()}


def validate(rec: ArmRecord, plant, mode: str = "open-loop", controller=None):
    """Simulate ``rec`` on ``plant`` (a :class:`dd2lm_sim.plant.Plant`, normally
    :func:`validation_plant`) open or closed loop; returns (Simulation, metrics dict).

    Metrics: ``position`` and ``velocity``, each with per-joint ``rms``
    (rad, rad/s) and ``vaf`` (%).
    """
    if mode == "open-loop":
        s = open_loop(rec, plant)
    elif mode == "closed-loop":
        if controller is None:
            raise ValueError("closed-loop validation needs a controller")
        s = closed_loop(rec, plant, controller)
    else:
        raise ValueError(f"mode '{mode}' is not one of open-loop, closed-loop")
    return s, {"position": agreement(rec.q, s.q), "velocity": agreement(rec.v, s.v)}
