"""Chapter 5: the observer's gain (obfb.tas, getgains.m), its simulations (figs 5.5-5.7, 5.11)
and the tests on the arm (tests 1-4, figs 5.14-5.27), under the thesis preset.

Tests 1-4 run at 34 Hz on the simulated DAQ with the observer on the "Sun"
behind the CONIC link (:mod:`dd2lm_control.experiments.link`): the command
of a sample reaches the amplifier one period later; the observer, as in
appendix D, integrates first and hands the controller its estimate of the
next sample instant, so only the measured-velocity tests (2, 4) feed back
velocities a period old (link 2's differentiated, half a period more).
"""
from __future__ import annotations

import numpy as np

from dd2lm_control.thesis.common import plot_joints, record_of, rms, roughness, run_spec, specs
from dd2lm_control.thesis.rows import Tolerance, row
from dd2lm_control.thesis.tasks import nominal_model, task

CH = "ch5"
#: obfb.tas's T[1..4, 1..3]: rows h1, h2, th1, th2; columns D.w1, D.th1, D.th2 (appendix D)
OBFB_T = np.array([[1.1516, 0.0, 1.9888], [0.1995, 0.0, 1.3778], [1.0, 10.0, 0.0],
                   [-1.0, 0.0, 19.9667]])
OBFB_OUTPUTS = ("w1", "th1", "th2")


def observer_tas(p, x, u) -> tuple[np.ndarray, np.ndarray]:
    """observer.tas (appendix D) as printed: dXe = E·ẋ (CalcDerivVect) and the outputs
    (w1, w2, th1, th2) (CalcOutputs) for states x and inputs u1..u6 = (v1, v2, fbvals)."""
    a, m, f = p.arm, p.motor, p.friction
    l1, l2, m1, m2 = a.l1, a.l2, a.m1, a.m2
    k21, k22, ra1, ra2, b1, b2 = m.k2_1, m.k2_2, m.ra_1, m.ra_2, f.b1, f.b2
    X1, X2 = x[0], x[1]
    u1, u2, u3, u4, u5, u6 = u
    ans = -1 / 12 * u3 * l2 * l2 * m2 * ra1 * ra2 * l1 * l1 * m1
    ans += 1 / 12 * u2 * l2 * l2 * m2 * ra1 * k22 * l1 * l1 * m1
    ans += -1 / 12 * u1 * l2 * l2 * m2 * ra2 * k21 * l1 * l1 * m1
    ans += -X2 * ra1 * ra2 * b2 * l1 * l1 * m1 - X2 * ra1 * k22 * k22 * l1 * l1 * m1
    ans += X1 * l2 * l2 * m2 * ra1 * k22 * k22 + X1 * l2 * l2 * m2 * ra2 * k21 * k21
    ans += X1 * l2 * l2 * m2 * ra1 * ra2 * b1 + X1 * l2 * l2 * m2 * ra1 * ra2 * b2
    d1 = -(12 * ans) / (l2 * l2 * m2 * ra1 * ra2 * l1 * l1 * m1)
    ans = 1 / 12 * u4 * l2 * l2 * m2 * ra2 * l1 * l1 * m1 + 1 / 12 * u2 * l2 * l2 * m2 * k22 * l1 * l1 * m1
    ans += -X2 * ra2 * b2 * l1 * l1 * m1 - X2 * k22 * k22 * l1 * l1 * m1
    ans += X1 * l2 * l2 * m2 * ra2 * b2 + X1 * l2 * l2 * m2 * k22 * k22
    d2 = 12 * ans / (l2 * l2 * m2 * ra2 * l1 * l1 * m1)
    d3 = (12 * (X1 + 1 / 12 * u5 * l1 * l1 * m1)) / (l1 * l1 * m1)
    ans = -1 / 12 * u6 * l2 * l2 * m2 * l1 * l1 * m1 + X1 * l2 * l2 * m2 - X2 * l1 * l1 * m1
    d4 = -(12 * ans) / (l2 * l2 * m2 * l1 * l1 * m1)
    w1 = (12 * X1) / (l1 * l1 * m1)
    w2 = -(12 * (X1 * l2 * l2 * m2 - X2 * l1 * l1 * m1)) / (l2 * l2 * m2 * l1 * l1 * m1)
    return np.array((d1, d2, d3, d4)), np.array((w1, w2, x[2], x[3]))


def otwolm_m(p) -> np.ndarray:
    """A (4×4), B (4×2) and C (rows w1, w2, th1, th2) of otwolm.m (appendix E), flattened."""
    a, m = p.arm, p.motor
    l1, l2, m1, m2 = a.l1, a.l2, a.m1, a.m2
    k21, k22, ra1, ra2 = m.k2_1, m.k2_2, m.ra_1, m.ra_2
    A, B, C = np.zeros((4, 4)), np.zeros((4, 2)), np.zeros((4, 4))
    A[0, 0] = -(12 * (ra1 * k22 ** 2 + ra2 * k21 ** 2)) / (ra1 * ra2 * l1 ** 2 * m1)
    A[0, 1] = (12 * k22 ** 2) / (l2 ** 2 * m2 * ra2)
    A[1, 0] = (12 * k22 ** 2) / (ra2 * l1 ** 2 * m1)
    A[1, 1] = -(12 * k22 ** 2) / (l2 ** 2 * m2 * ra2)
    A[2, 0] = 12 / (l1 ** 2 * m1)
    A[3, 0] = -12 / (l1 ** 2 * m1)
    A[3, 1] = 12 / (l2 ** 2 * m2)
    B[0, 0], B[0, 1], B[1, 1] = k21 / ra1, -k22 / ra2, k22 / ra2
    C[0, 0] = 12 / (l1 ** 2 * m1)
    C[1, 0], C[1, 1] = -12 / (l1 ** 2 * m1), 12 / (l2 ** 2 * m2)
    C[2, 2] = C[3, 3] = 1
    return np.concatenate([A.ravel(), B.ravel(), C.ravel()])


#: test states (h1, h2, θ1, θ2) and inputs (v1, v2, l1..l4) for the observer equations
OBSERVER_STATES = (((0.01, -0.02, 0.3, 0.7), (5.0, -3.0, 0.1, -0.2, 0.3, -0.4)),
                   ((-0.03, 0.01, -1.2, 2.1), (-12.0, 8.0, 0.0, 0.05, -1.0, 2.0)))


@task(CH, ["observer.tas-equations", "otwolm.m-matrices", "observer.tas-dt"], cost=1.0)
def observer_code(ctx):
    """The thesis's observer code and getgains.m's linear model against the generated forms."""
    from dd2lm_control.experiments.presets import THESIS
    from dd2lm_control.observer import observer_form

    p = nominal_model().params
    form = observer_form(p, "bondgraph", "viscous")
    ours, printed = [], []
    for x, u in OBSERVER_STATES:
        x, u = np.array(x), np.array(u)
        dxe, y = observer_tas(p, x, u)
        printed += list(dxe) + list(y)
        idx = [form.output_names.index(o) for o in ("w1", "w2", "th1", "th2")]
        ours += list(form.rhs(x, u[:2], u[2:])) + list(np.asarray(form.outputs(x, u[:2]))[idx])
    yield row("observer.tas-equations", CH, "observer.tas", "the CONIC observer's E·ẋ (CalcDerivVect) "
              "and outputs w1, w2, th1, th2 (CalcOutputs) at 2 states and inputs, viscous friction",
              printed, ours, Tolerance("rel", 1e-9, 1e-12, why="the same equations, round-off"),
              reason="the generated observer form is not appendix D's")
    none = observer_form(p, "bondgraph", "none")
    lin = none.linearize(np.zeros(4), np.zeros(2))
    C = lin["C"][[none.output_names.index(o) for o in ("w1", "w2", "th1", "th2")]]
    yield row("otwolm.m-matrices", CH, "otwolm.m", "A, B and C (outputs w1, w2, th1, th2) at rest, the "
              "frictionless model getgains.m designs T on (48 entries)", otwolm_m(p),
              np.concatenate([lin["A"].ravel(), lin["B"].ravel(), C.ravel()]),
              Tolerance("rel", 1e-9, 1e-12, why="the same equations, round-off"),
              reason="the frictionless observer form is not otwolm.m's")
    yield row("observer.tas-dt", CH, "observer.tas", "the observer's Euler step dt, against the thesis "
              "preset's 34 Hz", 0.0291, 1.0 / THESIS.observer_rate,
              Tolerance("rel", 0.015, why="'approximately 34Hz' (§5.3.2): 1/0.0291 s = 34.4 Hz"),
              unit="s", reason="the preset's rate is not observer.tas's")


@task(CH, ["obfb-T", "obfb-poles", "table5.1-damping"], cost=1.0)
def gains(ctx):
    """T as getgains.m designs it against obfb.tas's, the poles obfb.tas's T places, and the
    damping table 5.1's gains give each joint."""
    from dd2lm_control import gains as G
    from dd2lm_control.observer import design_gain, observer_form

    p = nominal_model().params
    form = observer_form(p, "bondgraph", "none")            # getgains.m: otwolm.m, no friction
    gain = design_gain(form, (-10.0,) * 4, OBFB_OUTPUTS)
    yield row("obfb-T", CH, "obfb.tas", "observer gain T (rows h1, h2, th1, th2; columns w1, th1, th2), "
              "getgains.m's design: frictionless model at rest, poles −10", OBFB_T.ravel(),
              np.real(gain.T).ravel(), Tolerance("rel", 0.005, 1e-6, why="0.5 % of each entry"),
              note="getgains.m's listing has p = 40; obfb.tas's T is the −10 design (T[3,2] = 10 = |p|)")
    lin = form.linearize(np.zeros(4), np.zeros(2))
    C = lin["C"][[form.output_names.index(o) for o in OBFB_OUTPUTS]]
    poles = np.sort(np.real(np.linalg.eigvals(np.linalg.solve(lin["E"], lin["A"] - OBFB_T @ C))))
    yield row("obfb-poles", CH, "obfb.tas", "poles of E⁻¹(A − T·C) with obfb.tas's printed T on our "
              "linearised model", [-10.0] * 4, poles, Tolerance("abs", 0.1, why="T printed to 4-5 "
                                                                 "figures moves repeated poles"),
              unit="1/s")
    M = np.asarray(nominal_model().rigid.mass_matrix(np.zeros(2)))
    m, f = p.motor, p.friction
    zeta = []
    for j in (0, 1):
        g = m.k2[j] / m.ra[j]
        damping = g * (m.k2[j] + G.TABLE_5_1["kv"][j]) + f.b[j]
        zeta.append(damping / (2 * np.sqrt(M[j, j] * g * G.TABLE_5_1["kp"][j])))
    yield row("table5.1-damping", CH, "table 5.1", "damping ratio of each joint (the other locked, at "
              "rest) with table 5.1's kp 100/132, kv 30/28 ('approximately critically damped')",
              [1.0, 1.0], zeta, Tolerance("abs", 0.15, why="'approximately'"),
              reason="the model's damping with these gains is not near 1",
              note="ζ = (k2/ra·(k2 + kv) + b) / (2·√(M_jj·k2/ra·kp))")


def _settle_time(t, err, level: float) -> float:
    """First time after which every |err| stays below ``level``."""
    bad = np.flatnonzero(np.max(np.abs(err), axis=1) >= level)
    return float(t[bad[-1] + 1]) if len(bad) and bad[-1] + 1 < len(t) else (float(t[0]) if not len(bad)
                                                                            else float("inf"))


@task(CH, ["fig5.5-5.6-convergence", "fig5.6-filters-noise", "fig5.7-tracks-noise"], cost=6.0)
def convergence(ctx):
    """Figures 5.5-5.7: the observer from [0, 0, 1, −1] on the model, noise from 2.5 s."""
    results = [run_spec(s) for s in specs("observer-convergence", preset="thesis")]
    slow, mid = results[:2]
    t5, t10 = (_settle_time(r.t, r.q_obs - r.q, 0.02) for r in (slow, mid))
    figure = _plot_convergence(ctx, results)
    yield row("fig5.5-5.6-convergence", CH, "figs 5.5-5.6", "time for the observed angles to settle "
              "within 0.02 rad: poles −5 / poles −10 ('as the poles get faster, the convergence ... "
              "gets faster'; placed poles scale time as 1/|p|)", 2.0, t5 / t10,
              Tolerance("rel", 0.25, why="a linear design on a nonlinear model"),
              reason=f"settling times {t5:.2f} s and {t10:.2f} s", figure=figure,
              thesis_figure="figs 5.5-5.7")
    after = [r.t >= 3.0 for r in results]
    noise = [rms((r.v_obs - r.v)[k, 1]) for r, k in zip(results, after)]
    measured = rms((mid.v_meas - mid.v)[after[1], 1])
    yield row("fig5.6-filters-noise", CH, "fig 5.6", "poles −10, after the noise starts: RMS error of "
              "the observed second velocity / of the measured one ('able to filter out the noise "
              "effectively')", 0.2, noise[1] / measured, Tolerance("at_most", why="a fifth"),
              reason=f"observed {noise[1]:.3g}, measured {measured:.3g} rad/s", thesis_figure="fig 5.6")
    yield row("fig5.7-tracks-noise", CH, "fig 5.7", "RMS error of the observed second velocity after "
              "the noise starts, poles (−10, −40, −40, −40) / poles −10 ('begins to track the noise')",
              2.0, noise[2] / noise[1], Tolerance("at_least", why="twice as noisy"),
              reason=f"{noise[2]:.3g} against {noise[1]:.3g} rad/s", thesis_figure="fig 5.7")


@task(CH, ["fig5.11-40-disintegrates", "fig5.11-best-20"], cost=4.0)
def poles_34hz(ctx):
    """Figure 5.11: test 7's record replayed through the Euler observer at 34 Hz, poles −10/−20/−40."""
    from dd2lm_control.observer import Observer, observer_form
    from dd2lm_control.replay import replay_observer

    p = nominal_model().params
    r = run_spec(specs("validation-test7")[0])
    rec = record_of(r, "test 7")
    model, design = observer_form(p, "bondgraph", "viscous"), observer_form(p, "bondgraph", "none")
    err, rough, replays = {}, {}, {}
    for pole in (-10.0, -20.0, -40.0):
        rp = replay_observer(rec, Observer(model, (pole,) * 4, integrator="euler", design_form=design), 34.0)
        truth = np.interp(rp.t, r.t, r.v[:, 1])
        err[pole] = float(rms(rp.v_obs[:, 1] - truth))
        rough[pole] = float(roughness(rp.v_obs[:, 1:2])[0])
        replays[pole] = (rp, truth)
    figure = _plot_511(ctx, replays)
    text = ", ".join(f"{p:g}: {err[p]:.3f}" for p in err)
    yield row("fig5.11-40-disintegrates", CH, "fig 5.11", "test 7 replayed at 34 Hz, Euler: RMS error "
              "of the observed second velocity, poles −40 / poles −20 ('the numerical integration "
              "starts to disintegrate')", 1.5, err[-40.0] / err[-20.0],
              Tolerance("at_least", why="half as large again"),
              reason=f"RMS errors by pole [rad/s]: {text}",
              note=f"RMS errors by pole [rad/s]: {text}; sample-to-sample roughness "
                   f"{rough[-40.0]:.3f} against {rough[-20.0]:.3f} rad/s. The Euler error dynamics "
                   "stay stable at −40 (spectral radius 0.28 at θ2 = 0, above 1 only beyond "
                   "|θ2| ≈ 1.8 rad): what breaks is the noise, amplified at each step",
              figure=figure, thesis_figure="fig 5.11")
    best = min(err, key=err.get)
    yield row("fig5.11-best-20", CH, "fig 5.11", "the poles with the smallest RMS error of the "
              "observed second velocity ('the best results are obtained ... at −20')", -20.0, best,
              Tolerance("equal"),
              reason=f"−10 and −20 are within {100 * abs(err[-10.0] / err[-20.0] - 1):.0f} % ({text} "
                     "rad/s): on our reconstructed test 7 the slower poles' lag costs about what the "
                     "faster poles' noise does", thesis_figure="fig 5.11", unit="1/s")


def _plot_convergence(ctx, results):
    """Figures 5.5-5.7: per pole set, observed against actual angles and velocities."""
    path = ctx.figure("fig-5.5-5.7-observer.png")
    if path is None:
        return None
    from dd2lm_control.plotting import pyplot, save

    fig, axes = pyplot().subplots(len(results), 2, sharex=True, figsize=(10, 2.8 * len(results)),
                                  squeeze=False)
    for row_axes, r in zip(axes, results):
        for col, (actual, observed, what) in enumerate(((r.q, r.q_obs, "angle [rad]"),
                                                        (r.v, r.v_obs, "velocity [rad/s]"))):
            ax = row_axes[col]
            if col == 1:
                ax.plot(r.t, r.v_meas[:, 1], color="0.75", lw=0.5, label="link 2 measured")
            for j in (0, 1):
                ax.plot(r.t, actual[:, j], "k-", lw=0.9, label="actual" if j == 0 else None)
                ax.plot(r.t, observed[:, j], f"C{j}-", lw=1.0, label=f"link {j + 1} observed")
            ax.set_ylabel(f"{r.spec.label}\n{what}", fontsize=8)
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle("figs 5.5-5.7: observer started at [0, 0, 1, −1], the arm at [0, 0, 0, 0]; noise from 2.5 s")
    save(fig, path)
    return path.name


def _plot_511(ctx, replays):
    path = ctx.figure("fig-5.11-poles-34hz.png")
    if path is None:
        return None
    from dd2lm_control.plotting import pyplot

    fig, ax = pyplot().subplots(figsize=(8, 4))
    first = next(iter(replays.values()))
    ax.plot(first[0].t - first[0].t[0], first[1], "k-", lw=1.2, label="actual")
    for pole, (rp, _) in replays.items():
        ax.plot(rp.t - rp.t[0], rp.v_obs[:, 1], lw=0.9, label=f"observed, poles {pole:g}")
    return _finish_link2_velocity(fig, ax, "fig 5.11: test 7 replayed through the Euler observer at 34 Hz", path)


def _peak_link1(r) -> float:
    return float(np.max(np.abs(r.v[:, 0])))


@task(CH, ["test1-no-saturation", "test2-saturation", "tests3-4-link1-speed", "fig5.15-observed-w1",
           "fig5.20-low-gain-link1", "fig5.20-low-gain-link2", "fig5.27-offset", "fig5.27-stuck-bias",
           "fig5.27-faster-poles", "s5.4.1-input-filter"], cost=8.0)
def tests(ctx):
    """Tests 1-4 of §5.4.2 at 34 Hz, the low-gain controller of figure 5.20, figure 5.27 and the
    15 Hz observer-input filters of §5.4.1."""
    from dd2lm_control import gains as G
    from dd2lm_control.controllers import make_controller
    from dd2lm_control.observer import Observer, observer_form
    from dd2lm_control.replay import replay_observer

    model = nominal_model()
    runs = {k: run_spec(specs(name)[0]) for k, name in
            ((1, "test1-smooth-observed"), (2, "test2-smooth-measured"),
             (3, "test3-square-observed"), (4, "test4-square-measured"))}
    sat = {k: np.mean(np.abs(r.u_cmd) >= 0.999 * r.v_max, axis=0) for k, r in runs.items()}
    no_link = run_spec(specs("test2-smooth-measured", link="none")[0])
    sat_no_link = float(np.mean(np.abs(no_link.u_cmd[:, 1]) >= 0.999 * no_link.v_max))
    figs = {k: _plot_test(ctx, k, r) for k, r in runs.items()}
    yield row("test1-no-saturation", CH, "§5.4.2 test 1", "share of samples at ±24 V, motors 1 and 2, "
              "observed velocities ('the voltages are kept well within saturation levels')",
              [0.01, 0.01], sat[1], Tolerance("at_most", why="1 %"),
              reason=f"saturated shares {sat[1].round(3).tolist()}", figure=figs[1], thesis_figure="figs 5.14-5.16")
    yield row("test2-saturation", CH, "§5.4.2 test 2", "share of samples at ±24 V, motor 2, measured "
              "velocities ('swing from positive to negative amplifier voltage saturations at high "
              "frequencies')", 0.1, sat[2][1], Tolerance("at_least", why="a tenth of the samples"),
              reason=f"motor 2 at ±24 V in {100 * sat[2][1]:.1f} % of the samples",
              note=f"without the CONIC link's one-period delay the same test saturates "
                              f"{100 * sat_no_link:.1f} % of the samples: the chatter is the delayed "
                              "velocity feedback (the observer's one-step-ahead estimate has no such delay)",
              figure=figs[2], thesis_figure="figs 5.17-5.19")
    limits = {k: _current_limits(runs[k]) for k in (3, 4)}
    ratio = _peak_link1(runs[4]) / _peak_link1(runs[3])
    yield row("tests3-4-link1-speed", CH, "§5.4.2 tests 3-4", "link 1's peak speed, test 4 / test 3 "
              "(−3 against −4 rad/s: 'depletes the capacitor reserves of the amplifier')", 0.75, ratio,
              Tolerance("abs", 0.1),
              reason=f"peak speeds {_peak_link1(runs[3]):.2f} and {_peak_link1(runs[4]):.2f} rad/s: in "
                     f"our test 4 the chatter is motor 2's ({100 * sat[4][1]:.0f} % of samples at "
                     f"±24 V, motor 1 {100 * sat[4][0]:.0f} %, as in test 3), so amplifier 2 runs at "
                     f"its 2 A for {100 * limits[4][1]:.0f} % of the run and amplifier 1 for "
                     f"{100 * limits[4][0]:.0f} %: with one reserve per channel link 1 keeps its 10 A. "
                     "The thesis's slower link 1 needs amplifier 1's reserve drained: by motor 1 "
                     "chattering, or by a reserve the two channels share, which the text does not settle",
              figure=figs[3], thesis_figure="figs 5.21-5.26")
    r1 = runs[1]
    smooth_obs, smooth_meas = roughness(r1.v_obs)[0], roughness(r1.v_meas)[0]
    yield row("fig5.15-observed-w1", CH, "fig 5.15", "test 1: sample-to-sample roughness of the observed "
              "first velocity / of the measured one ('an effectively filtered representation of the "
              "measured velocity')", 0.5, smooth_obs / smooth_meas, Tolerance("at_most", why="half"),
              reason=f"roughness observed {smooth_obs:.3g}, measured {smooth_meas:.3g} rad/s: our first "
                     f"tachometer is quiet (5 mV white, one ADC step: RMS error "
                     f"{rms((r1.v_meas - r1.v)[:, 0]):.3g} rad/s; the thesis calls it 'of relatively high "
                     "quality', §5.3.2), and the estimate moves in Euler steps of its own at 34 Hz "
                     "against the unmodelled stiction: smoother, not by half", thesis_figure="fig 5.15")
    low = specs("test2-smooth-measured")[0]
    low = run_spec(low, controller=make_controller("independent_joint", model, **G.TABLE_6_1_INDEPENDENT),
                   label="low-gain PD, measured velocities")
    e_low, e_high = rms(low.q_ref - low.q), rms(r1.q_ref - r1.q)
    fig20 = plot_joints(ctx.figure("fig-5.20-low-gain.png"), "fig 5.20: low-gain PD (kp 35/20, kv 17/4) "
                        "on measured velocities, 34 Hz", low.t, [("set point", low.q_ref, "k--"),
                                                                  ("low gain", low.q, "C0-"),
                                                                  ("test 1 (observer)", r1.q, "C1-")],
                        "angle [rad]")
    yield row("fig5.20-low-gain-link1", CH, "fig 5.20", "link 1 RMS tracking error, low-gain PD on "
              "measured velocities / test 1 ('has not seriously degenerated')", 1.5, e_low[0] / e_high[0],
              Tolerance("at_most", why="at most half as large again"),
              reason=f"{e_low[0]:.3g} against {e_high[0]:.3g} rad", figure=fig20, thesis_figure="fig 5.20")
    yield row("fig5.20-low-gain-link2", CH, "fig 5.20", "link 2 RMS tracking error, low-gain PD / test 1 "
              "('much poorer')", 1.5, e_low[1] / e_high[1], Tolerance("at_least", why="half as large again"),
              reason=f"{e_low[1]:.3g} against {e_high[1]:.3g} rad: on the smooth profile link 2's error "
                     f"is its PD's lag, kv/kp = {28 / 132:.2f} s at table 5.1's gains and "
                     f"{4 / 20:.2f} s at the low ones, and the antiphase set points keep link 2 nearly "
                     "still in space, so the interactions the low gains reject worse stay small",
              thesis_figure="fig 5.20")
    r3 = runs[3]
    offsets = _hold_offsets(r3)
    stuck = np.abs(r3.v[:, 1]) < 1e-9
    bias = float(np.mean(np.abs(r3.v_obs[stuck, 1])))
    yield row("fig5.27-offset", CH, "fig 5.27", "test 3: link 2's mean |error| over the last 0.3 s of "
              "each hold ('the links do not reach their set points', points B)", 0.0031, np.mean(offsets),
              Tolerance("at_least", why="beyond one step of link 2's potentiometer (table 3.1)"),
              reason=f"offsets {', '.join(f'{o:.4f}' for o in offsets)} rad", unit="rad",
              thesis_figure="fig 5.21")
    yield row("fig5.27-stuck-bias", CH, "fig 5.27", "test 3: mean |observed second velocity| while "
              "stiction holds link 2 ('over-estimation of the link angular velocity')", 0.02, bias,
              Tolerance("at_least", why="well above zero"), unit="rad/s",
              reason=f"{bias:.3g} rad/s over {100 * stuck.mean():.0f} % of the samples", thesis_figure="fig 5.27")
    p = model.params
    rec = record_of(r3, "test 3")
    form, design = observer_form(p, "bondgraph", "viscous"), observer_form(p, "bondgraph", "none")
    fast = replay_observer(rec, Observer(form, (-40.0,) * 4, integrator="rk4", design_form=design), 34.0)
    slow = replay_observer(rec, Observer(form, (-10.0,) * 4, integrator="euler", design_form=design), 34.0)
    held = np.interp(fast.t, r3.t, stuck.astype(float)) > 0.5
    b_fast, b_slow = (float(np.mean(np.abs(x.v_obs[held, 1]))) for x in (fast, slow))
    fig27 = _plot_527(ctx, r3, fast, slow)
    yield row("fig5.27-faster-poles", CH, "fig 5.27", "test 3 replayed at 34 Hz: the stuck-link bias "
              "with RK4 at −40 / Euler at −10 ('significantly improves the estimation')", 0.5,
              b_fast / b_slow, Tolerance("at_most", why="half"),
              reason=f"{b_fast:.3g} against {b_slow:.3g} rad/s", figure=fig27, thesis_figure="fig 5.27")
    spec1 = specs("test1-smooth-observed")[0]
    unfiltered = run_spec(spec1, observer_filter_hz=None)
    with_f, without = rms((r1.v_obs - r1.v).ravel()), rms((unfiltered.v_obs - unfiltered.v).ravel())
    yield row("s5.4.1-input-filter", CH, "§5.4.1", "test 1: RMS error of the observed velocities with the "
              "15 Hz input filters / without (the thesis ran them 'to prevent aliasing')", 1.1,
              with_f / without, Tolerance("at_most", why="the filters cost the observer at most 10 %"),
              reason=f"{with_f:.3g} against {without:.3g} rad/s: a filter applied after the 34 Hz "
                     "sampling cannot remove what has aliased, only add lag",
              note=f"{with_f:.3g} against {without:.3g} rad/s; filtered at the loop's 34 Hz (Nyquist "
                   "17 Hz) it cannot remove what has already aliased")


def _current_limits(r) -> np.ndarray:
    """Share of the run each amplifier spends below its peak current limit (on its 2 A)."""
    return np.mean(r.current_limit < r.current_limit.max(), axis=0)


def _hold_offsets(r) -> list[float]:
    """Link 2's mean |θd − θ| over the last 0.3 s before each set-point step of the square profile."""
    steps = np.flatnonzero(np.abs(np.diff(r.q_ref[:, 1])) > 1e-6) + 1
    ends = list(r.t[steps][1:]) + [r.t[-1]]
    return [float(np.mean(np.abs((r.q_ref - r.q)[(r.t > e - 0.3) & (r.t <= e), 1]))) for e in ends]


def _plot_test(ctx, k: int, r):
    first = {1: "5.14-5.16", 2: "5.17-5.19", 3: "5.21-5.23", 4: "5.24-5.26"}[k]
    how = "observed" if k in (1, 3) else "measured"
    path = ctx.figure(f"fig-{first.split('-')[0]}-test{k}.png")
    if path is None:
        return None
    from dd2lm_control.plotting import pyplot, save

    fig, axes = pyplot().subplots(3, 2, sharex=True, figsize=(11, 8))
    for j in (0, 1):
        axes[0, j].plot(r.t, r.q_ref[:, j], "k--", lw=0.8, label="set point")
        axes[0, j].plot(r.t, r.q[:, j], "C0-", lw=1.0, label="actual")
        axes[0, j].set_ylabel(f"link {j + 1} angle [rad]")
        axes[1, j].plot(r.t, r.v_meas[:, j], color="0.6", lw=0.6, label="measured")
        axes[1, j].plot(r.t, r.v[:, j], "C0-", lw=1.0, label="actual")
        if r.v_obs is not None:
            axes[1, j].plot(r.t, r.v_obs[:, j], "C1-", lw=1.0, label="observed")
        axes[1, j].set_ylabel(f"link {j + 1} velocity [rad/s]")
        axes[2, j].plot(r.t, r.u_applied[:, j], "C3-", lw=0.8, label="applied")
        for n, s in enumerate((-1, 1)):
            axes[2, j].axhline(s * r.v_max, color="k", lw=0.5, ls=":", label="±24 V" if n == 0 else None)
        axes[2, j].set_ylabel(f"motor {j + 1} voltage [V]")
        axes[2, j].set_xlabel("time [s]")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    fig.suptitle(f"figs {first}: test {k}, {how} velocities, PD at table 5.1 gains, 34 Hz, CONIC link")
    save(fig, path)
    return path.name


def _plot_527(ctx, r, fast, slow):
    path = ctx.figure("fig-5.27-test3-observer.png")
    if path is None:
        return None
    from dd2lm_control.plotting import pyplot

    fig, ax = pyplot().subplots(figsize=(8, 4))
    ax.plot(r.t, r.v[:, 1], "k-", lw=1.0, label="actual")
    ax.plot(slow.t - slow.t[0], slow.v_obs[:, 1], "C1-", lw=0.9, label="implemented: Euler, poles −10")
    ax.plot(fast.t - fast.t[0], fast.v_obs[:, 1], "C2-", lw=0.9, label="simulated: RK4, poles −40")
    return _finish_link2_velocity(fig, ax, "fig 5.27: test 3, observed second velocity at 34 Hz", path)


def _finish_link2_velocity(fig, ax, title: str, path) -> str:
    """Axes, title, legend and grid of a link-2 velocity figure; saved to ``path``, its name."""
    from dd2lm_control.plotting import save

    ax.set_xlabel("time [s]")
    ax.set_ylabel("link 2 velocity [rad/s]")
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, path)
    return path.name
