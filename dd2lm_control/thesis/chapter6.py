"""Chapter 6: computed torque in simulation (§6.4.2, figs 6.5-6.9) and on the arm at 28 Hz
(§6.4.3, table 6.1, figs 6.11-6.19).

The simulations are the SIMULAB configuration of figure 6.3: the model arm
at 1 kHz read exactly (noise only on the second velocity in figs 6.8-6.9).
The experiments run under the thesis preset: 28 Hz on the simulated DAQ,
link 2's velocity differentiated, computed torque on the "Sun" behind the
CONIC link, the PD laws on the targets.
"""
from __future__ import annotations

import numpy as np

from dd2lm_control.thesis.common import plot_joints, rms, run_spec, specs
from dd2lm_control.thesis.rows import Tolerance, row
from dd2lm_control.thesis.tasks import task

CH = "ch6"
TIMES = (0.25, 0.5, 1.0, 2.0)   # [s] where eq 6.10's error is compared
OMEGA = 5.0                     # [rad/s]: kp = 25 = ω², kv = 10 = 2ω (§6.4.2)
E0 = np.array((1.0, -1.0))      # [rad]: "an initial set-point error of 1 radian ... and −1 radian"


@task(CH, ["eq6.10-error", "fig6.5-no-feedback", "fig6.6-on-trajectory", "fig6.8-noise",
           "table6.1-ct-damping"], cost=6.0)
def simulations(ctx):
    """§6.4.2: computed torque on the model from a (1, −1) rad error, without and with feedback,
    and with noise on the second velocity."""
    from dd2lm_control import gains as G

    free, fb, noisy = (_ideal(specs(name, preset="modern", duration=4.0)[0], kp)
                       for name, kp in (("ct-no-feedback", 0.0), ("ct-feedback", 25.0),
                                        ("ct-noise-w2", 25.0)))
    limited = run_spec(specs("ct-feedback", preset="modern", duration=1.0)[0])
    e = fb.q_ref - fb.q
    idx = [int(np.argmin(np.abs(fb.t - t))) for t in TIMES]
    analytic = [(E0 + OMEGA * E0 * t) * np.exp(-OMEGA * t) for t in fb.t[idx]]
    fig = plot_joints(ctx.figure("fig-6.6-computed-torque.png"), "figs 6.5-6.9: computed torque from "
                      "(1, −1) rad, kp 25, kv 10, 1 kHz, no amplifier limits", fb.t,
                      [("no feedback", free.q_ref - free.q, "C7-"),
                       ("feedback", e, "C0-"), ("feedback, noisy second velocity", noisy.q_ref - noisy.q, "C1-"),
                       ("eq 6.10", (E0 + OMEGA * E0 * fb.t[:, None]) * np.exp(-OMEGA * fb.t[:, None]), "k--")],
                      "error θd − θ [rad]")
    yield row("eq6.10-error", CH, "eq 6.10", "position error θd − θ of links 1, 2 at 0.25, 0.5, 1, 2 s "
              "from (1, −1) rad: e = (e0 + ω·e0·t)·e^(−ωt), ω = 5", np.ravel(analytic), np.ravel(e[idx]),
              Tolerance("abs", 0.005, why="the model inverts itself exactly; 1 kHz sampling"),
              reason="the inverse model and the arm differ", unit="rad", figure=fig,
              thesis_figure="figs 6.6-6.7",
              note=f"the SIMULAB model: no amplifier limits. Behind the project's ±24 V amplifier the "
                   f"first 0.3 s need up to {np.max(np.abs(_unclamped(limited))):.0f} V and the error "
                   f"at 0.25 s is {(limited.q_ref - limited.q)[idx[0]].round(3).tolist()} rad")
    yield row("fig6.5-no-feedback", CH, "fig 6.5", "error at 4 s with zero gains ('with no feedback "
              "the initial errors are not reduced')", E0, (free.q_ref - free.q)[-1],
              Tolerance("abs", 0.01), unit="rad", thesis_figure="fig 6.5",
              reason="the model inverts the arm exactly, so nothing corrects the initial error")
    after = fb.t >= 2.0
    yield row("fig6.6-on-trajectory", CH, "figs 6.6-6.7", "RMS error after 2 s, both links ('once on "
              "trajectory, the manipulator tracks ... accurately')", [0.001, 0.001], rms(e[after]),
              Tolerance("at_most", why="1 mrad"), unit="rad", thesis_figure="figs 6.6-6.7",
              reason="the inverse model and the arm differ")
    ratio = rms((noisy.q_ref - noisy.q)[after, 1]) / max(rms(e[after, 1]), 1e-12)
    yield row("fig6.8-noise", CH, "figs 6.8-6.9", "link 2 RMS error after 2 s, noise (0.5 rad/s) on the "
              "second velocity / none ('measurement noise ... can degrade the performance')", 2.0, ratio,
              Tolerance("at_least", why="twice the error"), thesis_figure="figs 6.8-6.9",
              reason=f"link 2 RMS error {rms((noisy.q_ref - noisy.q)[after, 1]):.3g} against "
                     f"{rms(e[after, 1]):.3g} rad")
    kp, kv = np.array(G.TABLE_6_1_COMPUTED_TORQUE["kp"]), np.array(G.TABLE_6_1_COMPUTED_TORQUE["kv"])
    yield row("table6.1-ct-damping", CH, "table 6.1", "damping ratio kv/(2√kp) of the computed-torque "
              "gains (eq 6.40: link 1 critically damped, link 2's kv 'reduced below the desired level')",
              [1.0, 6.0 / (2 * np.sqrt(40.0))], kv / (2 * np.sqrt(kp)), Tolerance("rel", 1e-9),
              reason="the project's table 6.1 is not the thesis's")


@task(CH, ["fig6.11-6.16-ct-vs-ij", "fig6.13-pdff-link1", "fig6.13-pdff-link2", "fig6.17-ct-demanding",
           "fig6.19-pdff-breaks-down"], cost=6.0)
def experiments(ctx):
    """§6.4.3: independent joint, PD with velocity feed-forward and computed torque at 28 Hz."""
    from dd2lm_control.trajectories import make_profile

    smooth = {s.label: run_spec(s) for s in specs("compare-smooth")}
    hard = {s.label: run_spec(s) for s in specs("compare-demanding")}
    ct_spec = specs("compare-demanding")[2]
    undelayed = run_spec(ct_spec, link=None)
    milder = run_spec(ct_spec, profile=make_profile("demanding", amplitude=0.6, ramp=1.2))
    ij, ff, ct = "independent joint", "PD + velocity feed-forward", "computed torque"
    e = {k: rms(r.q_ref - r.q) for k, r in smooth.items()}
    h = {k: rms(r.q_ref - r.q) for k, r in hard.items()}
    sat = {k: np.mean(np.abs(r.u_cmd) >= 0.999 * r.v_max, axis=0) for k, r in hard.items()}
    fig_s = _plot_compare(ctx, "fig-6.11-6.16-compare-smooth.png", smooth,
                          "figs 6.11-6.16: link positions, smooth profile, 28 Hz")
    fig_h = _plot_compare(ctx, "fig-6.17-6.19-compare-demanding.png", hard,
                          "figs 6.17-6.19: link positions, demanding profile, 28 Hz")

    def fmt(d):
        return "; ".join(f"{k} {v[0]:.3g}/{v[1]:.3g}" for k, v in d.items())
    yield row("fig6.11-6.16-ct-vs-ij", CH, "figs 6.11-6.16", "RMS tracking error, independent joint / "
              "computed torque, links 1 and 2, smooth profile ('considerably improves the "
              "performance')", [2.0, 2.0], e[ij] / e[ct], Tolerance("at_least", why="half the error"),
              reason=f"RMS errors [rad]: {fmt(e)}", figure=fig_s, thesis_figure="figs 6.11-6.16")
    yield row("fig6.13-pdff-link1", CH, "fig 6.13", "link 1 RMS error, PD + velocity feed-forward / "
              "independent joint ('improves trajectory tracking, especially for the first link')", 0.5,
              e[ff][0] / e[ij][0], Tolerance("at_most", why="half"), reason=f"RMS errors [rad]: {fmt(e)}",
              thesis_figure="figs 6.13-6.14")
    yield row("fig6.13-pdff-link2", CH, "fig 6.13", "link 2 RMS error, PD + velocity feed-forward / "
              "computed torque ('link interaction is still high ... undermines the tracking of the "
              "second link')", 2.0, e[ff][1] / e[ct][1], Tolerance("at_least", why="twice"),
              reason=f"RMS errors [rad]: {fmt(e)}", thesis_figure="figs 6.13-6.16")
    yield row("fig6.17-ct-demanding", CH, "figs 6.17-6.18", "computed torque's RMS error, demanding / "
              "smooth profile, links 1 and 2 ('partially degraded ... still capable of tracking')",
              [3.0, 3.0], h[ct] / e[ct], Tolerance("at_most", why="at most three times"),
              reason=f"RMS errors [rad], demanding: {fmt(h)}; computed torque saturates motors 1/2 "
                     f"{100 * sat[ct][0]:.0f}/{100 * sat[ct][1]:.0f} % of the samples: the project's "
                     "demanding profile (±0.8 rad reversals in 1.1 s, 17/22 V of feed-forward of the "
                     "24 V) leaves no margin for the feedback, and the CONIC link delays every "
                     f"command by a period ({1e3 * ct_spec.link.delay:.1f} ms), so the loop oscillates "
                     f"into the limits. Without the delay it tracks "
                     f"({'/'.join(f'{v:.3g}' for v in rms(undelayed.q_ref - undelayed.q))} rad), and "
                     f"with the delay at 0.6 rad in 1.2 s (13 V) too "
                     f"({'/'.join(f'{v:.3g}' for v in rms(milder.q_ref - milder.q))} rad); the thesis "
                     "gives figure 6.17's profile in no numbers", figure=fig_h,
              thesis_figure="figs 6.17-6.18")
    yield row("fig6.19-pdff-breaks-down", CH, "fig 6.19", "RMS error, PD + velocity feed-forward / "
              "computed torque on the demanding profile, links 1 and 2 ('completely breaks down' "
              "while computed torque tracks)", [3.0, 3.0], h[ff] / h[ct],
              Tolerance("at_least", why="three times the error"),
              reason=f"RMS errors [rad]: {fmt(h)}: computed torque breaks down too (see "
                     "fig6.17-ct-demanding)", thesis_figure="fig 6.19")


def _ideal(spec, kp: float):
    """``spec`` as SIMULAB ran it (figure 6.3): no amplifier limits in the arm or the controller."""
    from dataclasses import replace

    from dd2lm_control.controllers import make_controller
    from dd2lm_control.thesis.tasks import nominal_model

    controller = make_controller("computed_torque", nominal_model(), kp=kp, kv=2 * np.sqrt(kp),
                                 v_max=1e6)
    return run_spec(spec, arm=replace(spec.arm, amplifier=False), controller=controller)


def _unclamped(result) -> np.ndarray:
    """The voltages computed torque asked for over a run, before the ±v_max clamp [V]."""
    from dd2lm_sim.signals import JointState, Reference

    law = result.spec.controller
    return np.array([law.law(t, JointState(q, v), Reference(qr, vr, ar))
                     for t, q, v, qr, vr, ar in zip(result.t, result.q, result.v, result.q_ref,
                                                    result.v_ref, result.a_ref)])


def _plot_compare(ctx, name, runs, title):
    path = ctx.figure(name)
    first = next(iter(runs.values()))
    series = [("set point", first.q_ref, "k--")]
    series += [(label, r.q, f"C{k}-") for k, (label, r) in enumerate(runs.items())]
    return plot_joints(path, title, first.t, series, "angle [rad]")
