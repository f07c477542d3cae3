"""Appendix C: chapter 5's tests with the 12 Hz eight-pole elliptic anti-aliasing filters
(tests 1af-4af, 34 Hz) and without the observer at 108 Hz with 50 Hz filters (test 5af).

"Oscillation" here is the RMS of a motor voltage above 1.5 Hz (the voltage less its
zero-phase low-pass): the set points move slower than that, chatter does not.
"""
from __future__ import annotations

import numpy as np

from dd2lm_control.thesis.common import plot_joints, rms, run_spec, specs
from dd2lm_control.thesis.rows import Tolerance, row
from dd2lm_control.thesis.tasks import task

CH = "appc"


def oscillation(r, cutoff_hz: float = 1.5) -> np.ndarray:
    """RMS of each applied voltage above ``cutoff_hz`` [V]."""
    from scipy.signal import butter, filtfilt

    fs = r.spec.rate
    b, a = butter(2, cutoff_hz, fs=fs)
    return rms(r.u_applied - filtfilt(b, a, r.u_applied, axis=0))


def lag(t, signal, reference, max_lag: float = 0.3) -> float:
    """Delay [s] of ``signal`` behind ``reference`` maximising their correlation."""
    dt = float(t[1] - t[0])
    n = int(max_lag / dt)
    s, ref = signal - signal.mean(), reference - reference.mean()
    scores = [np.dot(s[k:], ref[:len(ref) - k]) for k in range(n)]
    return float(np.argmax(scores) * dt)


@task(CH, ["appC-observer-better", "appC-observer-better-square", "appC-filters-degrade",
           "figC.5-observer-leads", "appC-5af-less",
           "appC-5af-voltages"], cost=6.0)
def anti_aliasing(ctx):
    """Tests 1af-5af against each other and against chapter 5's tests 1-2."""
    af = {k: run_spec(specs(f"test{k}af")[0]) for k in (1, 2, 3, 4, 5)}
    plain = {k: run_spec(specs(name)[0]) for k, name in ((1, "test1-smooth-observed"),
                                                          (2, "test2-smooth-measured"))}
    osc = {k: oscillation(r) for k, r in af.items()}
    osc0 = {k: oscillation(r) for k, r in plain.items()}
    noise = [rms(r.v_meas - r.v) for r in (plain[1], af[1])]

    def fmt(o):
        return "/".join(f"{v:.2f}" for v in o)
    fig = plot_joints(ctx.figure("fig-C.4-test2af.png"), "figs C.4-C.6: test 2af, measured velocities "
                      "through the 12 Hz anti-aliasing filters, 34 Hz", af[2].t,
                      [("measured", af[2].v_meas, "C7-"), ("actual", af[2].v, "C0-")], "velocity [rad/s]")
    yield row("appC-observer-better", CH, "appendix C.3", "motor-voltage oscillation (worse motor), "
              "test 2af (measured velocities) / test 1af (observed) ('considerably better when observed "
              "angular velocities are used')", 2.0, max(osc[2]) / max(osc[1]),
              Tolerance("at_least", why="twice the oscillation"),
              reason=f"oscillation [V], motor 1/2: 1af {fmt(osc[1])}, 2af {fmt(osc[2])}", figure=fig,
              thesis_figure="figs C.1-C.6")
    sat = {k: np.mean(np.abs(af[k].u_cmd) >= 0.999 * af[k].v_max, axis=0) for k in (3, 4)}
    yield row("appC-observer-better-square", CH, "appendix C.3", "share of samples at ±24 V (worse "
              "motor), test 4af (measured) / test 3af (observed), square set points", 2.0,
              max(sat[4]) / max(sat[3]), Tolerance("at_least", why="twice as often"),
              reason=f"saturated shares motor 1/2: 3af {fmt(sat[3])}, 4af {fmt(sat[4])}",
              thesis_figure="figs C.7-C.12")
    yield row("appC-filters-degrade", CH, "appendix C.3", "motor-voltage oscillation (worse motor) with "
              "the filters / without: tests 1af/1 and 2af/2 ('degraded by the use of the anti-aliasing "
              "filters whether the observer is used or not')", [1.0, 1.0],
              [max(osc[1]) / max(osc0[1]), max(osc[2]) / max(osc0[2])],
              Tolerance("at_least", why="no better with the filters"),
              reason=f"oscillation [V]: test 1 {fmt(osc0[1])}, 1af {fmt(osc[1])}; test 2 {fmt(osc0[2])}, "
                     f"2af {fmt(osc[2])}: the filters take out more noise than their delay costs. Our "
                     "instrument noise is white at the simulation's 1 ms step, so the 12 Hz filters "
                     f"cut the measured velocities' noise from {fmt(noise[0])} to {fmt(noise[1])} rad/s "
                     "(tests 1, 1af) while adding 56 ms of delay; the thesis does not characterise its "
                     "arm's noise spectrum (2af uses the filtered tachometer, test 2 the differentiated "
                     "angle)", thesis_figure="figs C.1-C.6")
    r1, r2 = af[1], af[2]
    lag_meas = lag(r2.t, r2.v_meas[:, 0], r2.v[:, 0])
    lag_obs = lag(r1.t, r1.v_obs[:, 0], r1.v[:, 0])
    yield row("figC.5-observer-leads", CH, "fig C.5", "delay of the measured link-1 velocity behind the "
              "actual (test 2af) minus that of the observed one (test 1af) ('the observed velocities "
              "... lead the measured angular velocities by a considerable margin')", 0.02,
              lag_meas - lag_obs, Tolerance("at_least", why="more than half a 34 Hz sample"),
              reason=f"delays {lag_meas * 1e3:.0f} and {lag_obs * 1e3:.0f} ms: corrected by the "
                     "filtered angles and link-1 velocity with poles at −10, the observer follows "
                     "the filters' delay; its model, driven by the undelayed voltages, leads only "
                     "where the feedback is weak", unit="s",
              thesis_figure="fig C.5")
    yield row("appC-5af-less", CH, "appendix C.3.1", "motor-voltage oscillation (worse motor), test 5af "
              "(108 Hz, 50 Hz filters) / test 2af ('the oscillatory response has been reduced')", 1.0,
              max(osc[5]) / max(osc[2]), Tolerance("at_most", why="less oscillation"),
              reason=f"oscillation [V]: 5af {fmt(osc[5])}, 2af {fmt(osc[2])}", thesis_figure="figs C.13-C.14")
    yield row("appC-5af-voltages", CH, "appendix C.3.1", "motor-voltage oscillation (worse motor), test "
              "5af / test 1af ('still poor in comparison to the observer enhanced manipulator, "
              "especially with respect to the motor actuation voltages')", 2.0, max(osc[5]) / max(osc[1]),
              Tolerance("at_least", why="twice the observer's"),
              reason=f"oscillation [V]: 5af {fmt(osc[5])}, 1af {fmt(osc[1])}", thesis_figure="fig C.14")
