"""Voltage-driven d.c. motor without inductance (figure 2.19, eq 6.36).

The motor acts on the relative joint velocity q̇ [rad/s]; k2 [N·m/A] is both
torque and back-emf constant, ra [Ω] the armature resistance.
"""
from __future__ import annotations

import numpy as np


def torque_from_voltage(u, qdot, k2, ra):
    """Motor torque τ = k2/ra·(u − k2·q̇) [N·m] for armature voltage u [V]."""
    k2 = np.asarray(k2, float)
    return k2 / np.asarray(ra, float) * (np.asarray(u, float) - k2 * np.asarray(qdot, float))


def voltage_from_torque(tau, qdot, k2, ra):
    """Armature voltage v = ra/k2·τ + k2·q̇ [V] that yields torque τ [N·m] (eq 6.36)."""
    k2 = np.asarray(k2, float)
    return np.asarray(ra, float) / k2 * np.asarray(tau, float) + k2 * np.asarray(qdot, float)


def current_from_voltage(u, qdot, k2, ra):
    """Armature current i = (u − k2·q̇)/ra [A]."""
    return (np.asarray(u, float) - np.asarray(k2, float) * np.asarray(qdot, float)) / np.asarray(ra, float)
