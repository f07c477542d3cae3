"""Least-squares identification of one joint's inertia and friction (§4.2).

:func:`identify` takes a :class:`JointRecord` (from arrays with
:func:`make_record` or from a bag with :func:`record_from_bag`) and returns
an :class:`IdentificationResult` in SI units. Methods: ``svf`` (state
variable filter, eq 4.9), ``svd`` (integrated eq 4.10, pseudo-inverse) and
``linear`` (the state variable filter without the stiction terms).
"""
from __future__ import annotations

import dataclasses

from dd2lm_control.identification.joint_record import (
    IdentificationError,
    JointRecord,
    make_record,
    record_from_bag,
    uniform_segments,
)
from dd2lm_control.identification.prepare import prepare
from dd2lm_control.identification.result import (
    IdentificationResult,
    MotorConstants,
    model_motor_constants,
    motor_constants,
)
from dd2lm_control.identification.svd import identify_svd
from dd2lm_control.identification.svf import DEFAULT_POLE, identify_svf

METHODS = ("svf", "svd", "linear")

__all__ = ["METHODS", "IdentificationError", "IdentificationResult", "JointRecord", "MotorConstants",
           "fit", "identify", "make_record", "prepare_record", "model_motor_constants", "motor_constants",
           "record_from_bag"]


VELOCITY_SOURCES = ("measured", "angle")


def prepare_record(record: JointRecord, cutoff: float = 20.0, rate: float | None = None,
                   threshold: float | None = None, velocity: str = "measured"):
    """Resample, split and pre-filter a record: (segments, prepared, stationary threshold).

    ``velocity='angle'`` ignores the measured velocity and differentiates the
    filtered angle instead (for a tachometer noisier than the potentiometer).
    """
    if velocity not in VELOCITY_SOURCES:
        raise IdentificationError(f"velocity source '{velocity}' is not one of {', '.join(VELOCITY_SOURCES)}")
    if velocity == "angle":
        record = dataclasses.replace(record, v=None)
    segments = uniform_segments(record, rate)
    prepared, thr = prepare(segments, cutoff, threshold)
    return segments, prepared, thr


def fit(prepared, motor: MotorConstants, method: str, joint: int, threshold: float,
        svf_pole: float = DEFAULT_POLE) -> IdentificationResult:
    """Run one method on prepared segments."""
    if method not in METHODS:
        raise IdentificationError(f"method '{method}' is not one of {', '.join(METHODS)}")
    if method == "svd":
        result = identify_svd(prepared, motor, threshold=threshold)
    else:
        result = identify_svf(prepared, motor, pole=svf_pole, stiction=method == "svf", threshold=threshold)
    return dataclasses.replace(result, joint=joint)


def identify(record: JointRecord, motor: MotorConstants, method: str = "svf", cutoff: float = 20.0,
             rate: float | None = None, svf_pole: float = DEFAULT_POLE,
             threshold: float | None = None, velocity: str = "measured") -> IdentificationResult:
    """Identify I, B, f1, f2 of ``record``'s joint.

    ``cutoff`` [Hz] is the zero-phase pre-filter, ``rate`` [Hz] the resampling
    rate (default: the motion topic's median rate), ``svf_pole`` [rad/s] the
    state variable filter pole, ``threshold`` [rad/s] the speed below which
    the link counts as held by stiction (default: from the noise level),
    ``velocity`` 'measured' or 'angle' (differentiate the filtered angle).
    """
    if method not in METHODS:
        raise IdentificationError(f"method '{method}' is not one of {', '.join(METHODS)}")
    _, prepared, thr = prepare_record(record, cutoff, rate, threshold, velocity)
    return fit(prepared, motor, method, record.joint, thr, svf_pole)
