"""The arm as a rigid-body model: URDF text and the Pinocchio model built from it.

Two revolute-z joints in the horizontal plane (no gravity); links are uniform
rods (inertia m·l²/12 about a centre of mass at mid-length); the second motor
is a point mass at the end of link 1; joint 2's angle is relative to link 1.
The URDF is the single source: :func:`build_model` parses it, so the model
RViz loads and the one the stack computes with are the same.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from dd2lm_sim.params import Params

JOINT_NAMES = ("joint1", "joint2")


def _inertial(mass: float, com_x: float, izz: float, iyy: float | None = None) -> str:
    iyy = izz if iyy is None else iyy
    return (f'    <inertial>\n'
            f'      <origin xyz="{com_x!r} 0 0" rpy="0 0 0"/>\n'
            f'      <mass value="{mass!r}"/>\n'
            f'      <inertia ixx="0" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/>\n'
            f'    </inertial>\n')


def _rod_visual(length: float) -> str:
    return (f'    <visual>\n'
            f'      <origin xyz="{length / 2!r} 0 0" rpy="0 0 0"/>\n'
            f'      <geometry><box size="{length!r} 0.025 0.025"/></geometry>\n'
            f'    </visual>\n')


def _fixed_mass(name: str, parent: str, x: float, mass: float, izz: float) -> str:
    """A body rigidly attached to ``parent`` at ``x`` along it (a point mass if izz=0)."""
    return (f'  <link name="{name}">\n{_inertial(mass, 0.0, izz)}  </link>\n'
            f'  <joint name="{name}_mount" type="fixed">\n'
            f'    <parent link="{parent}"/><child link="{name}"/>\n'
            f'    <origin xyz="{x!r} 0 0" rpy="0 0 0"/>\n'
            f'  </joint>\n')


def urdf(params: Params) -> str:
    """URDF of the arm for these parameters (SI units, z up, links along x at q = 0)."""
    a = params.arm
    rods = [(a.l1, a.m1), (a.l2, a.m2)]
    parts = ['<?xml version="1.0"?>\n<robot name="dd2lm">\n',
             '  <link name="base"/>\n']
    parent, origin_x = "base", 0.0
    for i, (length, mass) in enumerate(rods, start=1):
        link = f"link{i}"
        izz = mass * length ** 2 / 12.0
        parts.append(f'  <link name="{link}">\n{_inertial(mass, length / 2, izz)}'
                     f'{_rod_visual(length)}  </link>\n')
        parts.append(f'  <joint name="joint{i}" type="revolute">\n'
                     f'    <parent link="{parent}"/><child link="{link}"/>\n'
                     f'    <origin xyz="{origin_x!r} 0 0" rpy="0 0 0"/>\n'
                     f'    <axis xyz="0 0 1"/>\n'
                     f'    <limit lower="-1e3" upper="1e3" effort="{params.motor.k2[i - 1] * params.amplifier.i_peak!r}" velocity="100"/>\n'
                     f'  </joint>\n')
        if a.rotor_inertia:
            parts.append(_fixed_mass(f"rotor{i}", link, 0.0, 0.0, (a.jr1, a.jr2)[i - 1]))
        parent, origin_x = link, length
    if a.mm > 0:
        parts.append(_fixed_mass("motor2", "link1", a.l1, a.mm, 0.0))
    parts.append("</robot>\n")
    return "".join(parts)


class PinocchioArm:
    """Rigid-body dynamics of the arm through Pinocchio (no friction, no motors).

    Arrays are joint-space vectors of length 2: q [rad], v [rad/s],
    a [rad/s²], tau [N·m].
    """

    def __init__(self, params: Params):
        self.params = params
        self.model = pin.buildModelFromXML(urdf(params))
        self.model.gravity.linear[:] = 0.0
        self.data = self.model.createData()

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia matrix M(q) [kg·m²], symmetric."""
        M = pin.crba(self.model, self.data, np.asarray(q, dtype=float))
        return np.triu(M) + np.triu(M, 1).T

    def bias(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Coriolis and centrifugal torques c(q, v) [N·m]."""
        return pin.nonLinearEffects(self.model, self.data, np.asarray(q, float),
                                    np.asarray(v, float)).copy()

    def inverse(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Joint torques for accelerations a (RNEA) [N·m]."""
        return pin.rnea(self.model, self.data, np.asarray(q, float),
                        np.asarray(v, float), np.asarray(a, float)).copy()

    def forward(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations for torques tau (ABA) [rad/s²]."""
        return pin.aba(self.model, self.data, np.asarray(q, float),
                       np.asarray(v, float), np.asarray(tau, float)).copy()

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic energy ½ vᵀ M(q) v [J]."""
        return float(pin.computeKineticEnergy(self.model, self.data,
                                              np.asarray(q, float), np.asarray(v, float)))
