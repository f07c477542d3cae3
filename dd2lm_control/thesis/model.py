"""Chapters 2-3 and appendix A: the bond graph, its equations, the instruments and the arm.

The thesis's printed equations (eq 2.55, 6.34-6.35) are transcribed here,
independently of the project's generated code, and evaluated at test states
with the arm's parameters; the rest are the numbers chapter 3, appendix A
and the "quoted" columns of tables 4.1-4.3 give.
"""
from __future__ import annotations

import math

import numpy as np

from dd2lm_control.thesis.rows import Tolerance, row
from dd2lm_control.thesis.tasks import nominal_model, task

CH = "model"
#: test states x = (h1 [N·m·s], h2, θ1 [rad], θ2) and inverse-model states (θ1, θ2, ω1, ω2, a1, a2)
E_STATES = ((0.0, 0.0, 0.0, 0.0), (0.01, -0.02, 0.3, 0.7), (-0.03, 0.01, -1.2, 2.1))
INVERSE_STATES = ((0.0, 0.0, 0.0, 0.0, 1.0, -1.0), (0.4, -0.9, 1.5, -2.0, 3.0, 5.0),
                  (-1.1, 2.2, -0.7, 2.5, -4.0, 1.5))


def eq_2_55(p, x) -> np.ndarray:
    """E(x) of eq 2.55 as printed (the non-zero entries; the rest of E is zero)."""
    a = p.arm
    l1, l2, m1, m2, mm = a.l1, a.l2, a.m1, a.m2, a.mm
    E = np.zeros((4, 4))
    E[0, 0] = 4 * (3 * m2 + m1 + 3 * mm) / m1
    E[0, 1] = 6 * math.cos(x[3]) * l1 / l2
    E[0, 2] = E[0, 3] = -6 * math.sin(x[3]) * l1 * x[1] / l2
    E[1, 0] = 6 * math.cos(x[3]) * l2 * m2 / (l1 * m1)
    E[1, 1] = 4
    E[1, 2] = 6 * math.sin(x[3]) * l2 * m2 * x[0] / (l1 * m1)
    E[2, 2] = E[3, 3] = 1
    return E


def eq_6_34_35(p, s) -> np.ndarray:
    """Joint torques (y1, y2) of eq 6.34-6.35 as printed; s = (x1..x4, u1, u2)."""
    a, b = p.arm, p.friction
    l1, l2, m1, m2, mm = a.l1, a.l2, a.m1, a.m2, a.mm
    x1, x2, x3, x4, u1, u2 = s
    s1, c1, s12, c12 = math.sin(x1), math.cos(x1), math.sin(x1 + x2), math.cos(x1 + x2)
    y1 = (2 * ((m1 + 3 * m2 + 3 * mm) * l1 ** 2 + l2 ** 2 * m2) * u1
          - 3 * ((2 * x3 + x4) * c1 * x4 - (2 * u1 + u2) * s1) * s12 * l1 * l2 * m2
          + 3 * (2 * x3 + x4) * s1 * c12 * l1 * l2 * m2 * x4
          + 3 * (2 * u1 + u2) * c12 * c1 * l1 * l2 * m2
          + 2 * l2 ** 2 * m2 * u2 + 6 * b.b1 * x3) / 6
    y2 = (3 * (s1 * u1 + c1 * x3 ** 2) * s12 * l1 * l2 * m2 + 2 * (u1 + u2) * l2 ** 2 * m2
          - 3 * s1 * c12 * l1 * l2 * m2 * x3 ** 2 + 3 * c12 * c1 * l1 * l2 * m2 * u1
          + 6 * b.b2 * x4) / 6
    return np.array((y1, y2))


@task(CH, ["fig2.26-causality", "eq2.55-E", "eq6.34-inverse", "s5.3.2-open-loop-poles"], cost=3.0)
def equations(ctx):
    """The bond graph's causality, E(x), the inverse model and the poles getgains.m saw."""
    from dd2lm_control.observer import design_gain, observer_form
    from dd2lm_sim.bondgraph.causality import assign_causality
    from dd2lm_sim.bondgraph.model import load_model
    from dd2lm_sim.bondgraph.numeric import load_form

    model = nominal_model()
    p = model.params
    c = assign_causality(load_model())
    yield row("fig2.26-causality", CH, "fig 2.26", "states; storage elements in derivative causality",
              [4, 6], [len(c.integral), len(c.derivative)], Tolerance("equal"),
              note=f"states {', '.join(c.integral)}; derivative causality {', '.join(c.derivative)}")
    fwd = load_form("forward", p)
    ours = np.concatenate([fwd.E(x).ravel() for x in E_STATES])
    printed = np.concatenate([eq_2_55(p, x).ravel() for x in E_STATES])
    yield row("eq2.55-E", CH, "eq 2.55", "E(x), 16 entries at 3 states (h1, h2, θ1, θ2)",
              printed, ours, Tolerance("rel", 1e-9, 1e-12, "the same equation, round-off"),
              note="states " + "; ".join(str(x) for x in E_STATES))
    ours = np.concatenate([model.inverse_torque(s[0:2], s[2:4], s[4:6], "viscous")
                           for s in INVERSE_STATES])
    printed = np.concatenate([eq_6_34_35(p, s) for s in INVERSE_STATES])
    yield row("eq6.34-inverse", CH, "eq 6.34", "inverse-model torques τ1, τ2 at 3 states "
              "(θ, ω, ω̇), viscous friction", printed, ours,
              Tolerance("rel", 1e-9, 1e-12, "the same equation, round-off"), unit="N·m")
    gain = design_gain(observer_form(p, "bondgraph", "none"))
    poles = np.sort(np.real(gain.open_loop))[::-1]
    yield row("s5.3.2-open-loop-poles", CH, "§5.3.2", "eigenvalues of E⁻¹A at rest, the frictionless "
              "model of getgains.m", [0.0, 0.0, -0.0239, -0.2067], [poles[0], poles[1], poles[2], poles[3]],
              Tolerance("abs", 5e-5, why="the thesis prints 4 decimals"), unit="1/s")


RPM = 2 * math.pi / 60.0       # rad/s per rpm


@task(CH, ["table3.1-ad", "table3.1-angle", "table3.1-tach", "table3.1-tach-gain", "appA-voltage-constant",
           "s3.2.2-peak-torque"], cost=0.5)
def instruments(ctx):
    """Converter steps of table 3.1 and the motors' peak torques with the EM100B (§3.2.2)."""
    p = nominal_model().params
    d, s = p.daq, p.sensors
    ad = np.array([2 * r / 2 ** d.adc_bits for r in d.adc_range])
    rounding = Tolerance("rel", 0.035, why="the thesis rounds the A/D step to 2 figures (0.0012 V "
                         "for 0.00122 V, 1.7 %) before scaling it, then rounds again")
    yield row("table3.1-ad", CH, "table 3.1", "A/D resolution, motor 1 and 2 boards", [0.0049, 0.0012],
              ad, rounding, unit="V")
    yield row("table3.1-angle", CH, "table 3.1", "angle resolution", [0.0128, 0.0031],
              ad * np.array([s.pot_gain_1, s.pot_gain_2]), rounding, unit="rad")
    yield row("table3.1-tach", CH, "table 3.1", "tachometer resolution", [0.0366, 0.0420],
              ad / np.array([s.tach_gain_1, s.tach_gain_2]), rounding, unit="rad/s")
    yield row("table3.1-tach-gain", CH, "table 3.1", "tachometer gains: 14 and 3 V/krpm in SI",
              [14e-3 / RPM, 3e-3 / RPM], [s.tach_gain_1, s.tach_gain_2],
              Tolerance("rel", 0.005, why="the config's 4 figures"), unit="V·s/rad",
              reason="the config's tachometer gains are not table 3.1's")
    m, amp = p.motor, p.amplifier
    k3 = [24.0e-3 / RPM, 4.95e-3 / RPM]
    yield row("appA-voltage-constant", CH, "appendix A", "back-emf constants k3: 24.0 and 4.95 V/krpm "
              "in SI, against the model's k2 (eq 4.2's k3, k2 the torque constant)", k3, list(m.k2),
              Tolerance("rel", 0.02, why="k3 = k2 in SI for an ideal motor"), unit="V·s/rad",
              reason=f"the model (as the thesis's, otwolm.m) uses one constant for torque and back-emf; "
                     f"appendix A's motor 2 voltage constant is {k3[1]:.4f} V·s/rad, "
                     f"{100 * (k3[1] / m.k2_2 - 1):+.0f} % from its torque constant {m.k2_2:g} N·m/A "
                     f"(motor 1: {100 * (k3[0] / m.k2_1 - 1):+.1f} %)")
    torque = [k2 * min(amp.v_max / ra, amp.i_peak) for k2, ra in zip(m.k2, m.ra)]
    needed = m.k2_2 * amp.v_max / 0.23
    yield row("s3.2.2-peak-torque", CH, "§3.2.2", "peak torque with the EM100B (±24 V, 10 A)",
              [1.62, 0.23], torque, Tolerance("rel", 0.02, why="the thesis's 3 figures"),
              reason=f"the peak is the stall torque k2·24 V/ra: motor 1's k2·24 V/{m.ra_1:g} Ω = "
                     f"{torque[0]:.3f} N·m is the thesis's 1.62 at otwolm_mpa.m's resistance, but motor "
                     f"2's 0.23 N·m needs ra = {needed:.2f} Ω, neither otwolm_mpa.m's {m.ra_2:g} Ω "
                     f"({torque[1]:.3f} N·m) nor appendix A's 3.5 Ω "
                     f"({m.k2_2 * amp.v_max / 3.5:.3f} N·m)", unit="N·m")


#: otwolm_mpa.m (appendix E): the parameters the thesis's models and observer ran with
OTWOLM_MPA = {"l_1": 0.34, "l_2": 0.355, "m_m": 0.56, "m_1": 0.360, "m_2": 0.33, "k2_1": 0.23,
              "k2_2": 0.044, "ra_1": 3.4, "ra_2": 5.0, "b_1": 0.03, "b_2": 0.01}


@task(CH, ["otwolm_mpa.m-parameters", "s2.4.2-rotor-inertia", "tables4.1-4.3-quoted-inertia"], cost=1.5)
def parameters(ctx):
    """The thesis's parameter file against the config, the rotor inertias it neglects, and the
    inertias tables 4.1-4.3 quote as calculated against the model's."""
    from dd2lm_control.identification.scenarios import CONFIGURATIONS
    from dd2lm_sim.arm_model import build_arm_model

    p = nominal_model().params
    a, m, f = p.arm, p.motor, p.friction
    ours = [a.l1, a.l2, a.mm, a.m1, a.m2, m.k2_1, m.k2_2, m.ra_1, m.ra_2, f.b1, f.b2]
    yield row("otwolm_mpa.m-parameters", CH, "otwolm_mpa.m", "model parameters " + ", ".join(OTWOLM_MPA)
              + " (SI)", list(OTWOLM_MPA.values()), ours, Tolerance("rel", 1e-9),
              reason="config/dd2lm.yaml is not the thesis's parameter file",
              note="§3.2.2 weighs the second motor at 0.44 kg, appendix A quotes ra 3.8/3.5 Ω; the "
                   "thesis's model files and observer (otwolm_mpa.m, observer.tas) ran with 0.56 kg "
                   "and 3.4/5 Ω, and so does the project")
    ours = []
    for name in ("identification-joint1", "identification-joint1-motor2", "identification-joint2"):
        _, joint, overrides, _ = CONFIGURATIONS[name]
        arm = build_arm_model(p.replace(**overrides))
        M = np.asarray(arm.rigid.mass_matrix(np.zeros(2)))
        ours.append(M[joint - 1, joint - 1])
    yield row("s2.4.2-rotor-inertia", CH, "§2.4.2", "rotor inertia / link inertia about the joint, "
              "motors 1 and 2 ('rotor moments of inertia are negligible compared with those of the "
              "links')", [0.02, 0.02], [a.jr1 / ours[0], a.jr2 / ours[2]],
              Tolerance("at_most", why="a couple of per cent"), reason="appendix A's rotor inertias "
              "are not small against the model's links")
    yield row("tables4.1-4.3-quoted-inertia", CH, "tables 4.1-4.3",
              "inertia about the joint: link 1; link 1 with motor 2; link 2 (the 'quoted' column)",
              [0.0153, 0.0800, 0.0130], ours, Tolerance("rel", 0.05, why="a calculated inertia"),
              reason=f"the model's links are uniform rods (m·l²/3 = {a.m1 * a.l1 ** 2 / 3:.4f} and "
                     f"{a.m2 * a.l2 ** 2 / 3:.4f} kg·m² from otwolm_mpa.m's m1 {a.m1:g}, m2 {a.m2:g} kg): "
                     f"link 1 is {100 * (ours[0] / 0.0153 - 1):+.1f} %, link 2 "
                     f"{100 * (ours[2] / 0.0130 - 1):+.1f} % from the thesis's calculation, which the "
                     "thesis does not show: it would need link 1 heavier or longer-reaching than a "
                     f"{a.m1:g} kg rod (motor 1's rotor adds only {a.jr1:g} kg·m²) and link 2 lighter; "
                     f"with motor 2 the model is {100 * (ours[1] / 0.0800 - 1):+.1f} %", unit="kg·m²")
