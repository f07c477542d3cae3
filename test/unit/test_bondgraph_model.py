"""Bond-graph model files, SCAP causality and equations on textbook cases."""
import numpy as np
import pytest
import sympy as sp
from lambdified import lambdify

from dd2lm_sim.bondgraph import ModelError, assign_causality, derive, load_model, model_from_dict


def rlc():
    return {"parameters": {"L": 0.5, "c": 0.01, "r": 2.0},
            "elements": {"V": {"type": "Se"}, "j": {"type": 1}, "Lq": {"type": "I", "inertia": "L"},
                         "Cq": {"type": "C", "compliance": "c"}, "R": {"type": "R", "resistance": "r"}},
            "bonds": [["V", "j"], ["j", "Lq"], ["j", "Cq"], ["j", "R"]],
            "outputs": {"i": "j"}}


def motor(source):
    return {"parameters": {"La": 1e-3, "ra": 3.0, "k2": 0.2, "Jm": 0.01, "b": 0.05},
            "elements": {"u": {"type": source}, "i": {"type": "1"},
                         "Ra": {"type": "R", "resistance": "ra"},
                         "pa": {"type": "I", "inertia": "La"},
                         "gy": {"type": "GY", "modulus": "k2"}, "w": {"type": "1"},
                         "pj": {"type": "I", "inertia": "Jm"}, "B": {"type": "R", "resistance": "b"}},
            "bonds": [["u", "i"], ["i", "Ra"], ["i", "pa"], ["i", "gy"], ["gy", "w"],
                      ["w", "pj"], ["w", "B"]]}


def test_rlc_has_two_states_and_the_circuit_equations():
    model = model_from_dict(rlc())
    cz = assign_causality(model)
    assert cz.integral == ("Lq", "Cq") and cz.derivative == () and cz.arbitrary == ()
    dae = derive(model)
    p, q, V, L, c, r = sp.symbols("Lq Cq V L c r")
    assert sp.simplify(dae.dae[0] - (V - r * p / L - q / c)) == 0   # L di/dt = V - ri - q/C
    assert sp.simplify(dae.dae[1] - p / L) == 0                       # dq/dt = i
    assert sp.simplify(dae.y[0] - p / L) == 0


def test_voltage_driven_motor_keeps_both_inertias_integral():
    cz = assign_causality(model_from_dict(motor("Se")))
    assert cz.integral == ("pa", "pj") and cz.derivative == ()
    dae = derive(model_from_dict(motor("Se")))
    pa, pj, La, Jm, u, ra, k2, b = sp.symbols("pa pj La Jm u ra k2 b")
    # momenta pa = La·i, pj = Jm·w: La di/dt = u - ra i - k2 w ; Jm dw/dt = k2 i - b w
    assert sp.simplify(dae.dae[0] - (u - ra * pa / La - k2 * pj / Jm)) == 0
    assert sp.simplify(dae.dae[1] - (k2 * pa / La - b * pj / Jm)) == 0


def test_current_driven_motor_puts_the_inductance_in_derivative_causality():
    model = model_from_dict(motor("Sf"))
    cz = assign_causality(model)
    assert cz.integral == ("pj",) and cz.derivative == ("pa",)
    E, rhs, F, G = derive(model).constrained()
    pj, Jm, u, k2, b = sp.symbols("pj Jm u k2 b")
    assert E == sp.eye(1)   # the inductance does not couple back into the mechanics
    assert sp.simplify(rhs[0] - (k2 * u - b * pj / Jm)) == 0


def test_two_rigidly_joined_masses_force_one_into_derivative_causality():
    model = model_from_dict({
        "parameters": {"m1": 2.0, "m2": 3.0},
        "elements": {"F": {"type": "Se"}, "v": {"type": "1"},
                     "p1": {"type": "I", "inertia": "m1"}, "p2": {"type": "I", "inertia": "m2"}},
        "bonds": [["F", "v"], ["v", "p1"], ["v", "p2"]]})
    cz = assign_causality(model)
    assert cz.integral == ("p1",) and cz.derivative == ("p2",)
    E, rhs, _, _ = derive(model).constrained()
    m1, m2, F = sp.symbols("m1 m2 F")
    # E·ṗ1 = F with E = 1 + m2/m1: the acceleration is F/(m1 + m2)
    assert sp.simplify(E[0, 0] - (1 + m2 / m1)) == 0 and rhs[0] == F


def test_resistor_ladder_reports_and_solves_the_algebraic_loop():
    model = model_from_dict({
        "parameters": {"r1": 1.0, "r2": 2.0, "r3": 3.0, "L": 0.1},
        "elements": {"V": {"type": "Se"}, "a": {"type": "1"}, "R1": {"type": "R", "resistance": "r1"},
                     "b": {"type": "0"}, "R2": {"type": "R", "resistance": "r2"},
                     "c": {"type": "1"}, "R3": {"type": "R", "resistance": "r3"},
                     "Lp": {"type": "I", "inertia": "L"}},
        "bonds": [["V", "a"], ["a", "R1"], ["a", "b"], ["b", "R2"], ["b", "c"], ["c", "R3"],
                  ["c", "Lp"]]})
    cz = assign_causality(model)
    assert cz.arbitrary == ("R1",)
    dae = derive(model)
    assert dae.loops
    V, r1, r2, r3, L, p = sp.symbols("V r1 r2 r3 L Lp")
    i = p / L
    vb = (V / r1 - i) / (1 / r1 + 1 / r2)
    assert sp.simplify(dae.dae[0] - (vb - r3 * i)) == 0


def test_nonlinear_law_is_inverted_when_causality_needs_it():
    data = rlc()
    data["elements"]["R"] = {"type": "R", "law": "f = e/r + e**3"}   # flow in: needs e(f)
    with pytest.raises(ModelError, match="element 'R': cannot invert"):
        derive(model_from_dict(data))
    data["elements"]["R"] = {"type": "R", "law": "f = exp(e/r)"}
    dae = derive(model_from_dict(data))
    assert dae.dae[0].has(sp.log)


def test_pinned_causality_is_respected():
    data = motor("Se")
    data["bonds"][5] = {"from": "w", "to": "pj", "effort_from": "pj"}  # derivative causality
    cz = assign_causality(model_from_dict(data))
    assert cz.derivative == ("pj",) and cz.integral == ("pa",)


@pytest.mark.parametrize("change, message", [
    (lambda d: d["elements"].update(X={"type": "Q"}), "element 'X': unknown element type 'Q'"),
    (lambda d: d["bonds"].append(["j", "nowhere"]), r"bond 4 \(j -> nowhere\) is dangling"),
    (lambda d: (d["elements"].update(k={"type": "0"}, Z={"type": "R", "resistance": "r"}),
                d["bonds"].append(["k", "Z"])), "junction 'k' has 1 bond"),
    (lambda d: d["elements"]["R"].update(resistance="r*rho"), "element 'R' resistance: undefined parameter 'rho'"),
    (lambda d: (d["elements"].update(V2={"type": "Sf"}, V3={"type": "Sf"}),
                d["bonds"].extend([["V2", "j"], ["V3", "j"]])),
     "conflicting causality at 1-junction 'j'"),
    (lambda d: d["bonds"].__setitem__(0, {"from": "V", "to": "j", "effort_from": "j"}),
     r"conflicting causality on bond 0 \(V -> j\)"),
    (lambda d: d["elements"]["Cq"].update(inertia="c"), "element 'Cq': key 'inertia' is not allowed for C"),
    (lambda d: d["outputs"].update(x="vtr9"), "output 'x': undefined parameter 'vtr9'"),
])
def test_malformed_files_name_the_culprit(change, message):
    data = rlc()
    change(data)
    with pytest.raises(ModelError, match=message):
        assign_causality(model_from_dict(data, "bad.yaml"))


def test_unreadable_and_invalid_files(tmp_path):
    with pytest.raises(ModelError, match="cannot read model file"):
        load_model(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("elements: [\n")
    with pytest.raises(ModelError, match="invalid YAML"):
        load_model(bad)


def test_shipped_dd2lm_causality_report():
    model = load_model()
    cz = assign_causality(model)
    assert cz.integral == ("h1", "h2", "th1", "th2")
    assert cz.derivative == ("mx1", "my1", "mmx", "mmy", "mx2", "my2")
    assert cz.arbitrary == ()
    report = cz.report(model)
    assert "4 states (h1, h2, th1, th2)" in report and "algebraic loops: none" in report


def test_stiction_law_as_a_constitutive_relation():
    """Eq 2.16 style: R:b with a Coulomb term; fine in resistance causality (flow in)."""
    data = rlc()
    data["parameters"]["ks"] = 0.1
    data["elements"]["R"] = {"type": "R", "law": "e = r*f + ks*sign(f)"}
    dae = derive(model_from_dict(data))
    p, L, r, ks = sp.symbols("Lq L r ks")
    assert sp.simplify(dae.dae[0] - (sp.Symbol("V") - r * p / L - ks * sp.sign(p / L)
                                     - sp.Symbol("Cq") / sp.Symbol("c"))) == 0


def test_source_sensor_imposes_one_variable_and_measures_the_other():
    """SS (figure 5.3): a velocity sensor imposing zero force, and a driven SS."""
    base = {"parameters": {"m": 2.0, "b": 0.5},
            "elements": {"F": {"type": "Se"}, "v": {"type": "1"}, "p": {"type": "I", "inertia": "m"},
                         "B": {"type": "R", "resistance": "b"},
                         "speed": {"type": "SS", "imposes": "effort", "value": 0}},
            "bonds": [["F", "v"], ["v", "p"], ["v", "B"], ["v", "speed"]]}
    dae = derive(model_from_dict(base))
    p, m, b, F = sp.symbols("p m b F")
    assert dae.outputs == ("speed",) and sp.simplify(dae.y[0] - p / m) == 0
    assert sp.simplify(dae.dae[0] - (F - b * p / m)) == 0
    # an SS left to causality on the same junction imposes effort: an extra input
    base["elements"]["speed"] = {"type": "SS", "input": "Fx", "output": "vx"}
    dae = derive(model_from_dict(base))
    assert [s.name for s in dae.inputs] == ["F", "Fx"] and dae.outputs == ("vx",)
    assert sp.simplify(dae.dae[0] - (F - b * p / m - sp.Symbol("Fx"))) == 0


def test_linearising_a_coulomb_law_keeps_the_smooth_slope():
    from dd2lm_sim.bondgraph.forms import forward_form
    from dd2lm_sim.bondgraph.linearise import linearise
    data = rlc()
    data["parameters"]["ks"] = 0.1
    data["elements"]["R"] = {"type": "R", "law": "e = r*f + ks*sign(f)"}
    form = forward_form(model_from_dict(data))
    lin = linearise(form, [0.3, 0.0], [0.0], lambdify(form).params(
        {"L": 0.5, "c": 0.01, "r": 2.0, "ks": 0.1}))
    np.testing.assert_allclose(lin["A"], [[-2.0 / 0.5, -1 / 0.01], [1 / 0.5, 0]])


@pytest.mark.parametrize("circuit, inserted", [
    # series RLC: I on a 1 junction (case 2), C on a 1 junction (case 4: a 0 junction is inserted)
    (rlc, {"obs_Cq"}),
    # parallel RLC from a current source: C on a 0 junction (case 1), I on a 0 junction (case 3)
    (lambda: {"parameters": {"L": 0.5, "c": 0.01, "r": 2.0},
              "elements": {"J": {"type": "Sf"}, "n": {"type": "0"},
                           "Cq": {"type": "C", "compliance": "c"}, "Lq": {"type": "I", "inertia": "L"},
                           "R": {"type": "R", "resistance": "r"}},
              "bonds": [["J", "n"], ["n", "Cq"], ["n", "Lq"], ["n", "R"]]}, {"obs_Lq"}),
])
def test_observer_inputs_enter_each_state_equation_once(circuit, inserted):
    """Karnopp (§5.2.1, figures 5.1-5.2): E·ẋ = f(x, u) + l in all four junction cases."""
    from dd2lm_sim.bondgraph.forms import forward_form, observer_form
    from dd2lm_sim.bondgraph.transform import add_observer_inputs
    model = model_from_dict(circuit())
    obs_model, names = add_observer_inputs(model)
    assert {n for n in obs_model.elements if n.startswith("obs_")} == inserted
    fwd, obs = forward_form(model), observer_form(model)
    assert obs.states == fwd.states and obs.E == fwd.E
    ls = [sp.Symbol(n) for n in names]
    assert [str(s) for s in obs.observer_inputs] == names == [f"l_{s}" for s in fwd.states]
    assert sp.simplify(obs.rhs - fwd.rhs - sp.Matrix(ls)) == sp.zeros(len(ls), 1)


@pytest.mark.parametrize("change, message", [
    (lambda d: d["elements"]["R"].update(resistance="__import__('os').getcwd()"),
     "element 'R' resistance: .* is not an arithmetic expression"),
    (lambda d: d["elements"]["V"].update(input="r"), "element 'V': input name 'r' is already a parameter"),
    (lambda d: d["elements"]["V"].update(input="Lq"), "element 'V': input name 'Lq' is already a state"),
])
def test_expressions_and_input_names_are_checked(change, message):
    data = rlc()
    change(data)
    with pytest.raises(ModelError, match=message):
        model_from_dict(data)


def test_modulated_gyrator_and_constant_moduli():
    """MGY modulus may use a state (here the angle); a plain GY/TF may not."""
    data = motor("Se")
    data["elements"]["th"] = {"type": "C", "compliance": 1}
    data["bonds"].append(["w", "th", "active"])
    data["elements"]["gy"] = {"type": "MGY", "modulus": "k2*(1 + cos(th)/10)"}
    dae = derive(model_from_dict(data))
    pa, pj, La, Jm, k2, b, th = sp.symbols("pa pj La Jm k2 b th")
    k = k2 * (1 + sp.cos(th) / 10)
    assert sp.simplify(dae.dae[1] - (k * pa / La - b * pj / Jm)) == 0
    data["elements"]["gy"]["type"] = "GY"
    with pytest.raises(ModelError, match="element 'gy': a GY modulus must be constant but uses "
                                         "state 'th'; use MGY"):
        model_from_dict(data)


def test_numeric_form_of_a_model_without_joints(tmp_path):
    """Generated module of an arbitrary file: the RLC circuit, against its lambdified form."""
    import yaml

    from dd2lm_sim.bondgraph.forms import forward_form
    from dd2lm_sim.bondgraph.numeric import load_form
    path = tmp_path / "rlc.yaml"
    path.write_text(yaml.safe_dump(rlc(), sort_keys=False))
    num = load_form("forward", None, path, directory=tmp_path / "cache")
    ref = lambdify(forward_form(load_model(path)))
    p = ref.params({"L": 0.5, "c": 0.01, "r": 2.0})
    x, u = np.array([0.2, -0.01]), np.array([3.0])
    np.testing.assert_allclose(num.xdot(x, u), ref.xdot(x, u, p), rtol=1e-12)
    np.testing.assert_allclose(num.y(x, u), [0.2 / 0.5], rtol=1e-12)
    assert num.angle_index == () and num.output_names == ("i",)
