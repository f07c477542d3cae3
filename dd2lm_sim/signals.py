"""The values that flow between the stack's parts, in SI units.

q: joint angles [rad] (each relative to the previous link); v: joint
velocities [rad/s]; a: joint accelerations [rad/s²]. Arrays have length n,
the model's number of joints (2 for the DD2lm), joint 1 first.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointState:
    """Measured or observed joint positions and velocities."""
    q: np.ndarray
    v: np.ndarray


@dataclass(frozen=True)
class Reference:
    """Desired positions, velocities and accelerations (θd, θ̇d, θ̈d)."""
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
