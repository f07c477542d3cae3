"""The nonlinear observer (eq 5.23-5.26) on appendix B's equations and on the bond-graph form."""
import math

import numpy as np
import pytest

from dd2lm_control.experiments import ScenarioOptions, run_scenario
from dd2lm_control.observer import Observer, design_gain, observer_form
from dd2lm_control.observer.appendix_b import AppendixBObserverForm
from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.params import load_params
from dd2lm_sim.signals import JointState


def test_appendix_b_form_is_the_arm_pinocchio_computes(params, rng):
    form = AppendixBObserverForm(params)
    model = build_arm_model(params, "pinocchio")
    for _ in range(25):
        q, v, u = rng.uniform(-3, 3, 2), rng.uniform(-4, 4, 2), rng.uniform(-24, 24, 2)
        x = form.state_from_joint(q, v)
        xdot = np.linalg.solve(form.E(x), form.rhs(x, u, np.zeros(4)))
        a1 = xdot[0] / form.I1
        a2 = xdot[1] / form.I2 - a1
        np.testing.assert_allclose([a1, a2], model.forward_from_voltage(q, v, u), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(xdot[2:], v, rtol=1e-12)
        qq, vv = form.joint_from_state(x)
        np.testing.assert_allclose(np.concatenate([qq, vv]), np.concatenate([q, v]), atol=1e-12)


def test_linearised_poles_are_those_of_section_5_3_2():
    """getgains.m linearises without friction: eig(E⁻¹A) = [0, 0, −0.2067, −0.0239]."""
    form = AppendixBObserverForm(load_params(overrides={"b1": 0, "b2": 0}))
    lin = form.linearize(np.zeros(4), np.zeros(2))
    eig = np.sort(np.linalg.eigvals(np.linalg.solve(lin["E"], lin["A"])).real)
    np.testing.assert_allclose(eig, [-0.2067, -0.0239, 0.0, 0.0], atol=5e-5)


@pytest.mark.parametrize("poles", [(-10,) * 4, (-5,) * 4, (-10, -40, -40, -40), (-3, -6, -9, -12)])
def test_pole_placement_achieves_the_poles_and_premultiplies_by_E(params, poles):
    form = AppendixBObserverForm(params)
    x0 = np.array([0.0, 0.0, 0.0, -0.6])
    g = design_gain(form, poles, ("th1", "th2", "w1"), x0)
    np.testing.assert_allclose(np.sort(g.achieved.real), np.sort(poles), rtol=1e-4)
    lin = form.linearize(x0, np.zeros(2))
    np.testing.assert_allclose(g.T, lin["E"] @ g.L, rtol=1e-12)
    c = lin["C"][[4, 5, 0], :]
    closed = np.linalg.solve(lin["E"], lin["A"] - g.T @ c)   # E⁻¹A − E⁻¹TC (eq 5.26)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(closed).real), np.sort(poles), rtol=1e-4)


def test_unobservable_outputs_and_bad_poles_are_rejected(params):
    form = AppendixBObserverForm(params)
    with pytest.raises(ValueError, match="observable"):
        design_gain(form, (-10,) * 4, ("w1", "w2"))
    with pytest.raises(ValueError, match="4 states"):
        design_gain(form, (-10,) * 3)
    with pytest.raises(ValueError, match="negative real parts"):
        design_gain(form, (-10, -10, 1, -10))
    with pytest.raises(ValueError, match="integrator 'ab2'"):
        Observer(form, integrator="ab2")
    with pytest.raises(TypeError, match="pass an observer form object"):
        Observer("appendix-b")
    with pytest.raises(ValueError, match="unknown observer form 'kalman'"):
        observer_form(params, "kalman")
    with pytest.raises(ValueError, match="appendix-b form is the DD2lm by hand"):
        observer_form(params, "appendix-b", model_file="other.yaml")


@pytest.fixture(scope="module")
def convergence():
    _, results = run_scenario("observer-convergence", build_arm_model(load_params()), ScenarioOptions())
    return results


def _implied_time(poles, fraction=0.02):
    """Time for the slowest mode's envelope e^{pt}·Σ_{k<m}(|p|t)^k/k! to fall to ``fraction``."""
    slow = max(np.real(poles))
    m = sum(1 for p in poles if abs(p - slow) < 1e-9)
    t = 0.0
    while math.exp(slow * t) * sum((-slow * t) ** k / math.factorial(k) for k in range(m)) > fraction:
        t += 1e-3
    return t


def test_observer_converges_from_the_wrong_state_within_the_time_its_poles_imply(convergence):
    for r in convergence:
        t_c = _implied_time(r.observer_gain.requested)
        window = (r.t >= t_c) & (r.t < 2.5)        # converged, before the noise starts
        early = r.t < t_c / 4
        q_err = np.abs(r.q_obs - r.q)
        assert q_err[0].max() == pytest.approx(1.0)
        assert q_err[window].max() < 0.02, (r.spec.label, t_c)
        v_err = np.abs(r.v_obs - r.v)
        assert v_err[window].max() < 0.05 * v_err.max(), r.spec.label
        assert q_err[early].max() > 0.1            # it does take that long, not instantly


def test_observed_second_velocity_is_far_less_noisy_than_the_tachometer(convergence):
    for r in convergence:
        noisy = r.t >= 3.0
        estimate = np.sqrt(np.mean((r.v_obs - r.v)[noisy, 1] ** 2))
        tach = np.sqrt(np.mean((r.v_meas - r.v)[noisy, 1] ** 2))
        assert estimate < tach / 5, (r.spec.label, estimate, tach)
    # and faster poles let more of the noise through (figure 5.7 against 5.5)
    noise = [np.std((r.v_obs - r.v)[r.t >= 3.0, 1]) for r in convergence]
    assert noise[0] < noise[1] < noise[2]


def test_euler_and_rk4_agree_at_1khz(params):
    est = {}
    model = build_arm_model(params, "pinocchio")
    form = observer_form(params)
    for integrator in ("euler", "rk4"):
        obs = Observer(form, integrator=integrator)
        obs.reset((0.5, -0.5), (0.0, 0.0))
        q, v, u, dt = np.zeros(2), np.zeros(2), np.array([3.0, -1.0]), 1e-3
        for _ in range(1500):
            obs.update(dt, JointState(q, v), u)
            a = model.forward_from_voltage(q, v, u)
            q, v = q + dt * v + 0.5 * dt * dt * a, v + dt * a
        est[integrator] = obs.estimate()
        np.testing.assert_allclose(est[integrator].q, q, atol=2e-3)
    np.testing.assert_allclose(est["euler"].v, est["rk4"].v, atol=5e-3)


def test_bondgraph_form_matches_appendix_b(params, rng):
    generated, hand = observer_form(params, "bondgraph"), AppendixBObserverForm(params)
    assert tuple(generated.state_names) == hand.state_names
    names = ("th1", "th2", "w1", "w2", "wa1", "wa2")
    idx = [list(generated.output_names).index(n) for n in names]
    hidx = [hand.output_names.index(n) for n in names]
    for _ in range(20):
        x, u, l = rng.uniform(-0.05, 0.05, 4), rng.uniform(-24, 24, 2), rng.uniform(-1, 1, 4)
        x[2:] = rng.uniform(-3, 3, 2)
        np.testing.assert_allclose(generated.E(x), hand.E(x), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(generated.rhs(x, u, l), hand.rhs(x, u, l), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(np.asarray(generated.outputs(x, u))[idx], hand.outputs(x, u)[hidx],
                                   rtol=1e-9, atol=1e-12)
    g1 = design_gain(generated, (-10,) * 4)
    g2 = design_gain(hand, (-10,) * 4)
    np.testing.assert_allclose(g1.T, g2.T, rtol=1e-6, atol=1e-9)


def test_observer_on_the_bondgraph_form_converges(params):
    _, results = run_scenario("observer-convergence", build_arm_model(params),
                              ScenarioOptions(form="bondgraph", duration=2.5))
    for r in results:
        t_c = _implied_time(r.observer_gain.requested)
        assert np.abs(r.q_obs - r.q)[r.t >= t_c].max() < 0.02


class _NumpyOnly:
    """The bond-graph form without ``plain_step``: the observer's generic numpy path."""

    def __init__(self, form):
        self._form = form

    def __getattr__(self, name):
        if name == "plain_step":
            raise AttributeError(name)
        return getattr(self._form, name)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_plain_float_path_equals_the_numpy_path_and_appendix_b(params, rng, integrator):
    """The default observer (generated form, plain floats) against the same equations
    through numpy and against appendix B's hand transcription, over a noisy run."""
    generated = observer_form(params, "bondgraph")
    observers = [Observer(f, integrator=integrator)
                 for f in (generated, _NumpyOnly(generated), AppendixBObserverForm(params))]
    assert observers[0]._plain_step is not None and observers[1]._plain_step is None
    for obs in observers:
        obs.reset((0.2, -0.1), (0.5, 0.0))
    for k in range(300):
        meas = JointState(rng.uniform(-1, 1, 2), rng.uniform(-3, 3, 2))
        u = rng.uniform(-24, 24, 2)
        est = [obs.update(1e-3, meas, u) for obs in observers]
        for e in est[1:]:
            np.testing.assert_allclose(np.r_[e.q, e.v], np.r_[est[0].q, est[0].v], rtol=1e-9, atol=1e-10)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_plain_float_path_equals_the_numpy_path_with_smooth_friction(params, rng, integrator):
    """The written-out step with the smooth law's volts correction against the same form
    through numpy (``ObserverForm.xdot``), over a run crossing zero velocity."""
    smooth = observer_form(params, "bondgraph", "smooth", width=0.02)
    observers = [Observer(f, poles=-40.0, integrator=integrator) for f in (smooth, _NumpyOnly(smooth))]
    assert observers[0]._plain_step is not None and observers[1]._plain_step is None
    for obs in observers:
        obs.reset((0.2, -0.1), (0.05, -0.02))
    for k in range(300):
        meas = JointState(rng.uniform(-1, 1, 2), rng.uniform(-0.1, 0.1, 2))
        u = rng.uniform(-5, 5, 2)
        fast, numpy_path = (obs.update(1e-3, meas, u) for obs in observers)
        np.testing.assert_allclose(np.r_[fast.q, fast.v], np.r_[numpy_path.q, numpy_path.v],
                                   rtol=1e-9, atol=1e-10)


def test_structured_solve_equals_the_generic_one(params, rng):
    form = AppendixBObserverForm(params)
    for _ in range(10):
        x, u, l = rng.uniform(-0.05, 0.05, 4), rng.uniform(-24, 24, 2), rng.uniform(-1, 1, 4)
        x[2:] = rng.uniform(-3, 3, 2)
        np.testing.assert_allclose(form.xdot(x, u, l), np.linalg.solve(form.E(x), form.rhs(x, u, l)),
                                   rtol=1e-12, atol=1e-12)


def test_faster_poles_reject_unmodelled_stiction_at_34hz(params):
    """Figure 5.11: at the arm's 34 Hz with Euler, poles at −20 estimate the second
    velocity better than at −10, whose slow correction lets stiction bias it."""
    report, results = run_scenario("observer-poles-34hz", build_arm_model(params), ScenarioOptions())
    assert all(r.spec.rate == 34.0 for r in results)
    err = {r.spec.label: report["runs"][i]["metrics"]["rms_velocity_estimate_error_rad_s"][1]
           for i, r in enumerate(results)}
    assert err["poles -20"] < 0.7 * err["poles -10"]


def test_generated_linearisation_equals_the_symbolic_one(params, rng):
    """The observer's A, B, C, D, E come from generated Jacobians (no sympy at run time):
    they equal linearise() of the derived forward form, at rest and at a moving point."""
    from dd2lm_sim.bondgraph.forms import dd2lm_forms
    from dd2lm_sim.bondgraph.linearise import linearise
    generated = observer_form(params, "bondgraph")
    form = dd2lm_forms()["forward"]
    p = [generated._fwd.values[s.name] for s in form.parameters]
    for x0, u0 in [(np.zeros(4), np.zeros(2)), (rng.uniform(-0.05, 0.05, 4), rng.uniform(-24, 24, 2))]:
        got, ref = generated.linearize(x0, u0), linearise(form, x0, u0, p)
        for k in "ABCDE":
            np.testing.assert_allclose(got[k], ref[k], rtol=1e-12, atol=1e-12)
