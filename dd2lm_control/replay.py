"""The observer run offline over a recorded bag (figure 5.8, §5.3.2 'Observer with Real Data').

At each tick of the replay rate the observer takes the latest measured joint
state and the voltage then applied, held over the tick, exactly as the
on-line observer does; a rate below the recording's shows what a slower
loop (the thesis's 34 Hz) would have observed. The comparison velocity for
joint 2 is also given as the differentiated angle, better conditioned than
the second tachometer (§5.3.2).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dd2lm_control import interface
from dd2lm_control.validation.arm_record import ArmRecord
from dd2lm_sim.signals import JointState


@dataclass(frozen=True)
class Replay:
    """Observer ticks t [s]; measured q, v and applied u held at each tick; observed
    q_obs, v_obs (N, 2); v_diff, the measured angle differentiated (N, 2)."""
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    u: np.ndarray
    q_obs: np.ndarray
    v_obs: np.ndarray
    v_diff: np.ndarray


def _held(times: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    k = np.clip(np.searchsorted(times, t + 1e-9, side="right") - 1, 0, len(times) - 1)
    return values[k]


def replay_observer(rec: ArmRecord, observer, rate: float | None = None) -> Replay:
    """Run ``observer`` (``reset(q, v)``, ``update(dt, JointState, volts) -> JointState``)
    over ``rec`` at ``rate`` [Hz] (default: at the joint_states samples), started at the
    first measured state."""
    if rate is None:
        t = rec.t.copy()
    else:
        if not rate > 0:
            raise ValueError(f"--rate = {rate!r} must be > 0 Hz")
        t = rec.t[0] + np.arange(int(np.floor((rec.t[-1] - rec.t[0]) * rate + 1e-9)) + 1) / rate
    if len(t) < 2:
        raise ValueError(f"{rec.source}: too few samples at {rate} Hz to replay")
    q, v, u = _held(rec.t, rec.q, t), _held(rec.t, rec.v, t), _held(rec.t_u, rec.u, t)
    observer.reset(q[0], v[0])
    est = JointState(q[0], v[0])
    q_obs, v_obs = np.empty_like(q), np.empty_like(v)
    for k in range(len(t)):
        q_obs[k], v_obs[k] = est.q, est.v
        if k + 1 < len(t):
            est = observer.update(float(t[k + 1] - t[k]), JointState(q[k], v[k]), u[k])
    return Replay(t, q, v, u, q_obs, v_obs, np.gradient(q, t, axis=0))


def replay_metrics(r: Replay) -> dict:
    """RMS of observed − measured velocity, observed − differentiated-angle velocity and
    observed − measured angle, per joint."""
    def rms(x):
        return np.sqrt(np.mean(x ** 2, axis=0)).tolist()
    return {"rms_v_obs_minus_measured": rms(r.v_obs - r.v), "rms_v_obs_minus_differentiated": rms(r.v_obs - r.v_diff),
            "rms_q_obs_minus_measured": rms(r.q_obs - r.q)}


def write_replay_bag(path: str | Path, r: Replay, rec: ArmRecord, records: list[dict]) -> Path:
    """A new bag: the held measurements, applied voltages, the replayed observer's
    estimates on observed_joint_states, the reference (if recorded) and the ``config``
    records (:mod:`dd2lm_control.run_config`), one message each."""
    import json

    from dd2lm_control.bag import BagWriter, array_msg, joint_state_msg, reference_msg, string_msg

    path = Path(path)
    if path.exists():
        raise ValueError(f"bag {path} already exists; choose another --out directory")
    ref = rec.reference_at(r.t) if rec.t_ref is not None else None
    with BagWriter(path) as bag:
        for record in records:
            bag.write(interface.CONFIG, float(r.t[0]), string_msg(json.dumps(record)))
        for k, t in enumerate(r.t):
            t = float(t)
            bag.write(interface.JOINT_STATES, t, joint_state_msg(t, r.q[k], r.v[k]))
            bag.write(interface.OBSERVED_JOINT_STATES, t, joint_state_msg(t, r.q_obs[k], r.v_obs[k]))
            bag.write(interface.APPLIED_VOLTAGE, t, array_msg(r.u[k]))
            if ref is not None:
                bag.write(interface.REFERENCE, t, reference_msg(t, ref[0][k], ref[1][k], ref[2][k]))
    return path


def plot_replays(out_dir: str | Path, replays: dict, subtitle: str = "") -> list[Path]:
    """Observed against measured and differentiated velocities (figures 5.9-5.11): one
    figure per pole set, and one of joint 2's observed velocity for all pole sets;
    ``subtitle`` names the recorded run (its configuration)."""
    from dd2lm_control.plotting import TIME_LABEL, joint_figure, pyplot, save, save_joint_figure, wrap

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for label, r in replays.items():
        fig, axes = joint_figure()
        for j, ax in enumerate(axes):
            ax.plot(r.t, r.v[:, j], color="0.7", lw=0.6, label="measured")
            ax.plot(r.t, r.v_diff[:, j], color="k", lw=0.6, ls=":", label="differentiated angle")
            ax.plot(r.t, r.v_obs[:, j], color="C1", lw=1.0, label="observed")
            ax.set_ylabel(f"link {j + 1} velocity [rad/s]")
        paths.append(save_joint_figure(fig, axes, f"observer replay, {label}",
                                       out / f"observer_{slug(label)}.png", subtitle))
    if len(replays) > 1:
        fig, ax = pyplot().subplots(figsize=(8, 4))
        first = next(iter(replays.values()))
        ax.plot(first.t, first.v_diff[:, 1], color="k", lw=0.6, ls=":", label="differentiated angle")
        for label, r in replays.items():
            ax.plot(r.t, r.v_obs[:, 1], lw=1.0, label=label)
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel("link 2 velocity [rad/s]")
        ax.set_title("effect of pole placement on the observed second link velocity (figure 5.11)"
                     + (f"\n{wrap(subtitle)}" if subtitle else ""), fontsize=9 if subtitle else 12)
        ax.legend(loc="best", fontsize=8)
        ax.grid(alpha=0.3)
        paths.append(save(fig, out / "observer_poles.png"))
    return paths


def slug(label: str) -> str:
    """A file-name part: letters, digits, '.', '+' and 'j' kept, every other run as one '_'
    (no commas, no leading dash): 'poles -10,-10,-10,-10' -> 'poles_10_10_10_10' (a pole's
    real part is negative, so its sign says nothing)."""
    import re
    return re.sub(r"[^A-Za-z0-9.+]+", "_", label).strip("_.")

