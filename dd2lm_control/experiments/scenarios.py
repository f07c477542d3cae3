"""The thesis's experiments as named scenarios.

:data:`SCENARIOS` maps a name to ``(one-line description, builder)``; a
builder is ``builder(model, options: ScenarioOptions) -> list[RunSpec]``
(one run per curve to compare), its controllers made on ``model``, the
controllers' :class:`~dd2lm_sim.arm_model.ArmModel`. Other parts add their
own entries to this dict. ``ScenarioOptions.preset`` picks the project's
defaults (``modern``) or what the thesis ran (``thesis``, see
:mod:`.presets`); the options given explicitly win over both.

The thesis's scenarios are the DD2lm's (two joints, its tables' gains); the
computed-torque ones (``ct-*``) size their profile, start and noise from the
model's joints, so they run any arm (``dd2lm simulate --model FILE``).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

from dd2lm_control import gains as G
from dd2lm_control.controllers import joint_count, make_controller
from dd2lm_control.experiments.arms import QUIET, ArmSpec, MeasurementNoise
from dd2lm_control.experiments.link import conic_link
from dd2lm_control.experiments.loop import RunSpec
from dd2lm_control.experiments.presets import Preset, preset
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
    differentiate: tuple[bool, bool] | None = None  # joints whose velocity is Δθ/Δt; None: the scenario's
    preset: str = "modern"          # 'modern' (the defaults) or 'thesis' (what the thesis ran)
    link: str | None = None         # 'none' or 'conic' (the CONIC link, §5.4.1); None: the preset's

    def __post_init__(self):
        preset(self.preset)
        if self.link not in (None, "none", "conic"):
            raise ValueError(f"link = {self.link!r}: choose none or conic")

    @property
    def chosen(self) -> Preset:
        """The preset these options name."""
        return preset(self.preset)


DEFAULT_RATE_HZ = 1000.0  # the ROS stack's loop rate
ARM_OBSERVER_POLES = (-10.0, -10.0, -10.0, -10.0)  # §5.4.2: the poles used on the arm
NOISY = MeasurementNoise()  # defaults: the arm's measurement noise from t = 0


def _per_joint_noise(noise: MeasurementNoise, n: int) -> MeasurementNoise:
    """``noise`` for n joints: the DD2lm's first joint's, then its second joint's for every
    other joint (a poor tachometer, as the DD2lm's second)."""
    def each(values):
        return tuple(values[min(j, len(values) - 1)] for j in range(n))
    return replace(noise, q=each(noise.q), v=each(noise.v))


def _arm(opts: ScenarioOptions, kind: str = "model", friction: str = "viscous",
         noise: MeasurementNoise = QUIET) -> ArmSpec:
    return ArmSpec(kind=opts.arm or kind, friction=friction, noise=noise)


def _run(opts: ScenarioOptions, **kw) -> RunSpec:
    kw.setdefault("rate", DEFAULT_RATE_HZ if opts.rate is None else opts.rate)
    kw.setdefault("seed", opts.seed)
    kw.setdefault("duration", opts.duration)
    if opts.differentiate is not None:
        kw["differentiate"] = tuple(opts.differentiate)
    return RunSpec(**kw)


def _rate(opts: ScenarioOptions, preset_rate: float | None, default: float = DEFAULT_RATE_HZ) -> float:
    """The sample rate [Hz]: the user's, else the preset's, else the scenario's default."""
    return opts.rate if opts.rate is not None else preset_rate or default


def _link(opts: ScenarioOptions, modules):
    """The CONIC link carrying ``modules`` when the options or the preset ask for it, else None."""
    wanted = opts.link == "conic" if opts.link is not None else opts.chosen.link
    return conic_link(modules) if wanted else None


def _observer(opts: ScenarioOptions, poles, integrator: str) -> dict:
    """Observer keyword arguments: poles, integrator, the form, and the preset's design model."""
    options = {"poles": poles, "integrator": integrator, "form": opts.form}
    if opts.chosen.design_friction is not None:
        options["design_friction"] = opts.chosen.design_friction
    return options


def _observer_io(opts: ScenarioOptions) -> dict:
    """RunSpec fields for how the observer reads its inputs under the preset (§5.4.1, appendix D)."""
    p = opts.chosen
    return {"observer_filter_hz": p.observer_filter_hz, "observer_voltage": p.observer_voltage}


def observer_convergence(model, opts: ScenarioOptions) -> list[RunSpec]:
    """Figures 5.5-5.7: observer started at [0, 0, 1, −1], noise from 2.5 s."""
    runs = []
    for poles in ((-5.0,) * 4, (-10.0,) * 4, (-10.0, -40.0, -40.0, -40.0)):
        runs.append(_run(
            opts, label=f"poles {','.join(f'{p:g}' for p in poles)}",
            profile=make_profile("smooth"), feedback="true",
            controller=make_controller("independent_joint", model),
            arm=_arm(opts, noise=replace(NOISY, start=2.5)),
            observer=_observer(opts, poles, "rk4"),
            observer_q0=(1.0, -1.0), observer_v0=(0.0, 0.0),
            duration=opts.duration or 5.0))
    return runs


def observer_poles_34hz(model, opts: ScenarioOptions) -> list[RunSpec]:
    """Figure 5.11: the Euler observer at the arm's 34 Hz, poles −10/−20/−40, stiction in the arm."""
    return [_run(opts, label=f"poles {p:g}", profile=make_profile("smooth"), feedback="true",
                 controller=make_controller("independent_joint", model),
                 arm=_arm(opts, friction="stiction", noise=NOISY),
                 observer=_observer(opts, (p,) * 4, "euler"), **_observer_io(opts),
                 rate=_rate(opts, opts.chosen.observer_rate, 34.0))
            for p in (-10.0, -20.0, -40.0)]


def _chapter5_test(profile: str, feedback: str, filter_hz: float | None = None,
                   anti_alias: bool = False):
    """Tests 1-4 of §5.4.2. Thesis preset: on the arm (DAQ) at 34 Hz, the observer on the
    Sun over the CONIC link, link 2's velocity differentiated with measured feedback.
    ``anti_alias``: appendix C's tests 1af-4af, the DAQ's 12 Hz elliptic filters on the
    angles and velocities and link 2's (filtered) tachometer instead of the difference."""
    def build(model, opts: ScenarioOptions) -> list[RunSpec]:
        p = opts.chosen
        label = f"{feedback} velocities" + (f" filtered at {filter_hz:g} Hz" if filter_hz else "")
        return [_run(opts, label=label + (", anti-aliasing filters" if anti_alias else ""),
                     profile=make_profile(profile),
                     feedback=feedback, velocity_filter_hz=filter_hz,
                     controller=make_controller("independent_joint", model, **G.TABLE_5_1),
                     arm=_arm(opts, kind="daq" if anti_alias else p.arm or "model", friction="stiction",
                              noise=NOISY),
                     observer=_observer(opts, ARM_OBSERVER_POLES, "euler"),
                     rate=_rate(opts, p.observer_rate),
                     differentiate=(False, p.differentiate_link2 and feedback == "measured"
                                    and not anti_alias),
                     overrides={"aa_filter": True} if anti_alias else None,
                     link=_link(opts, ["observer"]), **_observer_io(opts))]
    return build


def _high_rate_test(model, opts: ScenarioOptions) -> list[RunSpec]:
    """Appendix C.3.1, test 5af: no observer, so 108 Hz (thesis preset) and anti-aliasing
    filters at 50 Hz; PD at table 5.1 gains on the measured velocities, on the targets."""
    p = opts.chosen
    return [_run(opts, label="measured velocities, 50 Hz anti-aliasing filters",
                 profile=make_profile("smooth"), feedback="measured",
                 controller=make_controller("independent_joint", model, **G.TABLE_5_1),
                 arm=_arm(opts, kind="daq", friction="stiction", noise=NOISY),
                 rate=_rate(opts, p.no_observer_rate),
                 overrides={"aa_filter": True, "aa_cutoff": 50.0})]


def _computed_torque_sim(kp, kv, noise: MeasurementNoise, feedback: str):
    """Computed torque from an error of ∓1 rad alternately on the joints (fig 6.5-6.9)."""
    def build(model, opts: ScenarioOptions) -> list[RunSpec]:
        n = joint_count(model)
        return [_run(opts, label=f"kp={kp:g} kv={kv:g}", profile=make_profile("smooth", n_joints=n),
                     feedback=feedback, q0=tuple(-1.0 if j % 2 == 0 else 1.0 for j in range(n)),
                     controller=make_controller("computed_torque", model, kp=kp, kv=kv),
                     arm=_arm(opts, noise=_per_joint_noise(noise, n)))]
    return build


def ct_observed_stiction(model, opts: ScenarioOptions) -> list[RunSpec]:
    """The stack's loop (config/stack/computed_torque.yaml) on the model arm: computed torque
    kp = 25, kv = 10 on observed velocities (RK4 observer, poles −40 for every state), stiction,
    noise; an arm of n joints the demanding profile of n."""
    n = joint_count(model)
    return [_run(opts, label="computed torque, observed velocities",
                 profile=make_profile("demanding", n_joints=n),
                 feedback="observed", controller=make_controller("computed_torque", model, kp=25.0, kv=10.0),
                 arm=_arm(opts, friction="stiction", noise=_per_joint_noise(NOISY, n)),
                 observer=_observer(opts, (-40.0,) * (2 * n), "rk4"))]


def ct_compensated(model, opts: ScenarioOptions) -> list[RunSpec]:
    """The stack's loop of another arm (config/stack/three_link.yaml) on the model arm: computed
    torque kp = 25, kv = 10 with the Coulomb levels compensated on the desired velocity's sign,
    observed velocities (RK4 observer, poles −40 for every state, smooth friction law, the
    observer's default outputs for the arm), stiction, noise; the demanding profile of n joints
    at ±0.3 rad (at ±0.8 rad the three-link arm's motor 2 would need 42 V)."""
    n = joint_count(model)
    observer = dict(_observer(opts, (-40.0,) * (2 * n), "rk4"), friction="smooth", friction_width=0.01)
    return [_run(opts, label="computed torque + Coulomb compensation, observed velocities",
                 profile=make_profile("demanding", n_joints=n, amplitude=0.3), feedback="observed",
                 controller=make_controller("computed_torque", model, kp=25.0, kv=10.0, coulomb=True,
                                            coulomb_width=0.05),
                 arm=_arm(opts, friction="stiction", noise=_per_joint_noise(NOISY, n)),
                 observer=observer)]


def _comparison(profile: str):
    """§6.4.3. Thesis preset: on the arm at 28 Hz with link 2's velocity differentiated;
    computed torque on the Sun over the CONIC link, the PD laws on the targets."""
    def build(model, opts: ScenarioOptions) -> list[RunSpec]:
        p = opts.chosen
        laws = [("independent joint", "independent_joint", G.TABLE_6_1_INDEPENDENT),
                ("PD + velocity feed-forward", "pd_velocity_ff", G.TABLE_6_1_INDEPENDENT),
                ("computed torque", "computed_torque", G.TABLE_6_1_COMPUTED_TORQUE)]
        return [_run(opts, label=label, profile=make_profile(profile), feedback="measured",
                     controller=make_controller(name, model, **gains),
                     arm=_arm(opts, kind=p.arm or "model", friction="stiction", noise=NOISY),
                     rate=_rate(opts, p.computed_torque_rate),
                     differentiate=(False, p.differentiate_link2),
                     link=_link(opts, ["computed_torque"]) if name == "computed_torque" else None)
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
    "test1af": ("test 1 with the 12 Hz anti-aliasing filters of appendix C (figs C.1-C.3)",
                _chapter5_test("smooth", "observed", anti_alias=True)),
    "test2af": ("test 2 with the anti-aliasing filters, link 2's tachometer (figs C.4-C.6)",
                _chapter5_test("smooth", "measured", anti_alias=True)),
    "test3af": ("test 3 with the anti-aliasing filters (figs C.7-C.9)",
                _chapter5_test("square", "observed", anti_alias=True)),
    "test4af": ("test 4 with the anti-aliasing filters, link 2's tachometer (figs C.10-C.12)",
                _chapter5_test("square", "measured", anti_alias=True)),
    "test5af": ("no observer: measured velocities, 50 Hz anti-aliasing filters, 108 Hz (figs C.13-C.14)",
                _high_rate_test),
    "ct-no-feedback": ("computed torque with zero gains from a (1, -1) rad error (fig 6.5)",
                       _computed_torque_sim(0.0, 0.0, QUIET, "true")),
    "ct-feedback": ("computed torque, kp=25 kv=10, from a (1, -1) rad error (figs 6.6-6.7)",
                    _computed_torque_sim(25.0, 10.0, QUIET, "true")),
    "ct-noise-w2": ("computed torque with noise on the second velocity (figs 6.8-6.9)",
                    _computed_torque_sim(25.0, 10.0, MeasurementNoise(q=(0.0, 0.0), v=(0.0, 0.5)),
                                         "measured")),
    "ct-observed-stiction": ("the stack's loop on the model arm: computed torque kp=25 kv=10, observed "
                             "velocities (RK4, poles -40), stiction, noise, demanding profile",
                             ct_observed_stiction),
    "ct-compensated": ("the stack's loop of another arm (config/stack/three_link.yaml) on the model arm: "
                       "computed torque with Coulomb compensation, observed velocities (RK4, poles -40, "
                       "smooth friction), stiction, noise, demanding profile at ±0.3 rad",
                       ct_compensated),
    "compare-smooth": ("independent joint vs PD + velocity ff vs computed torque, smooth profile (§6.4.3)",
                       _comparison("smooth")),
    "compare-demanding": ("the same three controllers on the demanding profile (figs 6.17-6.19)",
                          _comparison("demanding")),
}

# The identification experiments of §4.2.3 (the identification part's scenarios).
from dd2lm_control.identification.scenarios import SCENARIOS as _IDENTIFICATION  # noqa: E402

SCENARIOS.update(_IDENTIFICATION)
# The model-validation tests 7-10 of §4.3.1.
from dd2lm_control.validation.scenarios import SCENARIOS as _VALIDATION  # noqa: E402

SCENARIOS.update(_VALIDATION)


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
