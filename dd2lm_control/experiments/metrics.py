"""Figures of merit of a run: tracking error, estimate quality, effort, saturation."""
from __future__ import annotations

import numpy as np


def _rms(x, axis=0) -> np.ndarray:
    return np.sqrt(np.mean(np.square(x), axis=axis))


def metrics(result, settle: float = 0.0) -> dict:
    """Per-joint metrics [joint1, joint2] from time ``settle`` [s] on.

    rms/max position error θd − θ [rad] (true arm state), RMS velocity
    error of the measurement and of the observer estimate against the true
    velocity [rad/s], RMS applied voltage [V], and the fraction of samples
    whose command is at the ±v_max limit.
    """
    keep = result.t >= settle
    err = (result.q_ref - result.q)[keep]
    out = {
        "rms_position_error_rad": _rms(err).tolist(),
        "max_position_error_rad": np.abs(err).max(axis=0).tolist(),
        "rms_velocity_error_rad_s": _rms((result.v_ref - result.v)[keep]).tolist(),
        "rms_measured_velocity_noise_rad_s": _rms((result.v_meas - result.v)[keep]).tolist(),
        "rms_voltage_V": _rms(result.u_applied[keep]).tolist(),
        "saturated_fraction": np.mean(np.abs(result.u_cmd[keep]) >= 0.999 * result.v_max, axis=0).tolist(),
    }
    if result.v_obs is not None:
        out["rms_velocity_estimate_error_rad_s"] = _rms((result.v_obs - result.v)[keep]).tolist()
        out["rms_position_estimate_error_rad"] = _rms((result.q_obs - result.q)[keep]).tolist()
    return out
