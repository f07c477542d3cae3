"""Desired joint trajectories (θd, θ̇d, θ̈d) for the thesis's experiments.

A move is a fourth-order position ramp with continuous acceleration (§6.4.1,
figure 6.4): two quartic pieces, p(s) = 8s³ − 8s⁴ on the first half of the
normalised time s ∈ [0, 1] and 1 − p(1 − s) on the second, so position,
velocity and acceleration are continuous, velocity and acceleration are zero
at both ends and the peak velocity is 2·Δθ/T. Moves chain into set-point
sequences per joint (:class:`SetPointSequence`); steps (square waves,
chapter 5 tests 3-4) are set points with no velocity or acceleration.

Profiles are built by name through :func:`make_profile`; :data:`PROFILES`
maps each name to a one-line description and a builder. A profile has one
trajectory per joint: ``n_joints`` (default 2, the DD2lm) of them, with
amplitudes and offsets one number for every joint or one per joint (a
sequence sets the number of joints); even-numbered joints move in antiphase,
as the DD2lm's joint 2 does. Units: s, rad.
"""
from __future__ import annotations

import bisect
import warnings
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from dd2lm_sim.signals import Reference


@dataclass(frozen=True)
class Move:
    """One ramp of a joint: start time t0 [s], duration [s] (0: a step), target [rad]."""
    t0: float
    duration: float
    target: float


def quartic_ramp(s: float) -> tuple[float, float, float]:
    """Normalised ramp (p, dp/ds, d²p/ds²) at s ∈ [0, 1]; p goes 0 → 1."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    if s <= 0.5:
        s2 = s * s
        return 8.0 * s2 * s - 8.0 * s2 * s2, 24.0 * s2 - 32.0 * s2 * s, 48.0 * s - 96.0 * s2
    p, dp, ddp = quartic_ramp(1.0 - s)
    return 1.0 - p, dp, -ddp


class SetPointSequence:
    """One joint's trajectory: a start position and moves in time order."""

    def __init__(self, start: float, moves: Sequence[Move], joint: str = "joint"):
        self.start = float(start)
        self.moves = list(moves)
        last_end = -np.inf
        for i, m in enumerate(self.moves):
            if not (np.isfinite(m.t0) and np.isfinite(m.target) and m.duration >= 0.0):
                raise ValueError(f"{joint} move {i}: t0 and target must be finite and "
                                 f"duration >= 0 s (got {m})")
            if m.t0 < last_end - 1e-12:
                raise ValueError(f"{joint} move {i} starts at t0 = {m.t0} s, before the "
                                 f"previous move ends at {last_end} s; moves must not overlap")
            last_end = m.t0 + m.duration
        self._t0 = [m.t0 for m in self.moves]
        self._from = []
        position = self.start
        for m in self.moves:
            self._from.append(position)
            position = m.target
        self.duration = last_end if self.moves else 0.0

    def sample(self, t: float) -> tuple[float, float, float]:
        """(θd [rad], θ̇d [rad/s], θ̈d [rad/s²]) at time t [s]."""
        i = bisect.bisect_right(self._t0, t) - 1
        if i < 0:
            return self.start, 0.0, 0.0
        m = self.moves[i]
        p0 = self._from[i]
        if m.duration == 0.0 or t >= m.t0 + m.duration:
            return m.target, 0.0, 0.0
        span = m.target - p0
        p, dp, ddp = quartic_ramp((t - m.t0) / m.duration)
        return p0 + span * p, span * dp / m.duration, span * ddp / m.duration ** 2

    def joints(self) -> list[float]:
        """Times [s] where one piece of the trajectory meets the next."""
        out = []
        for m in self.moves:
            out += [m.t0, m.t0 + m.duration / 2, m.t0 + m.duration]
        return out


class JointProfile:
    """A trajectory of n joints (one SetPointSequence each): ``sample(t) -> Reference`` and
    ``duration`` [s]."""

    def __init__(self, name: str, joints: Sequence[SetPointSequence], duration: float | None = None):
        if len(joints) < 1:
            raise ValueError(f"profile '{name}' needs at least one joint, got {len(joints)}")
        self.name = name
        self.joints = list(joints)
        self.n_joints = len(self.joints)
        self.duration = float(duration if duration is not None else
                              max(j.duration for j in joints) + 1.0)

    def sample(self, t: float) -> Reference:
        q, v, a = zip(*[j.sample(t) for j in self.joints])
        return Reference(np.array(q), np.array(v), np.array(a))

    def sample_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, v, a) arrays of shape (len(t), n) for an array of times."""
        rows = np.array([[j.sample(ti) for j in self.joints] for ti in np.asarray(t)])
        return rows[:, :, 0], rows[:, :, 1], rows[:, :, 2]


def ramp_chain(start: float, targets: Sequence[float], ramp: float, hold: float,
               t_start: float = 0.0) -> SetPointSequence:
    """Ramps of ``ramp`` seconds to each target, each followed by ``hold`` seconds."""
    moves, t = [], t_start
    for target in targets:
        moves.append(Move(t, ramp, target))
        t += ramp + hold
    return SetPointSequence(start, moves)


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value} must be a finite number > 0")
    return value


def per_joint(name: str, value, n_joints: int | None) -> list[float]:
    """``value`` [rad] for each joint: one number for all ``n_joints`` (None: 2), or a sequence of
    one per joint (of length ``n_joints`` if given); each finite."""
    if np.ndim(value) == 0:
        values = [float(value)] * (2 if n_joints is None else int(n_joints))
    else:
        values = [float(x) for x in value]
        if n_joints is not None and len(values) != n_joints:
            raise ValueError(f"{name} = {list(value)}: {len(values)} values for {n_joints} joints")
    if not values or not all(np.isfinite(values)):
        raise ValueError(f"{name} = {value!r} must be finite numbers [rad], one or one per joint")
    return values


def _joint_count(n_joints: int | None, *values) -> int | None:
    """``n_joints``, else the length of the first per-joint sequence among ``values``."""
    if n_joints is not None:
        if int(n_joints) < 1:
            raise ValueError(f"n_joints = {n_joints} must be an integer >= 1")
        return int(n_joints)
    return next((len(v) for v in values if np.ndim(v) > 0), None)


def _reversals(name: str, pattern, amplitude, offset, n_joints, ramp, hold, t_start) -> JointProfile:
    """Ramp chains through offset + sign·amplitude·pattern per joint; even-numbered joints
    (2, 4, ...) take the mirror image (sign −1)."""
    n = _joint_count(n_joints, amplitude, offset)
    amps, offs = per_joint("amplitude", amplitude, n), per_joint("offset", offset, n)
    joints = []
    for j, (a, c) in enumerate(zip(amps, offs)):
        sa = a if j % 2 == 0 else -a
        joints.append(ramp_chain(c, [c + p * sa for p in pattern], ramp, hold, t_start=t_start))
    return JointProfile(name, joints)


def smooth_profile(amplitude=1.0, ramp: float = 1.5, hold: float = 1.0, offset=0.0,
                   n_joints: int | None = None) -> JointProfile:
    """Smooth fourth-order set points of chapter 5 tests 1-2 and §6.4.1.

    Joint 1 goes 0 → +A → 0 → −A → 0 (about its ``offset``), joint 2 the mirror
    image (and so on alternately for more joints), one quartic ramp of
    ``ramp`` s each with ``hold`` s between them.
    """
    ramp, hold = _positive("ramp", ramp), _positive("hold", hold)
    return _reversals("smooth", (1.0, 0.0, -1.0, 0.0), amplitude, offset, n_joints, ramp, hold, 0.5)


def demanding_profile(amplitude=0.8, ramp: float = 1.1, hold: float = 0.2, offset=0.0,
                      n_joints: int | None = None) -> JointProfile:
    """A demanding profile like figure 6.17: back-to-back reversals of ±A on every link.

    Spans of 2A with short holds, even-numbered joints in antiphase; for the
    DD2lm the defaults need about 17 V and 22 V through the inverse model, near
    the ±24 V limit, against about 6 V for the smooth profile (another arm:
    scale ``amplitude`` per joint, see :func:`check_feasible`).
    """
    ramp, hold = _positive("ramp", ramp), _positive("hold", hold)
    return _reversals("demanding", (1.0, -1.0, 1.0, -1.0, 0.0), amplitude, offset, n_joints, ramp, hold,
                      0.3)


def square_profile(amplitude=0.5, period: float = 4.0, cycles: int = 2, offset=0.0,
                   n_joints: int | None = None) -> JointProfile:
    """Square-wave set points of chapter 5 tests 3-4: steps of ±A about ``offset``, even-numbered
    joints in antiphase."""
    period = _positive("period", period)
    if int(cycles) < 1:
        raise ValueError(f"cycles = {cycles} must be an integer >= 1")
    n = _joint_count(n_joints, amplitude, offset)
    amps, offs = per_joint("amplitude", amplitude, n), per_joint("offset", offset, n)
    half = period / 2
    times = [0.5 + k * half for k in range(2 * int(cycles))]
    joints = []
    for j, (a, c) in enumerate(zip(amps, offs)):
        first = 0 if j % 2 == 0 else 1      # the step of sign +A
        joints.append(SetPointSequence(c, [Move(t, 0.0, c + (a if k % 2 == first else -a))
                                           for k, t in enumerate(times)]))
    return JointProfile("square", joints, duration=times[-1] + half)


def identification_profile(step: float = 1.0, amplitude: float = 0.5, ramp: float = 3.0,
                           joint: int = 0, n_joints: int = 2) -> JointProfile:
    """The identification set point of figure 4.3 for one joint (0 .. n_joints − 1).

    A step of ``step`` rad at t = 0 (fast, high-voltage motion for inertia and
    viscous friction), then slow quartic ramps of ±``amplitude`` about it (low
    velocities for the stiction levels f1, f2); the other joints hold at 0.
    """
    if int(n_joints) < 1:
        raise ValueError(f"n_joints = {n_joints} must be an integer >= 1")
    if joint not in range(int(n_joints)):
        raise ValueError(f"joint = {joint} must be 0 .. {int(n_joints) - 1} (of {n_joints} joints)")
    ramp = _positive("ramp", ramp)
    s, a = float(step), float(amplitude)
    moves = [Move(0.0, 0.0, s)]
    t = 2.0
    for target in (s + a, s - a, s + a, s):
        moves.append(Move(t, ramp, target))
        t += ramp + 0.5
    active = SetPointSequence(0.0, moves)
    joints = [active if j == joint else SetPointSequence(0.0, []) for j in range(int(n_joints))]
    return JointProfile("identification", joints)


#: name -> (one-line description, builder(**options) -> JointProfile)
PROFILES: dict[str, tuple[str, Callable[..., JointProfile]]] = {
    "smooth": ("fourth-order set points of chapter 5 tests 1-2 / §6.4.1", smooth_profile),
    "demanding": ("back-to-back ±0.8 rad reversals near the amplifier limit (figure 6.17)", demanding_profile),
    "square": ("square-wave set points of chapter 5 tests 3-4", square_profile),
    "identification": ("step then slow ramps of figure 4.3 (one joint)", identification_profile),
}


def make_profile(name: str, **options) -> JointProfile:
    """Build the profile called ``name`` (see :data:`PROFILES`) with its options."""
    try:
        builder = PROFILES[name][1]
    except KeyError:
        raise ValueError(f"unknown profile '{name}'; choose one of {', '.join(PROFILES)}") from None
    return builder(**options)


@dataclass(frozen=True)
class FeasibilityReport:
    """Peak feed-forward voltage per joint [V] and when it occurs [s]."""
    peak_voltage: np.ndarray
    peak_time: np.ndarray
    v_max: np.ndarray | float   # [V] the amplifiers' limit, one or one per joint

    @property
    def feasible(self) -> bool:
        return bool(np.all(self.peak_voltage <= self.v_max))


def check_feasible(profile: JointProfile, model, friction: str = "viscous", dt: float = 1e-3,
                   warn: bool = True) -> FeasibilityReport:
    """Voltages the inverse model (eq 6.34-6.36) of the arm ``model`` (an ArmModel) with
    ``friction`` needs to follow ``profile``, sampled every dt [s].

    Warns (``UserWarning``) when a joint needs more than the amplifier's
    ``v_max``. Steps are not ramps: their infinite acceleration is not
    checked, only the smooth parts.
    """
    t = np.arange(0.0, profile.duration + dt / 2, dt)
    q, v, a = profile.sample_many(t)
    volts = np.abs(np.array([model.inverse_voltage(q[i], v[i], a[i], friction) for i in range(len(t))]))
    idx = volts.argmax(axis=0)
    v_max = model.params.amplifier.v_max
    report = FeasibilityReport(volts.max(axis=0), t[idx], v_max if np.ndim(v_max) == 0 else np.asarray(v_max))
    if warn and not report.feasible:
        warnings.warn(f"profile '{profile.name}' needs {report.peak_voltage.round(1).tolist()} V "
                      f"(at t = {report.peak_time.round(3).tolist()} s) but the amplifier gives "
                      f"±{report.v_max} V", UserWarning, stacklevel=2)
    return report
