"""A recorded run of the whole arm, read from a bag for validation and reports."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dd2lm_control import interface
from dd2lm_control.bag import BagError, read_topics, topic_name
from dd2lm_control.run_config import RunConfig, read_config


@dataclass(frozen=True)
class ArmRecord:
    """Measured joint angles q (N, n) [rad] and velocities v (N, n) [rad/s] of the n joints
    at times t [s] from the run's start (the samples' stamps); applied voltages u (M, n) [V] at the
    ticks t_u, each held until the next; the reference (θd, θ̇d, θ̈d) at t_ref, observed
    states at t_obs and the commanded voltages u_cmd at t_cmd (the stamp of the state
    each answered) if recorded; the run's configuration (its ``config`` records)."""
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    t_u: np.ndarray
    u: np.ndarray
    t_ref: np.ndarray | None = None
    q_ref: np.ndarray | None = None
    v_ref: np.ndarray | None = None
    a_ref: np.ndarray | None = None
    t_obs: np.ndarray | None = None
    q_obs: np.ndarray | None = None
    v_obs: np.ndarray | None = None
    t_cmd: np.ndarray | None = None
    u_cmd: np.ndarray | None = None
    config: RunConfig = field(default_factory=RunConfig)
    source: str = "bag"

    def reference_at(self, t: np.ndarray):
        """(θd, θ̇d, θ̈d) held from the last reference sample at or before each t."""
        if self.t_ref is None:
            raise BagError(f"{self.source} has no topic {topic_name('reference')} (needed for closed loop)")
        k = np.clip(np.searchsorted(self.t_ref, t + 1e-9, side="right") - 1, 0, len(self.t_ref) - 1)
        return self.q_ref[k], self.v_ref[k], self.a_ref[k]


def _topics(path: Path) -> set[str]:
    from rosbags.highlevel import AnyReader

    from dd2lm_control.bag import TYPESTORE
    try:
        with AnyReader([path], default_typestore=TYPESTORE) as reader:
            return {c.topic for c in reader.connections if c.msgcount > 0}
    except Exception as exc:
        raise BagError(f"cannot read bag {path}: {exc}") from exc


#: the fewest joints of an arm record (a planar arm of two links or more)
MIN_JOINTS = 2


def _joints(name: str, x: np.ndarray, path, n: int) -> np.ndarray:
    """The first ``n`` (the joints') columns of a topic's values, checked."""
    need = max(n, MIN_JOINTS)
    if x.ndim != 2 or x.shape[1] < need:
        raise BagError(f"bag {path}: {topic_name(name)} needs {need} joints per message, has "
                       f"{x.shape[1] if x.ndim == 2 else 0}")
    if not np.all(np.isfinite(x)):
        raise BagError(f"bag {path}: {topic_name(name)} contains NaN or infinite values")
    return x[:, :n]


def arm_record_from_bag(path: str | Path) -> ArmRecord:
    """Read joint_states and applied_voltage (required), reference, observed_joint_states,
    voltage_command and config (when present) from a bag; the start-up handshake of a
    real-time run is left out (:func:`dd2lm_control.bag.read_topics`)."""
    path = Path(path)
    wanted = [interface.JOINT_STATES, interface.APPLIED_VOLTAGE]
    present = _topics(path) if path.exists() else set()
    optional = [n for n in (interface.REFERENCE, interface.OBSERVED_JOINT_STATES, interface.VOLTAGE_COMMAND)
                if topic_name(n) in present]
    data = read_topics(path, wanted + optional)
    js, av = data[interface.JOINT_STATES], data[interface.APPLIED_VOLTAGE]
    position = js.values["position"]
    n = position.shape[1] if position.ndim == 2 else 0     # the joints: joint_states' width
    if js.values["velocity"].ndim != 2 or js.values["velocity"].shape[1] < max(n, MIN_JOINTS):
        raise BagError(f"bag {path}: {topic_name('joint_states')} has no velocities")

    def columns(name, x):
        return _joints(name, x, path, n)
    rec = dict(t=js.t, q=columns(interface.JOINT_STATES, position),
               v=columns(interface.JOINT_STATES, js.values["velocity"]),
               t_u=av.t, u=columns(interface.APPLIED_VOLTAGE, av.values["data"]), source=str(path))
    if interface.REFERENCE in data:
        r = data[interface.REFERENCE]
        rec.update(t_ref=r.t, q_ref=columns(interface.REFERENCE, r.values["position"]),
                   v_ref=columns(interface.REFERENCE, r.values["velocity"]),
                   a_ref=columns(interface.REFERENCE, r.values["acceleration"]))
    if interface.OBSERVED_JOINT_STATES in data:
        o = data[interface.OBSERVED_JOINT_STATES]
        rec.update(t_obs=o.t, q_obs=columns(interface.OBSERVED_JOINT_STATES, o.values["position"]),
                   v_obs=columns(interface.OBSERVED_JOINT_STATES, o.values["velocity"]))
    if interface.VOLTAGE_COMMAND in data:
        c = data[interface.VOLTAGE_COMMAND]
        rec.update(t_cmd=c.t, u_cmd=columns(interface.VOLTAGE_COMMAND, c.values["data"]))
    rec["config"] = read_config(path) if topic_name(interface.CONFIG) in present else RunConfig()
    if len(rec["t"]) < 2:
        raise BagError(f"bag {path}: too few samples: {topic_name('joint_states')} has {len(rec['t'])} "
                       "message(s), need at least 2")
    return ArmRecord(**rec)

