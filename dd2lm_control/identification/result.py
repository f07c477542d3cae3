"""The identified joint and the motor constants the identification needs."""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from dd2lm_control.identification.joint_record import IdentificationError


@dataclass(frozen=True)
class MotorConstants:
    """Known motor constants of one joint: k2 torque constant [N·m/A], k3 back-emf
    constant [V·s/rad] (= k2 in SI), ra armature resistance [Ω]."""
    k2: float
    k3: float
    ra: float


def _check_joint(joint: int, n: int, source: str) -> None:
    if not 1 <= joint <= n:
        raise IdentificationError(f"joint {joint} is out of range: must be "
                                  f"{'1 or 2' if n == 2 else f'1..{n}'} ({source} has {n} joints)")


def motor_constants(params, joint: int) -> MotorConstants:
    """k2, k3 = k2 and ra of joint ``joint`` (1-based) from :class:`dd2lm_sim.params.Params`."""
    _check_joint(joint, len(params.motor.k2), "the parameters")
    k2 = params.motor.k2[joint - 1]
    return MotorConstants(k2=k2, k3=k2, ra=params.motor.ra[joint - 1])


def model_motor_constants(model_file, joint: int, params=None) -> MotorConstants:
    """k2 = k3 and ra of joint ``joint`` (1-based) from the motor law of a bond-graph file's
    actuators (eq 6.36, V = ra/k2·τ + k3·ω; the generated inverse model's): k3 the volts per
    rad/s at no torque, ra/k2 the volts per N·m at rest. ``params`` bind the file's parameters
    (default: ``load_params()``)."""
    from dd2lm_sim.bondgraph.numeric import load_form

    inverse = load_form("inverse", params, model_file)
    n = len(inverse.state_names) // 2            # angles, then velocities
    _check_joint(joint, n, str(model_file))
    volts, zero = inverse.fns.motor_voltages, [0.0] * n
    unit = [1.0 if j == joint - 1 else 0.0 for j in range(n)]
    k3 = float(volts(zero + unit, zero)[joint - 1])
    ra_per_k2 = float(volts(zero + zero, unit)[joint - 1])
    if not (k3 > 0 and ra_per_k2 > 0):
        raise IdentificationError(f"{model_file}: joint {joint} has no d.c. motor (back-emf "
                                  f"{k3:g} V*s/rad, {ra_per_k2:g} V per N*m)")
    return MotorConstants(k2=k3, k3=k3, ra=ra_per_k2 * k3)


@dataclass(frozen=True)
class IdentificationResult:
    """Identified inertia I [kg·m²], viscous slope B [N·m·s/rad] and Coulomb levels
    f1 (ω > 0), f2 (ω < 0) [N·m] of eq 4.3 (None for the linear method).

    ``condition_number`` is the 2-norm condition number of the regressor
    matrix (physical columns), ``residual`` the equation error relative to
    the fitted quantity (‖Ax − b‖/‖b‖), ``residual_rms`` its RMS in the
    units of b, ``theta`` the fitted vector (Q of eq 4.9 or x of eq 4.10).
    """
    method: str
    joint: int
    I: float
    B: float
    f1: float | None
    f2: float | None
    condition_number: float
    residual: float
    residual_rms: float
    samples: int
    stationary_samples: int
    segments: int
    stationary_threshold: float
    theta: tuple[float, ...]

    def nonphysical(self) -> list[dict]:
        """The estimates no real joint can have, each ``{"parameter", "value", "reason"}``:
        an inertia ≤ 0, a viscous slope < 0 or a Coulomb level < 0 (friction only dissipates)."""
        out = []
        if not self.I > 0:
            out.append({"parameter": "I", "value": self.I,
                        "reason": "an inertia must be > 0 kg*m^2: the data do not determine it "
                                  f"(condition number {self.condition_number:.3g})"})
        if self.B < 0:
            out.append({"parameter": "B", "value": self.B,
                        "reason": "a viscous slope < 0 N*m*s/rad would feed energy into the joint: "
                                  "its viscous friction is below what these data resolve (read it as 0)"})
        for name, value, sense in (("f1", self.f1, "w > 0"), ("f2", self.f2, "w < 0")):
            if value is not None and value < 0:
                out.append({"parameter": name, "value": value,
                            "reason": f"a Coulomb level must be >= 0 N*m (it opposes {sense}): "
                                      "stiction in this direction is below what these data resolve"})
        return out

    def as_dict(self) -> dict:
        """The fields, and ``nonphysical`` (:meth:`nonphysical`, [] when every estimate is physical)."""
        return {**asdict(self), "nonphysical": self.nonphysical()}


#: a regressor worse conditioned than this determines no parameter (float64 has 16 digits)
MAX_CONDITION = 1e10


def least_squares(A: np.ndarray, b: np.ndarray, physical: int, solver: str = "lstsq"):
    """Solve min ‖Ax − b‖ with ``lstsq`` or the SVD pseudo-inverse (``pinv``).

    Returns x, the condition number of the first ``physical`` columns, the
    relative and the RMS residual.
    """
    if A.shape[0] < 3 * A.shape[1]:
        raise IdentificationError(f"too few samples: {A.shape[0]} usable samples for "
                                  f"{A.shape[1]} unknowns, need at least {3 * A.shape[1]}")
    cond = float(np.linalg.cond(A[:, :physical]))
    if not cond < MAX_CONDITION:
        raise IdentificationError(
            f"identification failed: the regressor is singular (condition number {cond:.3g}, limit "
            f"{MAX_CONDITION:.0e}): these data cannot tell the joint's inertia and friction apart "
            "(does its velocity change, both ways, in this record?)")
    x = np.linalg.pinv(A) @ b if solver == "pinv" else np.linalg.lstsq(A, b, rcond=None)[0]
    e = A @ x - b
    norm = float(np.linalg.norm(b))
    return x, cond, float(np.linalg.norm(e) / norm) if norm > 0 else float("inf"), float(np.sqrt(np.mean(e ** 2)))
