"""The controller's feedback velocity [rad/s], one sample at a time (no ROS).

Sources (:data:`VELOCITY_SOURCES`):

- ``observed``: the observer's estimate (§5.4.1, with the measured angles, as the offline loop);
- ``measured``: the tachometers;
- ``differentiated``: the backward difference of the measured angles (0 at the first sample).

``filter_hz`` > 0 runs the velocity through a second-order Butterworth
low-pass at the sample rate (§3.3).
"""
from __future__ import annotations

import numpy as np

from dd2lm_control.filters import ButterworthLowPass
from dd2lm_sim.signals import JointState

#: name -> what the velocity is
VELOCITY_SOURCES = {
    "observed": "the observer's estimate",
    "measured": "the tachometers",
    "differentiated": "backward difference of the measured angles",
}


class FeedbackVelocity:
    """``velocity(stamp, state, observed)`` [rad/s] of one commanded sample."""

    def __init__(self, source: str, filter_hz: float = 0.0, rate_hz: float = 1000.0):
        if source not in VELOCITY_SOURCES:
            raise ValueError(f"velocity source '{source}' is not one of {', '.join(VELOCITY_SOURCES)}")
        self.source = source
        self.filter = ButterworthLowPass(filter_hz, rate_hz) if filter_hz > 0 else None
        self._prev_q: tuple[int, np.ndarray] | None = None  # (stamp [ns], q) of the last sample

    def __call__(self, stamp: int, state: JointState, observed: JointState | None) -> np.ndarray:
        if self.source == "observed":
            v = observed.v
        elif self.source == "measured":
            v = state.v
        else:
            prev = self._prev_q
            v = np.zeros(len(state.q)) if prev is None else (state.q - prev[1]) / ((stamp - prev[0]) * 1e-9)
            self._prev_q = (stamp, state.q)
        return self.filter.step(v) if self.filter is not None else v
