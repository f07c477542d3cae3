"""Feedback gains: the thesis's tables and the critically damped rule (eq 6.40).

Independent-joint gains act on volts (eq 5.27): kp [V/rad], kv [V·s/rad].
Computed-torque gains act on the augmented acceleration (eq 6.4): kp [1/s²],
kv [1/s]. Gains are per joint, ordered joint1, joint2, ...; the tables are
the DD2lm's two joints.
"""
from __future__ import annotations

import math

import numpy as np

#: Table 5.1: PD gains used with the observer in chapter 5 [V/rad, V·s/rad].
TABLE_5_1 = {"kp": (100.0, 132.0), "kv": (30.0, 28.0)}
#: Table 6.1, independent joint controller (with and without velocity feed-forward).
TABLE_6_1_INDEPENDENT = {"kp": (35.0, 20.0), "kv": (17.0, 4.0)}
#: Table 6.1, computed torque controller on the real arm [1/s², 1/s].
TABLE_6_1_COMPUTED_TORQUE = {"kp": (25.0, 40.0), "kv": (10.0, 6.0)}
#: §6.4.2: the simulated computed torque controller, critically damped.
SIMULATED_COMPUTED_TORQUE = {"kp": (25.0, 25.0), "kv": (10.0, 10.0)}


def critically_damped_kv(kp) -> np.ndarray:
    """kv = 2·√kp for ë + kv·ė + kp·e = 0 to be critically damped (eq 6.40)."""
    kp = np.asarray(kp, float)
    if np.any(~np.isfinite(kp)) or np.any(kp < 0):
        raise ValueError(f"kp = {kp.tolist()} must be finite and >= 0 1/s²")
    return 2.0 * np.sqrt(kp)


def gains_for_bandwidth(wn, zeta: float = 1.0, n_joints: int = 2) -> dict[str, tuple[float, ...]]:
    """kp = ωn², kv = 2ζωn for the error dynamics s² + kv·s + kp (eq 6.38-6.39); ωn [rad/s],
    one for every joint (``n_joints`` of them) or one per joint."""
    wn = np.asarray(wn, float)
    wn = np.broadcast_to(wn, (n_joints,)) if wn.ndim == 0 else wn.ravel()
    if np.any(~np.isfinite(wn)) or np.any(wn <= 0) or not (math.isfinite(zeta) and zeta > 0):
        raise ValueError(f"wn = {wn.tolist()} rad/s and zeta = {zeta} must be > 0")
    return {"kp": tuple(float(w * w) for w in wn), "kv": tuple(float(2 * zeta * w) for w in wn)}


def per_joint(name: str, value, n_joints: int) -> tuple[float, ...]:
    """A gain of each of ``n_joints`` joints, finite and >= 0; one number applies to every joint."""
    try:
        arr = np.asarray(value, float)
    except (TypeError, ValueError):
        arr = np.array([np.nan])
    if arr.ndim == 0:
        arr = np.broadcast_to(arr, (n_joints,))
    if arr.shape != (n_joints,) or np.any(~np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"gain {name} = {value!r} must be one number or {n_joints} (one per "
                         "joint), each finite and >= 0")
    return tuple(float(x) for x in arr)
