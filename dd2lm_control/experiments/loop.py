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
test 2 and in §6.4.3).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dd2lm_control.experiments.arms import ArmSpec, build_arm
from dd2lm_sim.signals import JointState

FEEDBACK = ("true", "measured", "observed")


@dataclass
class RunSpec:
    """Everything one run needs. Angles [rad], velocities [rad/s], times [s]."""
    label: str
    profile: object
    controller: object
    feedback: str = "measured"
    arm: ArmSpec = field(default_factory=ArmSpec)
    observer: dict | None = None  # Observer keyword arguments; "form": a name (FORMS) or a form object
    q0: tuple[float, float] = (0.0, 0.0)
    v0: tuple[float, float] = (0.0, 0.0)
    observer_q0: tuple[float, float] | None = None
    observer_v0: tuple[float, float] | None = None
    rate: float | None = 1000.0  # [Hz]; None: 1 kHz
    duration: float | None = None
    seed: int = 0
    velocity_filter_hz: float | None = None  # Butterworth on measured velocities (§3.3, app. C)
    differentiate: tuple[bool, bool] = (False, False)  # joints whose velocity is Δθ/Δt (§5.4.2 test 2)
    overrides: dict | None = None  # arm-parameter overrides: this run's arm only (see run)

    def __post_init__(self):
        if self.feedback not in FEEDBACK:
            raise ValueError(f"feedback '{self.feedback}' is not one of {', '.join(FEEDBACK)}")
        if self.feedback == "observed" and self.observer is None:
            raise ValueError(f"run '{self.label}': observed feedback needs an observer")
        if self.rate is None:
            self.rate = 1000.0
        if not (np.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"rate = {self.rate} must be a sample rate > 0 Hz")


@dataclass
class RunResult:
    """Time series of one run, shape (N,) or (N, 2)."""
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
    v_max: float
    observer_gain: object = None


def run(spec: RunSpec, model) -> RunResult:
    """Simulate ``spec`` on the arm ``model`` (an :class:`~dd2lm_sim.arm_model.ArmModel`) and
    return its time series.

    The arm runs on ``model``, or, with ``spec.overrides``, on a model built from
    its parameters with the overrides (the controller, made on its own model,
    and the observer keep the nominal ones). An observer form given by name
    is built from ``model``'s parameters and model file.
    """
    dt = 1.0 / spec.rate
    duration = spec.profile.duration if spec.duration is None else spec.duration
    n = int(round(duration / dt)) + 1
    arm = build_arm(spec.arm, _arm_model(model, spec.overrides), spec.seed)
    observer = _observer(model, spec.observer) if spec.observer is not None else None
    controller = spec.controller
    controller.reset()
    arm.reset(spec.q0, spec.v0)
    if observer is not None:
        observer.reset(spec.q0 if spec.observer_q0 is None else spec.observer_q0,
                       spec.v0 if spec.observer_v0 is None else spec.observer_v0)
    rec = {k: np.zeros((n, 2)) for k in ("q", "v", "qm", "vm", "qo", "vo", "qr", "vr", "ar", "uc", "ua")}
    t_axis = np.arange(n) * dt
    est = observer.estimate() if observer is not None else None
    lowpass = None
    if spec.velocity_filter_hz:
        from dd2lm_control.filters import ButterworthLowPass
        lowpass = ButterworthLowPass(spec.velocity_filter_hz, spec.rate)
        lowpass.reset(np.asarray(spec.v0, float))
    diff_joints = [j for j in (0, 1) if spec.differentiate[j]]
    q_prev = np.asarray(spec.q0, float)
    try:
        for k in range(n):
            t = float(t_axis[k])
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
            if observer is not None:
                rec["qo"][k], rec["vo"][k] = est.q, est.v
            if spec.feedback == "true":
                fb = true
            elif spec.feedback == "measured":
                fb = meas
            else:
                fb = JointState(meas.q, est.v)
            u = controller.update(t, fb, ref)
            applied = arm.step(dt, u)
            if observer is not None:
                est = observer.update(dt, meas, applied)
            rec["q"][k], rec["v"][k] = true.q, true.v
            rec["qm"][k], rec["vm"][k] = meas.q, meas.v
            rec["qr"][k], rec["vr"][k], rec["ar"][k] = ref.q, ref.v, ref.a
            rec["uc"][k], rec["ua"][k] = u, applied
    finally:
        arm.close()
    has_obs = observer is not None
    return RunResult(spec, t_axis, rec["q"], rec["v"], rec["qm"], rec["vm"],
                     rec["qo"] if has_obs else None, rec["vo"] if has_obs else None,
                     rec["qr"], rec["vr"], rec["ar"], rec["uc"], rec["ua"],
                     float(controller.v_max), observer.gain if has_obs else None)


def _arm_model(model, overrides: dict | None):
    """``model``, or one on its backend and model file with the parameters overridden."""
    if not overrides:
        return model
    from dd2lm_sim.arm_model import build_arm_model
    return build_arm_model(model.params.replace(**overrides), model.backend, model.model_file)


def _observer(model, options: dict):
    """The run's Observer from its keyword arguments; a form name is built on ``model``."""
    from dd2lm_control.observer import Observer, observer_form

    options = dict(options)
    form = options.pop("form", "bondgraph")
    friction = options.pop("friction", "viscous")
    if isinstance(form, str):
        form = observer_form(model.params, form, friction, model.model_file)
    return Observer(form, **options)
