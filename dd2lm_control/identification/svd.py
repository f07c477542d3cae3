"""Singular-value-decomposition least squares on the integrated motor equation (eq 4.10, after Swevers).

Integrating eq 4.10 from the start of each stretch of motion removes the
unmeasured acceleration:

    ∫u = (I·ra/k2)·ω + (k3 + B·ra/k2)·θ + (ra·f1/k2)·∫[ω>0] + (ra·f2/k2)·∫(−[ω<0]) + c

with one integration constant c per stretch. The integral restarts after every
stretch where stiction holds the link, so a slow movement taken for rest
spoils only its own samples, not the rest of the record. x = A⁺b with the
pseudo-inverse (``numpy.linalg.pinv``, itself built from the SVD).
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import cumulative_trapezoid

from dd2lm_control.identification.joint_record import IdentificationError
from dd2lm_control.identification.prepare import MIN_STRETCH, Prepared, moving_stretches
from dd2lm_control.identification.result import IdentificationResult, MotorConstants, least_squares


def identify_svd(data: list[Prepared], motor: MotorConstants, threshold: float = 0.0) -> IdentificationResult:
    """Fit I, B, f1, f2 of one joint by the integrated equation."""
    stretches = [(seg, a, b) for seg in data for a, b in moving_stretches(seg.stuck)]
    if not stretches:
        raise IdentificationError(f"too few samples: the joint never moves for {MIN_STRETCH} samples")
    rows, lhs = [], []
    for k, (seg, a, b) in enumerate(stretches):
        t = seg.t[a:b]

        def integral(x):
            return cumulative_trapezoid(x[a:b], t, initial=0.0)
        const = np.zeros((b - a, len(stretches)))
        const[:, k] = 1.0
        rows.append(np.column_stack([seg.v[a:b], seg.q[a:b], integral(seg.pos), integral(seg.neg), const]))
        lhs.append(integral(seg.u))
    A, b = np.vstack(rows), np.concatenate(lhs)
    x, cond, rel, rms = least_squares(A, b, 4, solver="pinv")
    if not x[0] > 0:
        raise IdentificationError(f"identification failed: I·ra/k2 = {x[0]:.3g} is not positive "
                                  "(does the voltage move the joint in this record?)")
    scale = motor.k2 / motor.ra
    return IdentificationResult(
        method="svd", joint=0, I=float(x[0] * scale), B=float((x[1] - motor.k3) * scale),
        f1=float(x[2] * scale), f2=float(x[3] * scale), condition_number=cond, residual=rel,
        residual_rms=rms, samples=len(b), stationary_samples=int(sum(s.stuck.sum() for s in data)),
        segments=len(data), stationary_threshold=threshold, theta=tuple(float(v) for v in x[:4]))
