"""The thesis's experiments as named scenarios.

:data:`SCENARIOS` maps a name to ``(one-line description, builder)``; a
builder is ``builder(model, options: ScenarioOptions) -> list[RunSpec]``
(one run per curve to compare), its controllers made on ``model``, the
controllers' :class:`~dd2lm_sim.arm_model.ArmModel`. Other parts add their
own entries to this dict.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

from dd2lm_control import gains as G
from dd2lm_control.controllers import make_controller
from dd2lm_control.experiments.arms import QUIET, ArmSpec, MeasurementNoise
from dd2lm_control.experiments.loop import RunSpec
from dd2lm_control.filters import TACHOMETER_CUTOFF_HZ
from dd2lm_control.trajectories import make_profile


@dataclass(frozen=True)
class ScenarioOptions:
    """Choices a user makes for any scenario (``dd2lm simulate`` options)."""
    arm: str | None = None          # 'model' or 'daq'; None: the scenario's own choice
    form: object = "bondgraph"      # observer form: 'bondgraph', 'appendix-b' or a form object
    backend: str = "bondgraph"      # inverse-model backend of the controllers (or pinocchio)
    rate: float | None = None       # sample rate [Hz]; None: the scenario's (1 kHz unless it says)
    seed: int = 0
    duration: float | None = None   # [s]; None: the profile's duration
    differentiate: tuple[bool, bool] = (False, False)  # joints whose velocity is Δθ/Δt


DEFAULT_RATE_HZ = 1000.0  # the ROS stack's loop rate
ARM_OBSERVER_POLES = (-10.0, -10.0, -10.0, -10.0)  # §5.4.2: the poles used on the arm
NOISY = MeasurementNoise()  # defaults: the arm's measurement noise from t = 0


def _arm(opts: ScenarioOptions, kind: str = "model", friction: str = "viscous",
         noise: MeasurementNoise = QUIET) -> ArmSpec:
    return ArmSpec(kind=opts.arm or kind, friction=friction, noise=noise)


def _run(opts: ScenarioOptions, **kw) -> RunSpec:
    kw.setdefault("rate", DEFAULT_RATE_HZ if opts.rate is None else opts.rate)
    kw.setdefault("seed", opts.seed)
    kw.setdefault("duration", opts.duration)
    kw.setdefault("differentiate", opts.differentiate)
    return RunSpec(**kw)


def observer_convergence(model, opts: ScenarioOptions) -> list[RunSpec]:
    """Figures 5.5-5.7: observer started at [0, 0, 1, −1], noise from 2.5 s."""
    runs = []
    for poles in ((-5.0,) * 4, (-10.0,) * 4, (-10.0, -40.0, -40.0, -40.0)):
        runs.append(_run(
            opts, label=f"poles {','.join(f'{p:g}' for p in poles)}",
            profile=make_profile("smooth"), feedback="true",
            controller=make_controller("independent_joint", model),
            arm=_arm(opts, noise=replace(NOISY, start=2.5)),
            observer={"poles": poles, "integrator": "rk4", "form": opts.form},
            observer_q0=(1.0, -1.0), observer_v0=(0.0, 0.0),
            duration=opts.duration or 5.0))
    return runs


def observer_poles_34hz(model, opts: ScenarioOptions) -> list[RunSpec]:
    """Figure 5.11: the Euler observer at the arm's 34 Hz, poles −10/−20/−40, stiction in the arm."""
    return [_run(opts, label=f"poles {p:g}", profile=make_profile("smooth"), feedback="true",
                 controller=make_controller("independent_joint", model),
                 arm=_arm(opts, friction="stiction", noise=NOISY),
                 observer={"poles": (p,) * 4, "integrator": "euler", "form": opts.form},
                 rate=34.0 if opts.rate is None else opts.rate)
            for p in (-10.0, -20.0, -40.0)]


def _chapter5_test(profile: str, feedback: str, filter_hz: float | None = None):
    def build(model, opts: ScenarioOptions) -> list[RunSpec]:
        label = f"{feedback} velocities" + (f" filtered at {filter_hz:g} Hz" if filter_hz else "")
        return [_run(opts, label=label, profile=make_profile(profile),
                     feedback=feedback, velocity_filter_hz=filter_hz,
                     controller=make_controller("independent_joint", model, **G.TABLE_5_1),
                     arm=_arm(opts, friction="stiction", noise=NOISY),
                     observer={"poles": ARM_OBSERVER_POLES, "integrator": "euler", "form": opts.form})]
    return build



def _computed_torque_sim(kp, kv, noise: MeasurementNoise, feedback: str):
    def build(model, opts: ScenarioOptions) -> list[RunSpec]:
        return [_run(opts, label=f"kp={kp:g} kv={kv:g}", profile=make_profile("smooth"),
                     feedback=feedback, q0=(-1.0, 1.0),
                     controller=make_controller("computed_torque", model, kp=kp, kv=kv),
                     arm=_arm(opts, noise=noise))]
    return build


def _comparison(profile: str):
    def build(model, opts: ScenarioOptions) -> list[RunSpec]:
        laws = [("independent joint", "independent_joint", G.TABLE_6_1_INDEPENDENT),
                ("PD + velocity feed-forward", "pd_velocity_ff", G.TABLE_6_1_INDEPENDENT),
                ("computed torque", "computed_torque", G.TABLE_6_1_COMPUTED_TORQUE)]
        return [_run(opts, label=label, profile=make_profile(profile), feedback="measured",
                     controller=make_controller(name, model, **gains),
                     arm=_arm(opts, friction="stiction", noise=NOISY))
                for label, name, gains in laws]
    return build


#: name -> (one-line description, builder(model, ScenarioOptions) -> [RunSpec])
SCENARIOS: dict[str, tuple[str, Callable[[object, ScenarioOptions], list[RunSpec]]]] = {
    "observer-convergence": ("observer from [0,0,1,-1], poles -5/-10/-40, noise from 2.5 s (figs 5.5-5.7)",
                             observer_convergence),
    "observer-poles-34hz": ("Euler observer at 34 Hz, poles -10/-20/-40, unmodelled stiction (fig 5.11)",
                            observer_poles_34hz),
    "test1-smooth-observed": ("PD at table 5.1 gains, smooth set points, observed velocities (ch5 test 1)",
                              _chapter5_test("smooth", "observed")),
    "test2-smooth-measured": ("PD at table 5.1 gains, smooth set points, measured velocities (ch5 test 2)",
                              _chapter5_test("smooth", "measured")),
    "test3-square-observed": ("PD at table 5.1 gains, square set points, observed velocities (ch5 test 3)",
                              _chapter5_test("square", "observed")),
    "test4-square-measured": ("PD at table 5.1 gains, square set points, measured velocities (ch5 test 4)",
                              _chapter5_test("square", "measured")),
    "test2-filtered": ("test 2 with the velocities through the 10 Hz tachometer filter (§3.3, app. C)",
                       _chapter5_test("smooth", "measured", TACHOMETER_CUTOFF_HZ)),
    "ct-no-feedback": ("computed torque with zero gains from a (1, -1) rad error (fig 6.5)",
                       _computed_torque_sim(0.0, 0.0, QUIET, "true")),
    "ct-feedback": ("computed torque, kp=25 kv=10, from a (1, -1) rad error (figs 6.6-6.7)",
                    _computed_torque_sim(25.0, 10.0, QUIET, "true")),
    "ct-noise-w2": ("computed torque with noise on the second velocity (figs 6.8-6.9)",
                    _computed_torque_sim(25.0, 10.0, MeasurementNoise(q=(0.0, 0.0), v=(0.0, 0.5)),
                                         "measured")),
    "compare-smooth": ("independent joint vs PD + velocity ff vs computed torque, smooth profile (§6.4.3)",
                       _comparison("smooth")),
    "compare-demanding": ("the same three controllers on the demanding profile (figs 6.17-6.19)",
                          _comparison("demanding")),
}

# The identification experiments of §4.2.3 (the identification part's scenarios).
from dd2lm_control.identification.scenarios import SCENARIOS as _IDENTIFICATION  # noqa: E402

SCENARIOS.update(_IDENTIFICATION)


def build_runs(name: str, model, options: ScenarioOptions | None = None) -> list[RunSpec]:
    """The runs of scenario ``name`` for the nominal arm ``model`` (an ArmModel).

    The controllers are made on ``model``, or on one model of the parameters
    on ``options.backend`` when that is another backend (built here, once).
    """
    try:
        builder = SCENARIOS[name][1]
    except KeyError:
        raise ValueError(f"unknown scenario '{name}'; `dd2lm simulate --list` names them: "
                         f"{', '.join(SCENARIOS)}") from None
    options = options or ScenarioOptions()
    return builder(_controller_model(model, options.backend), options)


def _controller_model(model, backend: str):
    """The controllers' inverse model: ``model`` itself, or its parameters on ``backend``
    (with the default bond-graph file)."""
    if backend == model.backend:
        return model
    from dd2lm_sim.arm_model import build_arm_model
    return build_arm_model(model.params, backend)
