"""Generated Python code: equals the sympy expressions, runs without sympy, validates input."""
import subprocess
import sys
import textwrap
import types

import numpy as np
import pytest
import sympy as sp
from arm_closed_form import thesis_inverse
from codegen_models import arm_values, oscillator_forward, two_link_inverse
from lambdified import lambdify

from dd2lm_sim.bondgraph.codegen_python import generate_module
from dd2lm_sim.bondgraph.exprset import ExpressionSet, ExpressionSetError, Function


def load(source: str) -> types.ModuleType:
    module = types.ModuleType("generated_under_test")
    exec(compile(source, "<generated>", "exec"), module.__dict__)
    return module


def random_point(exprs, rng):
    vectors = {name: rng.uniform(-2, 2, len(syms)) for name, syms in exprs.vectors.items()}
    params = {s.name: rng.uniform(0.2, 3.0) for s in exprs.parameters}
    return vectors, params


@pytest.mark.parametrize("make", [oscillator_forward, two_link_inverse])
def test_generated_code_equals_lambdify(make, rng):
    exprs = make()
    bound = load(generate_module(exprs)).bind
    reference = {fn.name: sp.lambdify(exprs.symbols, fn.matrix.tolist(), "math") for fn in exprs.functions}
    for _ in range(50):
        vectors, params = random_point(exprs, rng)
        values = [*(x for name in exprs.vectors for x in vectors[name]),
                  *(params[s.name] for s in exprs.parameters)]
        functions = bound(params)
        for fn in exprs.functions:
            got = np.array(getattr(functions, fn.name)(*(tuple(vectors[a]) for a in fn.args)))
            want = np.array(reference[fn.name](*values), dtype=float).reshape(fn.shape)
            assert got.shape == fn.shape
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(want).max()))


def test_two_link_inverse_equals_thesis_eq_6_34(params, rng):
    tau = load(generate_module(two_link_inverse())).bind(arm_values(params)).tau
    for _ in range(100):
        q, v, a = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2), rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(tau(q, v, a), thesis_inverse(params, q, v, a), rtol=1e-9, atol=1e-9)


def test_inputs_may_be_tuples_lists_or_arrays(rng):
    bound = load(generate_module(oscillator_forward())).bind({"m": 2.0, "k": 3.0, "c": 0.5})
    x, u = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 1)
    want = bound.f(tuple(x), tuple(u))
    assert bound.f(x, u) == want
    assert bound.f(list(x), list(u)) == want
    assert all(type(value) is float for value in bound.f(x, u))
    assert isinstance(bound.energy(x), float)


def test_parameters_bind_by_name_or_order_and_are_not_globals():
    module = load(generate_module(oscillator_forward()))
    assert module.PARAMETERS == ("m", "k", "c")
    a, b = module.bind({"m": 1.0, "k": 2.0, "c": 0.0, "unused": 9.0}), module.bind((1.0, 4.0, 0.0))
    assert a.energy((0.0, 1.0)) == pytest.approx(1.0) and b.energy((0.0, 1.0)) == pytest.approx(2.0)
    assert a.energy((0.0, 1.0)) == pytest.approx(1.0)  # binding b changed nothing in a


@pytest.mark.parametrize("params, message", [
    ({"m": 1.0, "k": 2.0}, "missing parameter(s) c"),
    ((1.0, 2.0), "2 parameter values given, needs 3"),
    ({"m": 1.0, "k": float("nan"), "c": 0.0}, "parameter k = nan is not finite"),
    ({"m": "heavy", "k": 1.0, "c": 0.0}, "parameter m = 'heavy' is not a number"),
])
def test_bad_parameters_are_named(params, message):
    module = load(generate_module(oscillator_forward()))
    with pytest.raises(ValueError) as err:
        module.bind(params)
    assert message in str(err.value) and "damped oscillator forward" in str(err.value)


def test_parameter_only_terms_are_evaluated_at_bind_time():
    l1, l2, q = sp.symbols("l1 l2 q")
    exprs = ExpressionSet("hoist", {"x": (q,)}, (l1, l2),
                          (Function("y", ("x",), 3 * l1 * l2 ** 2 * sp.cos(q) + l1 / l2),))
    source = generate_module(exprs)
    hot = source[source.index("def y("):source.index("return Bound")]
    assert "l1" not in hot and "l2" not in hot and "cos(q)" in hot
    assert load(source).bind((2.0, 0.5)).y((0.0,)) == pytest.approx(3 * 2 * 0.25 + 4)


def test_awkward_symbol_names_become_safe_locals():
    lam, sin_, dotted, x_vec = sp.Symbol("lambda"), sp.Symbol("sin"), sp.Symbol("a.b"), sp.Symbol("x")
    exprs = ExpressionSet("names", {"x": (lam, sin_, x_vec)}, (dotted,),
                          (Function("y", ("x",), sp.Matrix([lam * sp.sin(sin_) + dotted * x_vec])),))
    got = load(generate_module(exprs)).bind({"a.b": 2.0}).y((3.0, 0.5, 7.0))
    assert got == pytest.approx((3.0 * np.sin(0.5) + 14.0,))


def test_generated_module_runs_without_sympy_or_numpy(tmp_path):
    path = tmp_path / "oscillator.py"
    path.write_text(generate_module(oscillator_forward()))
    script = textwrap.dedent(f"""
        import sys
        sys.modules["sympy"] = None
        sys.modules["numpy"] = None
        import importlib.util
        spec = importlib.util.spec_from_file_location("oscillator", {str(path)!r})
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        print(module.bind((2.0, 3.0, 0.5)).f((1.0, 2.0), (0.25,)))
        """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    assert eval(out) == pytest.approx((0.25 - 6.0 - 0.25, 0.5))


@pytest.mark.parametrize("build, message", [
    (lambda q, l: ExpressionSet("f", {"x": (q,)}, (), (Function("y", ("x",), q * l),)),
     "'y'(x) uses l, which is neither in its input vectors nor a parameter"),
    (lambda q, l: ExpressionSet("f", {"x": (q,)}, (q,), ()), "symbol q appears in vector 'x' and in the parameters"),
    (lambda q, l: ExpressionSet("f", {"x": (q,)}, (), (Function("y", ("u",), q),)), "unknown vector 'u'"),
    (lambda q, l: ExpressionSet("f", {"class": (q,)}, (), ()), "vector name 'class'"),
])
def test_inconsistent_expression_sets_are_rejected(build, message):
    with pytest.raises(ExpressionSetError) as err:
        build(*sp.symbols("q l"))
    assert message in str(err.value)


def test_trig_reduction_is_exact_and_finds_hidden_identities(rng):
    from dd2lm_sim.bondgraph.trig_reduce import reduce_trig

    a, b, c, m = sp.symbols("a b c m")
    hidden = m * (sp.sin(a) * sp.sin(a + b) + sp.cos(a) * sp.cos(a + b)) + sp.sin(c) ** 3 + sp.sin(c) * sp.cos(c) ** 2
    assert reduce_trig(hidden) == m * sp.cos(b) + sp.sin(c)
    messy = sp.sin(a + 2 * b) * sp.cos(a - b) ** 2 + m * sp.cos(a + b + c) * sp.sin(b)
    reduced = reduce_trig(messy)
    f, g = sp.lambdify((a, b, c, m), messy), sp.lambdify((a, b, c, m), reduced)
    for point in rng.uniform(-3, 3, (20, 4)):
        assert g(*point) == pytest.approx(f(*point), rel=1e-12, abs=1e-12)
    four = sp.sin(a + b + c + m) * sp.sin(a) + sp.cos(a + b + c + m) * sp.cos(a)
    assert reduce_trig(four) == four  # more than MAX_ANGLES angles: left as derived


def test_generated_three_link_inverse_equals_the_core_form(rng):
    from dd2lm_sim.bondgraph import model_from_dict
    from dd2lm_sim.bondgraph.codegen_forms import expression_set
    from dd2lm_sim.bondgraph.forms import inverse_form
    from dd2lm_sim.bondgraph.nlink import G_STANDARD, planar_arm

    model = model_from_dict(planar_arm([0.3, 0.25, 0.2], [0.5, 0.4, 0.3], gravity=G_STANDARD), "3-link")
    form = inverse_form(model)
    values = {s.name: rng.uniform(0.2, 2.0) for s in form.parameters}
    compiled, bound = lambdify(form), load(generate_module(expression_set(form))).bind(values)
    p = compiled.params(values)
    for _ in range(20):
        x, u = rng.uniform(-3, 3, len(form.states)), rng.uniform(-10, 10, len(form.inputs))
        want = compiled.y(x, u, p)
        np.testing.assert_allclose(bound.y(x, u), want, rtol=1e-11, atol=1e-11 * np.abs(want).max())


def _random_expression(draw, st, symbols, depth):
    """A random expression over ``symbols`` that is finite everywhere (denominators kept positive)."""
    if depth == 0:
        return draw(st.sampled_from(symbols + [sp.Integer(2), sp.Rational(-3, 7), sp.pi]))
    a = _random_expression(draw, st, symbols, depth - 1)
    b = _random_expression(draw, st, symbols, depth - 1)
    kind = draw(st.sampled_from(["add", "mul", "pow", "div", "sqrt", "sin", "cos", "exp", "abs"]))
    return {
        "add": lambda: a + b, "mul": lambda: a * b,
        "pow": lambda: a ** draw(st.integers(-3, 4)) if a.is_positive else (1 + a ** 2) ** draw(st.integers(-3, 4)),
        "div": lambda: a / (1 + b ** 2), "sqrt": lambda: sp.sqrt(1 + a ** 2) - 1 / sp.sqrt(2 + b ** 2),
        "sin": lambda: sp.sin(a), "cos": lambda: sp.cos(a + b), "exp": lambda: sp.exp(sp.sin(a)) * b,
        "abs": lambda: sp.Abs(a) - b,
    }[kind]()


def test_printer_matches_high_precision_evaluation_of_random_expressions():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    x, y, k = sp.symbols("x y k")

    @settings(max_examples=25, deadline=None, derandomize=True)
    @given(st.data(), st.floats(-2, 2), st.floats(-2, 2), st.floats(0.1, 3))
    def check(data, xv, yv, kv):
        exprs = [_random_expression(data.draw, st, [x, y, k], 3) for _ in range(2)]
        es = ExpressionSet("random", {"v": (x, y)}, (k,), (Function("f", ("v",), sp.Matrix(exprs)),))
        got = load(generate_module(es)).bind((kv,)).f((xv, yv))
        want = [complex(e.subs({x: xv, y: yv, k: kv}).evalf(30)) for e in exprs]
        for g, w in zip(got, want):
            assert w.imag == 0
            assert g == pytest.approx(w.real, rel=1e-11, abs=1e-11)

    check()


_X, _Y, _K = sp.symbols("x y k")


@pytest.mark.parametrize("expr", [
    sp.sign(_X) * _K, sp.Heaviside(_X), sp.Piecewise((_K * _X, _X > 0), (_Y, True)),
    sp.Piecewise((_X, _K > 1), (_Y, True)), sp.Min(_X, _Y), sp.Max(_X, _Y, _K), sp.atan2(_Y, _X),
    sp.tanh(_X) * _K, sp.log(1 + _X ** 2), sp.tan(_X), sp.Abs(_X) * _K,
], ids=str)
def test_model_file_functions_are_generated(expr):
    """Every function a model file may use (model.FUNCTIONS), e.g. the stiction law's sign, at and off 0."""
    exprs = ExpressionSet("f", {"v": (_X, _Y)}, (_K,), (Function("f", ("v",), expr),))
    bound = load(generate_module(exprs)).bind((2.0,))
    for point in [(0.5, -0.3), (-0.5, 0.3), (0.0, 1.0)]:
        assert bound.f(point) == pytest.approx(float(expr.subs({_X: point[0], _Y: point[1], _K: 2.0})), abs=1e-14)
