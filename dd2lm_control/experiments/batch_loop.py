"""One closed-loop run of :func:`~dd2lm_control.experiments.run` for N arms at once.

``run_batch(spec, model, params_list, seeds)`` runs the loop of ``spec`` —
profile → controller → arm → observer, in :func:`loop.run`'s order — once
per arm of ``params_list`` (each arm its own parameters, and with
``model_values`` its own numbers of ``model``'s file, :mod:`dd2lm_sim.arm_variant`;
the controller and the observer keep ``model``'s, the nominal ones), every arm
of ``model``'s n joints advanced in the
same step: :class:`~dd2lm_sim.plant_batch.BatchPlant`, the controller's
:func:`~dd2lm_control.controllers_batch.batch_law` and the
:class:`~dd2lm_control.observer.batch.BatchObserver`. Arm ``i``'s
measurement noise is drawn from its own generator seeded ``seeds[i]``, as
the model arm of a scalar run with ``spec.seed = seeds[i]`` draws it, so
arm ``i`` gives that run's result (the unit test checks 1e-9).

The loop of the model arm (ideal measurements plus white noise) without a
CONIC link, input filters or differentiated velocities; other specs are
refused by name.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class BatchResult:
    """Per arm: RMS, largest and final tracking error θd − θ [rad], (N, n) each for n joints;
    with ``record``, t (steps,) [s] and the true and observed angles q, q_obs (N, steps, n) [rad]."""
    rms_error: np.ndarray
    max_error: np.ndarray
    final_error: np.ndarray
    t: np.ndarray | None = None
    q: np.ndarray | None = None
    q_obs: np.ndarray | None = None


def check_batchable(spec) -> None:
    """A ValueError naming the first field of ``spec`` the batch loop does not run."""
    refused = [("arm.kind", spec.arm.kind, spec.arm.kind != "model", "'model'"),
               ("link", spec.link, spec.link is not None, "None"),
               ("velocity_filter_hz", spec.velocity_filter_hz, bool(spec.velocity_filter_hz), "None"),
               ("observer_filter_hz", spec.observer_filter_hz, bool(spec.observer_filter_hz), "None"),
               ("differentiate", spec.differentiate, any(spec.differentiate), "(False, False)"),
               ("observer_voltage", spec.observer_voltage, spec.observer_voltage != "applied", "'applied'")]
    for name, value, bad, allowed in refused:
        if bad:
            raise ValueError(f"run '{spec.label}': {name} = {value!r}; the batch loop runs {name} = {allowed}")


def run_batch(spec, model, params_list, seeds, record: bool = False, model_values=None) -> BatchResult:
    """Run ``spec`` for every arm of ``params_list`` (see module doc); ``seeds``: one per arm;
    ``model_values``: per arm, numbers for ``model``'s file's parameters (None: the file's)."""
    from dd2lm_control.controllers_batch import batch_law
    from dd2lm_control.experiments.loop import _observer, _per_joint
    from dd2lm_control.observer.batch import BatchObserver
    from dd2lm_sim.plant_batch import BatchPlant

    check_batchable(spec)
    params_list = list(params_list)
    n_arms = len(params_list)
    if len(seeds) != n_arms:
        raise ValueError(f"seeds: {len(seeds)} given for {n_arms} arms")
    dt = 1.0 / spec.rate
    duration = spec.profile.duration if spec.duration is None else spec.duration
    steps = int(round(duration / dt)) + 1
    t_axis = np.arange(steps) * dt
    plant = BatchPlant(params_list, spec.arm.friction, "rk4", int(spec.arm.substeps),
                       model.model_file, spec.arm.amplifier, model_values)
    nj = spec.controller.n_joints
    q0, v0 = _per_joint("q0", spec.q0, nj), _per_joint("v0", spec.v0, nj)
    plant.reset(q0, v0)
    law = batch_law(spec.controller)
    observer = None
    if spec.observer is not None:
        observer = BatchObserver(_observer(model, spec.observer), n_arms)
        observer.reset(q0 if spec.observer_q0 is None else _per_joint("observer_q0", spec.observer_q0, nj),
                       v0 if spec.observer_v0 is None else _per_joint("observer_v0", spec.observer_v0, nj))
    noise = _noise(spec.arm.noise, t_axis, seeds, nj)
    sq = np.zeros((n_arms, nj))
    worst = np.zeros((n_arms, nj))
    rec_q = np.zeros((n_arms, steps, nj)) if record else None
    rec_o = np.zeros((n_arms, steps, nj)) if record and observer is not None else None
    err = np.zeros((n_arms, nj))
    for k in range(steps):
        t = float(t_axis[k])
        q, v = plant.q, plant.v
        if noise is None or noise[2][k] < 0:
            qm, vm = q, v
        else:
            zq, zv, at, nq, nv = noise
            qm, vm = q + nq * zq[:, at[k]], v + nv * zv[:, at[k]]
        ref = spec.profile.sample(t)
        if observer is not None:
            q_est, v_est = observer.estimate()
            if rec_o is not None:
                rec_o[:, k] = q_est
        if spec.feedback == "true":
            u = law(t, q, v, ref)
        elif spec.feedback == "measured":
            u = law(t, qm, vm, ref)
        else:
            u = law(t, qm, v_est, ref)
        plant.step(dt, u)
        if observer is not None:
            observer.update(dt, qm, vm, plant.applied_voltage)
        err = ref.q - q
        sq += err * err
        np.maximum(worst, np.abs(err), out=worst)
        if record:
            rec_q[:, k] = q
    return BatchResult(np.sqrt(sq / steps), worst, np.abs(err), t_axis if record else None, rec_q, rec_o)


def _noise(noise, t_axis, seeds, n_joints: int):
    """(z_q, z_v, at, nq, nv): standard normal draws (N, noisy samples, n) for the angles and
    velocities, ``at[k]`` the draw of sample k (−1 before the noise starts), the std values;
    None for a quiet arm. Arm i's draws are those of ``default_rng(seeds[i])``, two pairs per
    noisy sample in the order the model arm draws them (angles, then velocities)."""
    nq, nv = np.asarray(noise.q, float), np.asarray(noise.v, float)
    if not (np.any(nq > 0) or np.any(nv > 0)):
        return None
    noisy = t_axis >= noise.start - 1e-12
    count = int(noisy.sum())
    zq = np.zeros((len(seeds), count, n_joints))
    zv = np.zeros((len(seeds), count, n_joints))
    for i, seed in enumerate(seeds):
        draws = np.random.default_rng(seed).standard_normal((count, 2, n_joints))
        zq[i], zv[i] = draws[:, 0], draws[:, 1]
    at = np.full(len(t_axis), -1)
    at[noisy] = np.arange(count)
    return zq, zv, at, nq, nv
