"""The DD2lm bond graph against the thesis (eq 2.47-2.55, 6.34-6.35, appendices B, E) and Pinocchio."""
import json
import subprocess
import sys
from math import cos, sin

import numpy as np
import pytest
from arm_closed_form import thesis_inverse

from dd2lm_sim.arm_model import ArmModel
from dd2lm_sim.bondgraph import bind_parameters, load_model
from dd2lm_sim.bondgraph.backend import BondGraphArm
from dd2lm_sim.bondgraph.forms import dd2lm_forms
from dd2lm_sim.bondgraph.linearise import eigenvalues, linearise
from dd2lm_sim.bondgraph.observer import observer_model
from dd2lm_sim.params import load_params
from dd2lm_sim.rigid_body import PinocchioArm

T_OBFB = np.array([[1.1516, 0, 1.9888], [0.1995, 0, 1.3778], [1, 10, 0], [-1, 0, 19.9667]])


@pytest.fixture(scope="module")
def thesis():
    return load_params()


@pytest.fixture(scope="module")
def compiled():
    return {k: f.lambdify() for k, f in dd2lm_forms().items()}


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
    bg, ref = BondGraphArm(thesis), ArmModel(thesis, "pinocchio", "viscous")
    pin_arm = PinocchioArm(thesis)
    for q, v, _, u in zip(*random_states(rng)):
        np.testing.assert_allclose(bg.forward_voltage(q, v, u), ref.forward_from_voltage(q, v, u),
                                   rtol=0, atol=1e-9)
        tau = u / 10
        np.testing.assert_allclose(bg.forward(q, v, tau), pin_arm.forward(q, v, tau), rtol=0, atol=1e-9)


@pytest.mark.parametrize("friction", ["none", "viscous", "stiction"])
def test_arm_model_bondgraph_backend_matches_pinocchio(thesis, rng, friction):
    bg, ref = ArmModel(thesis, "bondgraph", friction), ArmModel(thesis, "pinocchio", friction)
    for q, v, a, u in zip(*random_states(rng, 10)):
        np.testing.assert_allclose(bg.inverse_voltage(q, v, a), ref.inverse_voltage(q, v, a), atol=1e-9)
        np.testing.assert_allclose(bg.forward_from_voltage(q, v, u), ref.forward_from_voltage(q, v, u),
                                   atol=1e-9)


def test_rotor_inertia_is_refused_by_the_bond_graph(thesis):
    with pytest.raises(ValueError, match="rotor_inertia"):
        BondGraphArm(thesis.replace(rotor_inertia=True))


def test_dynamics_cli_with_bondgraph_backend(tmp_path):
    csv = tmp_path / "s.csv"
    csv.write_text("q1,q2,v1,v2,a1,a2\n0.1,0.2,0.3,-0.4,2.0,-3.0\n1.0,-2.0,3.0,1.0,-20,5\n")
    outs = [subprocess.run([sys.executable, "-m", "dd2lm_control.cli.main", "dynamics", "inverse",
                            str(csv), "--backend", b], capture_output=True, text=True, check=True).stdout
            for b in ("pinocchio", "bondgraph")]
    rows = [np.array([[float(c) for c in line.split(",")] for line in o.split()[1:]]) for o in outs]
    np.testing.assert_allclose(rows[1], rows[0], atol=1e-9)


def test_linearised_at_rest_matches_otwolm_and_section_5_3_2(thesis):
    P = thesis.replace(b1=0, b2=0)
    form = dd2lm_forms()["forward"]
    p = form.lambdify().params(bind_parameters(load_model(), P))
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
    out = subprocess.run([sys.executable, "-m", "dd2lm_control.cli.main", "linearize",
                          "--at", "q1=0,q2=0,v1=0,v2=0", "--set", "b1=0", "--set", "b2=0", "--json"],
                         capture_output=True, text=True, check=True).stdout
    data = json.loads(out)
    assert set(data) == {"A", "B", "C", "D", "E", "eigenvalues"}
    assert np.array(data["A"]).shape == (4, 4) and np.array(data["C"]).shape == (6, 4)
    np.testing.assert_allclose(sorted(e[0] for e in data["eigenvalues"]), [-0.2067, -0.0239, 0, 0], atol=5e-5)
    bad = subprocess.run([sys.executable, "-m", "dd2lm_control.cli.main", "linearize", "--at", "q1=0"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "missing q2, v1, v2" in bad.stderr


def test_thesis_observer_gain_places_the_error_poles_near_minus_10(thesis):
    ob = observer_model(thesis.replace(b1=0, b2=0), outputs=("dth1", "th1", "th2"))
    assert ob.state_names == ("h1", "h2", "th1", "th2")
    lin = ob.linearize(np.zeros(4), np.zeros(2))
    poles = np.linalg.eigvals(np.linalg.solve(lin["E"], lin["A"] - T_OBFB @ lin["C"]))
    np.testing.assert_allclose(poles, -10, atol=0.05)


def test_observer_form_api(thesis, rng):
    ob = observer_model(thesis)
    assert ob.output_names == ("dth1", "dth2", "wa1", "wa2", "th1", "th2")
    arm = ArmModel(thesis, "pinocchio", "viscous")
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
