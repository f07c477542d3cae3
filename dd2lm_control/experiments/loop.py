"""One closed-loop run: profile → controller → arm, with an optional observer.

Each sample k at t = k·dt: read the measurements y_k, take the observer's
estimate x̂_k, compute the voltages from the feedback state, apply them for
dt, then advance the observer with (y_k, applied volts). The feedback state
is the ``true`` arm state, the ``measured`` one, or ``observed`` (measured
positions, observed velocities, as in §5.4.1). With ``velocity_filter_hz``
the measured velocities pass a second-order Butterworth low-pass first (the
tachometer filter of §3.3, the anti-aliasing filters of appendix C) on
their way to the controller and the observer; a joint flagged in
``differentiate`` measures its velocity as the backward difference of its
measured position instead of by tachometer (the thesis's second link in
test 2 and in §6.4.3). ``observer_filter_hz`` low-passes the observer's
inputs alone (positions and velocities, the 15 Hz filters of §5.4.1).

A ``link`` (:class:`~dd2lm_control.experiments.link.ModuleLink`, the CONIC
exchange of §5.4.1) limits the sample rate and delays each command by the
link's transport delay: the previous command stays applied that long. The
observer integrates with the voltage applied over the sample (its mean), after
the controller; or, with ``observer_voltage='sampled'``, as the thesis's
observer did (appendix D): with the motor voltage measured at the sample
instant (``u1 := stats1.v``), before the controller, which then gets the
estimate of the next sample instant (``CalcOutputs`` after ``Integrate``):
the time the command reaches the amplifier over the CONIC link.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from dd2lm_control.controllers import joint_count
from dd2lm_control.experiments.arms import ArmSpec, build_arm
from dd2lm_sim.signals import JointState

FEEDBACK = ("true", "measured", "observed")
OBSERVER_VOLTAGES = ("applied", "sampled")


@dataclass
class RunSpec:
    """Everything one run needs. Angles [rad], velocities [rad/s], times [s].

    Per-joint values (q0, v0, observer_q0/v0, differentiate) have one entry per
    joint of the controller's arm; the defaults (at rest, no joint
    differentiated) fit any number of joints.
    """
    label: str
    profile: object
    controller: object
    feedback: str = "measured"
    arm: ArmSpec = field(default_factory=ArmSpec)
    observer: dict | None = None  # Observer keyword arguments; "form": a name (FORMS) or a form object
    q0: tuple[float, ...] = (0.0, 0.0)
    v0: tuple[float, ...] = (0.0, 0.0)
    observer_q0: tuple[float, ...] | None = None
    observer_v0: tuple[float, ...] | None = None
    rate: float | None = 1000.0  # [Hz]; None: 1 kHz
    duration: float | None = None
    seed: int = 0
    velocity_filter_hz: float | None = None  # Butterworth on measured velocities (§3.3, app. C)
    differentiate: tuple[bool, ...] = (False, False)  # joints whose velocity is Δθ/Δt (§5.4.2 test 2)
    overrides: dict | None = None  # arm-parameter overrides: this run's arm only (see run)
    observer_filter_hz: float | None = None  # Butterworth on the observer's inputs only (§5.4.1)
    observer_voltage: str = "applied"  # 'applied' (mean over the sample) or 'sampled' (at its start)
    link: object = None  # ModuleLink: rate limit and command delay of the CONIC exchange (§5.4.1)

    def __post_init__(self):
        if self.feedback not in FEEDBACK:
            raise ValueError(f"feedback '{self.feedback}' is not one of {', '.join(FEEDBACK)}")
        if self.feedback == "observed" and self.observer is None:
            raise ValueError(f"run '{self.label}': observed feedback needs an observer")
        if self.rate is None:
            self.rate = 1000.0
        if not (np.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"rate = {self.rate} must be a sample rate > 0 Hz")
        if self.observer_voltage not in OBSERVER_VOLTAGES:
            raise ValueError(f"observer_voltage '{self.observer_voltage}' is not one of "
                             f"{', '.join(OBSERVER_VOLTAGES)}")
        if self.link is not None:
            self.link.check_rate(self.rate)


@dataclass
class RunResult:
    """Time series of one run, shape (N,) or (N, n) for n joints; ``v_max`` [V] a float or one
    per joint."""
    spec: RunSpec
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_meas: np.ndarray
    v_meas: np.ndarray
    q_obs: np.ndarray | None
    v_obs: np.ndarray | None
    q_ref: np.ndarray
    v_ref: np.ndarray
    a_ref: np.ndarray
    u_cmd: np.ndarray
    u_applied: np.ndarray
    v_max: float | np.ndarray
    observer_gain: object = None
    current_limit: np.ndarray | None = None  # (N, n): each amplifier's current limit after the sample [A]


def run(spec: RunSpec, model) -> RunResult:
    """Simulate ``spec`` on the arm ``model`` (an :class:`~dd2lm_sim.arm_model.ArmModel`) and
    return its time series.

    The arm runs on ``model``, or, with ``spec.overrides``, on a model built from
    its parameters (and its file's numbers) with the overrides (the controller, made on its own model,
    and the observer keep the nominal ones). An observer form given by name
    is built from ``model``'s parameters and model file.
    """
    dt = 1.0 / spec.rate
    duration = spec.profile.duration if spec.duration is None else spec.duration
    n = int(round(duration / dt)) + 1
    controller = spec.controller
    nj = joint_count(model)
    q0, v0 = _per_joint("q0", spec.q0, nj), _per_joint("v0", spec.v0, nj)
    arm = build_arm(spec.arm, _arm_model(model, spec.overrides), spec.seed)
    observer = _observer(model, spec.observer) if spec.observer is not None else None
    controller.reset()
    arm.reset(q0, v0)
    if observer is not None:
        observer.reset(q0 if spec.observer_q0 is None else _per_joint("observer_q0", spec.observer_q0, nj),
                       v0 if spec.observer_v0 is None else _per_joint("observer_v0", spec.observer_v0, nj))
    rows = []        # one tuple per sample, in _COLUMNS order (stacked into arrays at the end)
    t_axis = np.arange(n) * dt
    zeros = np.zeros(nj)
    est = observer.estimate() if observer is not None else None
    lowpass = _lowpass(spec.velocity_filter_hz, spec.rate, v0)
    obs_lowpass = _lowpass(spec.observer_filter_hz, spec.rate, (*q0, *v0))
    differentiate = _per_joint("differentiate", spec.differentiate, nj)
    diff_joints = [j for j in range(nj) if differentiate[j]]
    q_prev = q0
    lag, rest = _delay_steps(spec.link.delay if spec.link is not None else 0.0, dt)
    commands = deque([np.zeros(nj)] * (lag + 1), maxlen=lag + 2)
    sampled = spec.observer_voltage == "sampled"
    # a command landing on a sample instant is written before that sample is taken (the
    # targets' loop: write the DAC, then sample), so the sample reads it
    known = lag >= 1 and rest == 0.0
    at_sample = np.zeros(nj)   # the applied voltage as a sample reads it [V]
    try:
        for t in t_axis.tolist():
            true, meas = arm.read()
            if diff_joints:
                v = meas.v.copy()
                for j in diff_joints:
                    v[j] = (meas.q[j] - q_prev[j]) / dt
                q_prev = meas.q
                meas = JointState(meas.q, v)
            if lowpass is not None:
                meas = JointState(meas.q, lowpass.step(meas.v))
            ref = spec.profile.sample(t)
            if known:    # this sample's voltage was commanded lag samples ago
                applied = at_sample = arm.step(dt, commands[-lag])
            q_obs, v_obs = (est.q, est.v) if observer is not None else (zeros, zeros)
            if observer is not None and sampled:   # appendix D's order: the controller gets x̂(k+1)
                est = observer.update(dt, _seen(obs_lowpass, meas), at_sample)
            if spec.feedback == "true":
                fb = true
            elif spec.feedback == "measured":
                fb = meas
            else:
                fb = JointState(meas.q, est.v)
            u = controller.update(t, fb, ref)
            commands.append(np.array(u, float))
            if rest > 0.0:          # the command lands part-way through the sample
                first = arm.step(rest, commands[-lag - 2])
                applied = at_sample = arm.step(dt - rest, commands[-lag - 1])
                applied = (rest * first + (dt - rest) * applied) / dt
            elif not known:
                applied = at_sample = arm.step(dt, commands[-lag - 1])
            if observer is not None and not sampled:
                est = observer.update(dt, _seen(obs_lowpass, meas), applied)
            rows.append((true.q, true.v, meas.q, meas.v, q_obs, v_obs, ref.q, ref.v, ref.a,
                         u, applied, arm.plant.current_limit))
    finally:
        arm.close()
    rec = {k: np.array(c, float).reshape(n, nj) for k, c in zip(_COLUMNS, zip(*rows))}
    has_obs = observer is not None
    return RunResult(spec, t_axis, rec["q"], rec["v"], rec["qm"], rec["vm"],
                     rec["qo"] if has_obs else None, rec["vo"] if has_obs else None,
                     rec["qr"], rec["vr"], rec["ar"], rec["uc"], rec["ua"],
                     controller.v_max, observer.gain if has_obs else None, rec["il"])


#: what :func:`run` records each sample, in its rows' order
_COLUMNS = ("q", "v", "qm", "vm", "qo", "vo", "qr", "vr", "ar", "uc", "ua", "il")


def _per_joint(name: str, value, n: int) -> np.ndarray:
    """A run's per-joint ``value`` as n numbers; all zero (at rest, none differentiated) fits any n."""
    arr = np.asarray(value, float)
    if arr.shape == (n,):
        return arr
    if arr.ndim == 1 and not arr.any():
        return np.zeros(n)
    raise ValueError(f"{name} = {list(value)}: need one value per joint, {n} for this arm")


def _lowpass(cutoff_hz: float | None, rate: float, start):
    """A second-order Butterworth settled at ``start`` (one channel per value), or None."""
    if not cutoff_hz:
        return None
    from dd2lm_control.filters import ButterworthLowPass
    start = np.asarray(start, float)
    lowpass = ButterworthLowPass(cutoff_hz, rate, channels=len(start))
    lowpass.reset(start)
    return lowpass


def _seen(lowpass, meas: JointState) -> JointState:
    """What the observer reads of the measurement: through its input filter, if any."""
    if lowpass is None:
        return meas
    qv = lowpass.step(np.r_[meas.q, meas.v])
    n = len(meas.q)
    return JointState(qv[:n], qv[n:])


def _delay_steps(delay: float, dt: float) -> tuple[int, float]:
    """A delay [s] as whole samples of dt and the rest [s] (0 when it is a whole number)."""
    lag = int(np.floor(delay / dt + 1e-9))
    rest = delay - lag * dt
    return lag, (rest if rest > 1e-9 * dt else 0.0)


def _arm_model(model, overrides: dict | None):
    """``model``, or one on its backend and model file with the overrides: the arm's keys
    (:func:`dd2lm_sim.arm_variant.arm_keys`: a model file's numbers too) set where they
    live, any other key in the parameters."""
    from dd2lm_sim.arm_variant import variant_model
    return variant_model(model, overrides or {}, strict=False)


def _observer(model, options: dict):
    """The run's Observer from its keyword arguments; a form name is built on ``model``."""
    from dd2lm_control.observer import Observer, observer_form

    options = dict(options)
    form = options.pop("form", "bondgraph")
    friction = options.pop("friction", "viscous")
    width = options.pop("friction_width", None)     # the smooth law's zero crossing [rad/s]
    design = options.pop("design_friction", None)   # the model T is designed on (None: the form's)
    name = form if isinstance(form, str) else None
    if name is not None:
        form = observer_form(model.params, name, friction, model.model_file, width)
    if design is not None and design != friction:
        if name is None:
            raise ValueError("observer design_friction needs the form by name, not a form object")
        options["design_form"] = observer_form(model.params, name, design, model.model_file)
    return Observer(form, **options)
