"""The DD2lm bond graph against the thesis (eq 2.47-2.55, 6.34-6.35, appendices B, E) and Pinocchio."""
import json
import subprocess
import sys
from math import cos, sin

import numpy as np
import pytest
from arm_closed_form import thesis_inverse
from lambdified import lambdify

from dd2lm_control.observer.form import ObserverForm
from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.bondgraph import bind_parameters, load_model
from dd2lm_sim.bondgraph.backend import BondGraphArm
from dd2lm_sim.bondgraph.forms import dd2lm_forms
from dd2lm_sim.bondgraph.linearise import eigenvalues, linearise
from dd2lm_sim.params import load_params
from dd2lm_sim.rigid_body import PinocchioArm

T_OBFB = np.array([[1.1516, 0, 1.9888], [0.1995, 0, 1.3778], [1, 10, 0], [-1, 0, 19.9667]])


@pytest.fixture(scope="module")
def thesis():
    return load_params()


@pytest.fixture(scope="module")
def compiled():
    return {k: lambdify(f) for k, f in dd2lm_forms().items()}


def pvec(form_c, params):
    return form_c.params(bind_parameters(load_model(), params))


def eq_2_55(P, x):
    """E of eq 2.55 / B.28 as printed (x = h1, h2, th1, th2)."""
    a = P.arm
    E = np.eye(4)
    E[0, 0] = 4 * (3 * a.m2 + a.m1 + 3 * a.mm) / a.m1
    E[0, 1] = 6 * cos(x[3]) * a.l1 / a.l2
    E[0, 2] = E[0, 3] = -6 * sin(x[3]) * a.l1 * x[1] / a.l2
    E[1, 0] = 6 * cos(x[3]) * a.l2 * a.m2 / (a.l1 * a.m1)
    E[1, 1] = 4
    E[1, 2] = 6 * sin(x[3]) * a.l2 * a.m2 * x[0] / (a.l1 * a.m1)
    return E


def eq_b18_b21(P, x, u):
    """χ̇ of appendix B (B.18-B.21): u = v1, v2 and observer inputs u3..u6."""
    a, m, f = P.arm, P.motor, P.friction
    l1, l2, m1, m2 = a.l1, a.l2, a.m1, a.m2
    k1, k2, r1, r2, b1, b2 = m.k2_1, m.k2_2, m.ra_1, m.ra_2, f.b1, f.b2
    x1, x2 = x[0], x[1]
    c1 = -(12 * (((b1 + b2) * r2 + k2 ** 2) * r1 + r2 * k1 ** 2) * l2 ** 2 * m2 * x1
           - ((r2 * u[2] - k2 * u[1]) * r1 + r2 * k1 * u[0]) * l2 ** 2 * m2 * l1 ** 2 * m1
           - 12 * (r2 * b2 + k2 ** 2) * r1 * l1 ** 2 * m1 * x2) / (l2 ** 2 * m2 * r1 * r2 * l1 ** 2 * m1)
    c2 = (12 * (l2 ** 2 * m2 * x1 - l1 ** 2 * m1 * x2) * (r2 * b2 + k2 ** 2)
          + (r2 * u[3] + k2 * u[1]) * l2 ** 2 * m2 * l1 ** 2 * m1) / (l2 ** 2 * m2 * r2 * l1 ** 2 * m1)
    c3 = (l1 ** 2 * m1 * u[4] + 12 * x1) / (l1 ** 2 * m1)
    c4 = ((l1 ** 2 * m1 * u[5] - 12 * x1) * l2 ** 2 * m2 + 12 * l1 ** 2 * m1 * x2) / (l2 ** 2 * m2 * l1 ** 2 * m1)
    y = [12 * x1 / (l1 ** 2 * m1), 12 * (l1 ** 2 * m1 * x2 - l2 ** 2 * m2 * x1) / (l2 ** 2 * m2 * l1 ** 2 * m1),
         12 * x1 / (l1 ** 2 * m1), 12 * x2 / (l2 ** 2 * m2), x[2], x[3]]
    return np.array([c1, c2, c3, c4]), np.array(y)


def otwolm(P):
    """E, A, B, C of otwolm.m (appendix E) at rest, b = 0."""
    a, m = P.arm, P.motor
    l1, l2, m1, m2, mm = a.l1, a.l2, a.m1, a.m2, a.mm
    k1, k2, r1, r2 = m.k2_1, m.k2_2, m.ra_1, m.ra_2
    E = np.eye(4)
    E[0, 0], E[0, 1] = 4 * (3 * m2 + m1 + 3 * mm) / m1, 6 * l1 / l2
    E[1, 0], E[1, 1] = 6 * l2 * m2 / (l1 * m1), 4
    A = np.zeros((4, 4))
    A[0, 0] = -12 * (r1 * k2 ** 2 + r2 * k1 ** 2) / (r1 * r2 * l1 ** 2 * m1)
    A[0, 1] = 12 * k2 ** 2 / (l2 ** 2 * m2 * r2)
    A[1, 0] = 12 * k2 ** 2 / (r2 * l1 ** 2 * m1)
    A[1, 1] = -12 * k2 ** 2 / (l2 ** 2 * m2 * r2)
    A[2, 0], A[3, 0], A[3, 1] = 12 / (l1 ** 2 * m1), -12 / (l1 ** 2 * m1), 12 / (l2 ** 2 * m2)
    B = np.array([[k1 / r1, -k2 / r2], [0, k2 / r2], [0, 0], [0, 0]])
    C = np.zeros((4, 4))
    C[0, 0], C[1, 0], C[1, 1], C[2, 2], C[3, 3] = 12 / (l1 ** 2 * m1), -12 / (l1 ** 2 * m1), 12 / (l2 ** 2 * m2), 1, 1
    return E, A, B, C


def random_states(rng, n=30):
    return (rng.uniform(-np.pi, np.pi, (n, 2)), rng.uniform(-5, 5, (n, 2)),
            rng.uniform(-50, 50, (n, 2)), rng.uniform(-24, 24, (n, 2)))


def test_state_order_and_names_are_eq_2_31():
    f = dd2lm_forms()["forward"]
    assert [s.name for s in f.states] == ["h1", "h2", "th1", "th2"]
    assert [s.name for s in f.nonstates] == ["mx1", "my1", "mmx", "mmy", "mx2", "my2"]
    assert [s.name for s in f.inputs] == ["v1", "v2"]


def test_E_is_eq_2_55_and_observer_equations_are_appendix_B(thesis, compiled, rng):
    fwd, obs = compiled["forward"], compiled["observer"]
    p = pvec(fwd, thesis)
    for _ in range(30):
        x = rng.uniform(-3, 3, 4) * [0.01, 0.01, 1, 1]
        u = rng.uniform(-10, 10, 6)
        np.testing.assert_allclose(fwd.E(x, p), eq_2_55(thesis, x), rtol=1e-12, atol=1e-12)
        chi, y = eq_b18_b21(thesis, x, u)
        np.testing.assert_allclose(obs.rhs(x, u, p), chi, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(obs.y(x, u, p), y, rtol=1e-12, atol=1e-12)
        # without observer inputs the observer is the forward model (eq 2.47-2.50)
        u[2:] = 0
        np.testing.assert_allclose(fwd.rhs(x, u[:2], p), eq_b18_b21(thesis, x, u)[0],
                                   rtol=1e-10, atol=1e-12)


def test_inverse_is_eq_6_34_6_35_and_rnea(thesis, rng):
    bg, pin_arm = BondGraphArm(thesis), PinocchioArm(thesis)
    for q, v, a, _ in zip(*random_states(rng)):
        np.testing.assert_allclose(bg.inverse_torque_viscous(q, v, a),
                                   thesis_inverse(thesis, q, v, a), rtol=0, atol=1e-9)
        np.testing.assert_allclose(bg.inverse(q, v, a), pin_arm.inverse(q, v, a), rtol=0, atol=1e-9)


def test_forward_with_voltages_is_pinocchio_plus_motor(thesis, rng):
    bg, ref = BondGraphArm(thesis), build_arm_model(thesis, "pinocchio")
    pin_arm = PinocchioArm(thesis)
    for q, v, _, u in zip(*random_states(rng)):
        np.testing.assert_allclose(bg.forward_voltage(q, v, u), ref.forward_from_voltage(q, v, u),
                                   rtol=0, atol=1e-9)
        tau = u / 10
        np.testing.assert_allclose(bg.forward(q, v, tau), pin_arm.forward(q, v, tau), rtol=0, atol=1e-9)


@pytest.mark.parametrize("friction", ["none", "viscous", "stiction"])
def test_arm_model_bondgraph_backend_matches_pinocchio(thesis, rng, friction):
    bg, ref = build_arm_model(thesis, "bondgraph"), build_arm_model(thesis, "pinocchio")
    for q, v, a, u in zip(*random_states(rng, 10)):
        np.testing.assert_allclose(bg.inverse_voltage(q, v, a, friction),
                                   ref.inverse_voltage(q, v, a, friction), atol=1e-9)
        np.testing.assert_allclose(bg.forward_from_voltage(q, v, u, friction),
                                   ref.forward_from_voltage(q, v, u, friction), atol=1e-9)


def test_rotor_inertia_is_refused_by_the_bond_graph(thesis):
    with pytest.raises(ValueError, match="rotor_inertia"):
        BondGraphArm(thesis.replace(rotor_inertia=True))


def test_dynamics_cli_with_bondgraph_backend(tmp_path):
    csv = tmp_path / "s.csv"
    csv.write_text("q1,q2,v1,v2,a1,a2\n0.1,0.2,0.3,-0.4,2.0,-3.0\n1.0,-2.0,3.0,1.0,-20,5\n")
    outs = [subprocess.run([sys.executable, "-m", "dd2lm.cli.main", "dynamics", "inverse",
                            str(csv), "--backend", b], capture_output=True, text=True, check=True).stdout
            for b in ("pinocchio", "bondgraph")]
    rows = [np.array([[float(c) for c in line.split(",")] for line in o.split()[1:]]) for o in outs]
    np.testing.assert_allclose(rows[1], rows[0], atol=1e-9)


def test_linearised_at_rest_matches_otwolm_and_section_5_3_2(thesis):
    P = thesis.replace(b1=0, b2=0)
    form = dd2lm_forms()["forward"]
    p = lambdify(form).params(bind_parameters(load_model(), P))
    lin = linearise(form, np.zeros(4), np.zeros(2), p)
    E, A, B, C = otwolm(P)
    np.testing.assert_allclose(lin["E"], E, rtol=1e-12)
    np.testing.assert_allclose(lin["A"], A, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(lin["B"], B, rtol=1e-12)
    np.testing.assert_allclose(lin["C"][[0, 1, 4, 5]], C, rtol=1e-12)
    np.testing.assert_allclose(lin["D"], 0)
    ev = eigenvalues(lin)
    np.testing.assert_allclose(ev.real, [-0.2067, -0.0239, 0, 0], atol=5e-5)
    np.testing.assert_allclose(ev.imag, 0, atol=1e-12)


def test_linearize_cli_json():
    out = subprocess.run([sys.executable, "-m", "dd2lm.cli.main", "linearize",
                          "--at", "q1=0,q2=0,v1=0,v2=0", "--set", "b1=0", "--set", "b2=0", "--json"],
                         capture_output=True, text=True, check=True).stdout
    data = json.loads(out)
    assert set(data) == {"A", "B", "C", "D", "E", "eigenvalues"}
    assert np.array(data["A"]).shape == (4, 4) and np.array(data["C"]).shape == (6, 4)
    np.testing.assert_allclose(sorted(e[0] for e in data["eigenvalues"]), [-0.2067, -0.0239, 0, 0], atol=5e-5)
    bad = subprocess.run([sys.executable, "-m", "dd2lm.cli.main", "linearize", "--at", "q1=0"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "missing q2, v1, v2" in bad.stderr


def test_thesis_observer_gain_places_the_error_poles_near_minus_10(thesis):
    ob = ObserverForm(thesis.replace(b1=0, b2=0), outputs=("w1", "th1", "th2"))
    assert ob.state_names == ("h1", "h2", "th1", "th2")
    lin = ob.linearize(np.zeros(4), np.zeros(2))
    poles = np.linalg.eigvals(np.linalg.solve(lin["E"], lin["A"] - T_OBFB @ lin["C"]))
    np.testing.assert_allclose(poles, -10, atol=0.05)


def test_observer_form_api(thesis, rng):
    ob = ObserverForm(thesis)
    assert ob.output_names == ("w1", "w2", "wa1", "wa2", "th1", "th2")
    arm = build_arm_model(thesis, "pinocchio")
    for q, v, _, u in zip(*random_states(rng, 10)):
        x = ob.state_from_joint(q, v)
        q2, v2 = ob.joint_from_state(x)
        np.testing.assert_allclose(q2, q, atol=1e-12)
        np.testing.assert_allclose(v2, v, atol=1e-12)
        y = ob.outputs(x, u)
        np.testing.assert_allclose(y[[0, 1, 4, 5]], np.r_[v, q], atol=1e-12)
        np.testing.assert_allclose(y[[2, 3]], [v[0], v[0] + v[1]], atol=1e-12)
        # with l = 0 the observer state derivative gives the arm's accelerations
        xd = ob.xdot(x, u, np.zeros(4))
        J = np.array([12 / (thesis.arm.l1 ** 2 * thesis.arm.m1), 12 / (thesis.arm.l2 ** 2 * thesis.arm.m2)])
        acc = np.array([xd[0] * J[0], xd[1] * J[1] - xd[0] * J[0]])
        np.testing.assert_allclose(acc, arm.forward_from_voltage(q, v, u), atol=1e-9)
        # each observer input adds to its own row of E·ẋ
        l = rng.normal(size=4)
        np.testing.assert_allclose(ob.rhs(x, u, l) - ob.rhs(x, u, np.zeros(4)), l, atol=1e-12)


def eq_2_32_2_45(P, x, u, zd):
    """DAE form as printed: ẋ (2.32-2.35) with the thesis's ż, and z (2.40-2.45)."""
    a, m, f = P.arm, P.motor, P.friction
    l1, l2, m1, m2, mm = a.l1, a.l2, a.m1, a.m2, a.mm
    k1, k2, r1, r2, b1, b2 = m.k2_1, m.k2_2, m.ra_1, m.ra_2, f.b1, f.b2
    x1, x2, x3, x4 = x
    xd1 = (-24 * (((b2 + b1) * r1 + k1 ** 2) * r2 + r1 * k2 ** 2) * l2 ** 2 * m2 * x1
           + 24 * (r2 * b2 + k2 ** 2) * l1 ** 2 * m1 * r1 * x2
           + 2 * (r2 * k1 * u[0] - r1 * k2 * u[1]) * l1 ** 2 * l2 ** 2 * m1 * m2
           - (zd[0] + 2 * zd[2] + 2 * zd[4]) * sin(x3) * l1 ** 3 * l2 ** 2 * m1 * m2 * r2 * r1
           - (zd[1] + 2 * zd[3] + 2 * zd[5]) * cos(x3) * l1 ** 3 * l2 ** 2 * m1 * m2 * r2 * r1
           ) / (2 * l1 ** 2 * l2 ** 2 * m1 * m2 * r2 * r1)
    xd2 = -(24 * (l1 ** 2 * m1 * x2 - l2 ** 2 * m2 * x1) * (r2 * b2 + k2 ** 2)
            + sin(x3 + x4) * l1 ** 2 * l2 ** 3 * m1 * m2 * r2 * zd[2]
            + cos(x3 + x4) * l1 ** 2 * l2 ** 3 * m1 * m2 * r2 * zd[3]
            - 2 * l1 ** 2 * l2 ** 2 * m1 * m2 * k2 * u[1]) / (2 * l1 ** 2 * l2 ** 2 * m1 * m2 * r2)
    xd3 = 12 * x1 / (l1 ** 2 * m1)
    xd4 = 12 * (l1 ** 2 * m1 * x2 - l2 ** 2 * m2 * x1) / (l1 ** 2 * l2 ** 2 * m1 * m2)
    z = [6 * sin(x3) * x1 / l1, 6 * cos(x3) * x1 / l1,
         6 * (sin(x3 + x4) * l1 * m1 * x2 + 2 * sin(x3) * l2 * m2 * x1) / (l1 * l2 * m1),
         6 * (cos(x3 + x4) * l1 * m1 * x2 + 2 * cos(x3) * l2 * m2 * x1) / (l1 * l2 * m1),
         12 * sin(x3) * mm * x1 / (l1 * m1), 12 * cos(x3) * mm * x1 / (l1 * m1)]
    return np.array([xd1, xd2, xd3, xd4]), np.array(z)


def test_dae_form_is_eq_2_32_to_2_45(thesis, rng):
    import sympy as sp
    form = dd2lm_forms()["forward"]
    args = (list(form.states), list(form.inputs), [sp.Symbol(f"dz_{z.name}") for z in form.nonstates],
            list(form.parameters))
    dae = sp.lambdify(args, form.dae, "numpy")
    zf = sp.lambdify((list(form.states), list(form.parameters)), form.z, "numpy")
    p = lambdify(form).params(bind_parameters(load_model(), thesis))
    # thesis z = (m1 x1', m1 y1', m2 x2', m2 y2', mm xt1', mm yt1') with x velocities negated;
    # ours (mx1, my1, mmx, mmy, mx2, my2) are the momenta along +x, +y
    order, sign = [0, 1, 4, 5, 2, 3], np.array([-1, 1, -1, 1, -1, 1])
    for _ in range(20):
        x = rng.uniform(-3, 3, 4) * [0.01, 0.01, 1, 1]
        u, zd = rng.uniform(-10, 10, 2), rng.uniform(-1, 1, 6)
        xd, z = eq_2_32_2_45(thesis, x, u, zd)
        ours_zd = (sign * zd)[order]
        np.testing.assert_allclose(np.ravel(dae(x, u, ours_zd, p)), xd, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(np.ravel(zf(x, p)), (sign * z)[order], rtol=1e-12, atol=1e-14)


def test_inverse_constrained_states_are_eq_6_18_to_6_33(thesis, rng):
    """z and ż of the inverse model (figure 6.2) against eq 6.18-6.25 and 6.26-6.33."""
    import sympy as sp
    form = dd2lm_forms()["inverse"]
    assert [s.name for s in form.states] == ["th1", "th2", "w1", "w2"]
    assert [s.name for s in form.nonstates] == ["h1", "h2", "mx1", "my1", "mmx", "mmy", "mx2", "my2"]
    args = (list(form.states), list(form.inputs), list(form.parameters))
    zf = sp.lambdify(args, form.z, "numpy")
    zdf = sp.lambdify(args, form.G * form.rhs, "numpy")
    p = lambdify(form).params(bind_parameters(load_model(), thesis))
    a = thesis.arm
    l1, l2, m1, m2, mm = a.l1, a.l2, a.m1, a.m2, a.mm
    # ours[k] = sign[k] * thesis[order[k]]: x-momenta are negated in the thesis
    order = [0, 3, 1, 2, 6, 7, 4, 5]
    sign = np.array([1, 1, -1, 1, -1, 1, -1, 1])
    for _ in range(10):
        x1, x2, x3, x4 = x = rng.uniform(-3, 3, 4)
        u1, u2 = u = rng.uniform(-20, 20, 2)
        s1, c1, s12, c12 = sin(x1), cos(x1), sin(x1 + x2), cos(x1 + x2)
        z = [l1 ** 2 * m1 * x3 / 12, s1 * l1 * m1 * x3 / 2, c1 * l1 * m1 * x3 / 2,
             (x3 + x4) * l2 ** 2 * m2 / 12,
             ((x3 + x4) * s12 * l2 + 2 * s1 * l1 * x3) * m2 / 2,
             ((x3 + x4) * c12 * l2 + 2 * c1 * l1 * x3) * m2 / 2,
             s1 * l1 * mm * x3, c1 * l1 * mm * x3]
        zd = [l1 ** 2 * m1 * u1 / 12, (s1 * u1 + c1 * x3 ** 2) * l1 * m1 / 2,
              -(s1 * x3 ** 2 - c1 * u1) * l1 * m1 / 2, (u1 + u2) * l2 ** 2 * m2 / 12,
              m2 / 2 * ((x3 + x4) ** 2 * c12 * l2 + 2 * s1 * l1 * u1 + (u1 + u2) * s12 * l2
                        + 2 * c1 * l1 * x3 ** 2),
              -m2 / 2 * ((x3 + x4) ** 2 * s12 * l2 - 2 * c1 * l1 * u1 + 2 * s1 * l1 * x3 ** 2
                         - (u1 + u2) * c12 * l2),
              (s1 * u1 + c1 * x3 ** 2) * l1 * mm, -(s1 * x3 ** 2 - c1 * u1) * l1 * mm]
        np.testing.assert_allclose(np.ravel(zf(x, u, p)), sign * np.array(z)[order], atol=1e-12)
        np.testing.assert_allclose(np.ravel(zdf(x, u, p)), sign * np.array(zd)[order], atol=1e-10)


def test_plant_runs_on_the_bondgraph_backend(thesis, rng):
    """mass_bias from the generated inverse equals Pinocchio; the simulated arm agrees."""
    from dd2lm_sim.plant import Plant
    bg, pin_arm = BondGraphArm(thesis), PinocchioArm(thesis)
    for q, v, _, _ in zip(*random_states(rng, 10)):
        m11, m12, m22, c1, c2 = bg.mass_bias(*q, *v)
        np.testing.assert_allclose([[m11, m12], [m12, m22]], pin_arm.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose([c1, c2], pin_arm.bias(q, v), atol=1e-12)
    ends = []
    for backend in ("pinocchio", "bondgraph"):
        plant = Plant(build_arm_model(thesis, backend))
        plant.reset(np.array([0.3, -0.5]), np.array([0.5, 1.0]))
        for k in range(500):
            plant.step(1e-3, np.array([3.0 * np.sin(5e-3 * k), -1.0]))
        ends.append(np.r_[plant.q, plant.v])
    np.testing.assert_allclose(ends[1], ends[0], atol=1e-12)


def test_exact_linearisation_about_a_moving_point_matches_finite_differences(thesis):
    form = dd2lm_forms()["forward"]
    c = lambdify(form)
    p = c.params(bind_parameters(load_model(), thesis))
    x0, u0 = np.array([0.02, -0.01, 0.4, 1.2]), np.array([5.0, -2.0])
    lin = linearise(form, x0, u0, p, exact=True)
    h = 1e-6
    fd = np.column_stack([(c.xdot(x0 + h * e, u0, p) - c.xdot(x0 - h * e, u0, p)) / (2 * h)
                          for e in np.eye(4)])
    np.testing.assert_allclose(np.linalg.solve(lin["E"], lin["A"]), fd, rtol=1e-6, atol=1e-6)
    # the thesis's form (eq 5.16) differs off rest: E varies with th2 and the momenta
    thesis_form = linearise(form, x0, u0, p)
    assert not np.allclose(np.linalg.solve(thesis_form["E"], thesis_form["A"]), fd, atol=1e-3)
    # at rest both agree
    rest = [linearise(form, np.zeros(4), np.zeros(2), p, exact=e)["A"] for e in (False, True)]
    np.testing.assert_allclose(rest[0], rest[1], atol=1e-15)
