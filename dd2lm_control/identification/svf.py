"""State-variable-filter least squares (eq 4.9, after Gawthrop).

With C(s) = (s + λ)² the filtered motor equation is

    s/C·ω = b0·u/C − a1·ω/C − (f1/I)·[ω>0]/C − (f2/I)·(−[ω<0])/C + ω(0)/C

b0 = k2/(I·ra), a1 = (B·ra + k3·k2)/(I·ra). The filters restart at the
beginning of every stretch of motion (stretches where stiction holds the
link are left out); the last term is the response to the stretch's initial
velocity, fitted as one extra unknown per stretch, so the equation is exact
from the first sample and no data is thrown away while the filters settle. The filters run
on the uniform grid (bilinear discretisation, scipy.signal).
"""
from __future__ import annotations

import numpy as np
from scipy.signal import cont2discrete, lfilter

from dd2lm_control.identification.joint_record import IdentificationError
from dd2lm_control.identification.prepare import MIN_STRETCH, Prepared, moving_stretches
from dd2lm_control.identification.result import IdentificationResult, MotorConstants, least_squares

#: Default state-variable filter pole λ [rad/s].
DEFAULT_POLE = 10.0


def _discrete(num, den, dt):
    b, a, _ = cont2discrete((num, den), dt, method="bilinear")
    return np.ravel(b), np.ravel(a)


def identify_svf(data: list[Prepared], motor: MotorConstants, pole: float = DEFAULT_POLE,
                 stiction: bool = True, threshold: float = 0.0) -> IdentificationResult:
    """Fit I, B (and f1, f2 when ``stiction``) of one joint; ``pole`` is λ [rad/s]."""
    if not pole > 0:
        raise IdentificationError(f"state-variable filter pole = {pole!r} must be > 0 rad/s")
    dt = data[0].dt
    den = np.polymul([1.0, pole], [1.0, pole])
    d_b, d_a = _discrete([1.0, 0.0], den, dt)   # s/C
    i_b, i_a = _discrete([1.0], den, dt)          # 1/C
    stretches = [(seg, a, b) for seg in data for a, b in moving_stretches(seg.stuck)]
    if not stretches:
        raise IdentificationError(f"too few samples: the joint never moves for {MIN_STRETCH} samples")
    rows, lhs = [], []
    for k, (seg, a, b) in enumerate(stretches):
        inputs = [seg.u, seg.v] + ([seg.pos, seg.neg] if stiction else [])
        cols = [lfilter(i_b, i_a, x[a:b]) for x in inputs]
        ic = np.zeros((b - a, len(stretches)))
        ic[:, k] = lfilter(d_b, d_a, np.ones(b - a))
        rows.append(np.column_stack(cols + [ic]))
        lhs.append(lfilter(d_b, d_a, seg.v[a:b]))
    A, b = np.vstack(rows), np.concatenate(lhs)
    n = 4 if stiction else 2
    Q, cond, rel, rms = least_squares(A, b, n)
    b0, a1 = Q[0], -Q[1]
    if not b0 > 0:
        raise IdentificationError(f"identification failed: input gain b0 = {b0:.3g} is not positive "
                                  "(does the voltage move the joint in this record?)")
    inertia = motor.k2 / (motor.ra * b0)
    return IdentificationResult(
        method="svf" if stiction else "linear", joint=0, I=float(inertia),
        B=float(a1 * inertia - motor.k3 * motor.k2 / motor.ra),
        f1=float(-Q[2] * inertia) if stiction else None, f2=float(-Q[3] * inertia) if stiction else None,
        condition_number=cond, residual=rel, residual_rms=rms, samples=len(b),
        stationary_samples=int(sum(s.stuck.sum() for s in data)), segments=len(data),
        stationary_threshold=threshold, theta=tuple(float(x) for x in Q[:n]))
