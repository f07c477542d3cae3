"""Causal-order code (forms.MODES 'causal'): same values as the expanded code and Pinocchio,
operation counts that grow about linearly (inverse) and quadratically (forward), its own cache key."""
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
import yaml
from pinocchio_chain import pinocchio_arm
from test_bondgraph_nlink import arm_case

from dd2lm_sim.bondgraph import model_from_dict
from dd2lm_sim.bondgraph.causal import Program, expand
from dd2lm_sim.bondgraph.codegen_forms import expression_set
from dd2lm_sim.bondgraph.codegen_python import operation_counts
from dd2lm_sim.bondgraph.forms import forward_form, inverse_form
from dd2lm_sim.bondgraph.model import ModelError
from dd2lm_sim.bondgraph.nlink import planar_arm
from dd2lm_sim.bondgraph.numeric import (
    JointMap,
    code_mode,
    generated_form_module,
    load_form,
)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("generated")


def arm_file(directory: Path, n: int, rng, gravity=True, motors=False) -> tuple[Path, tuple]:
    case = arm_case(n, rng, gravity)
    lengths, masses, tips, g = case
    extra = {"motors": {"k2": rng.uniform(0.05, 0.3, n).tolist(), "ra": rng.uniform(1, 5, n).tolist(),
                        "b": rng.uniform(0.0, 0.05, n).tolist()}} if motors else {}
    data = planar_arm(lengths.tolist(), masses.tolist(), tip_masses=tips.tolist(), gravity=g, **extra)
    path = directory / f"arm{n}{'m' if motors else ''}{'g' if gravity else ''}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path, case


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_causal_code_is_aba_and_rnea(n, rng, cache):
    path, (lengths, masses, tips, g) = arm_file(cache, n, rng)
    fwd = load_form("torque", {}, path, directory=cache, mode="causal")
    inv = load_form("rigid_inverse", {}, path, directory=cache, mode="causal")
    joints, inverse_joints = JointMap(fwd), JointMap(inv)
    assert fwd.input_names == tuple(f"tau{i}" for i in range(1, n + 1))
    pm, pd = pinocchio_arm(lengths, masses, tips, g)
    for _ in range(5):
        q, v = rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n)
        tau, a = rng.uniform(-5, 5, n), rng.uniform(-20, 20, n)
        x, X = joints.state(q, v), inverse_joints.state(q, v)
        np.testing.assert_allclose(fwd.joint_acceleration(x, tau), pin.aba(pm, pd, q, v, tau),
                                   rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(inv.y(X, a), pin.rnea(pm, pd, q, v, a), rtol=1e-9, atol=1e-9)
        M = pin.crba(pm, pd, q)
        mb = inv.fns.mass_bias(X)
        np.testing.assert_allclose(mb[:n * (n + 1) // 2], M[np.triu_indices(n)], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(mb[n * (n + 1) // 2:], pin.rnea(pm, pd, q, v, np.zeros(n)),
                                   rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("form", ["forward", "observer", "inverse", "torque", "rigid_inverse"])
def test_causal_code_equals_the_expanded_code(form, rng, cache):
    """A 2-link arm with motors and gravity (the DD2lm's layout): every generated function
    agrees to 1e-9 (the 2…6-link torque models are checked against Pinocchio above)."""
    path, _ = arm_file(cache, 2, np.random.default_rng(3), motors=True)
    causal = load_form(form, {}, path, directory=cache, mode="causal").fns
    expanded = load_form(form, {}, path, directory=cache, mode="expanded").fns
    assert causal._fields == expanded._fields
    module = generated_form_module(form, path, cache, "expanded")
    sizes = {v: len(s) for v, s in module.VECTORS.items()}
    for _ in range(5):
        for name, args in module.FUNCTIONS.items():
            values = [rng.uniform(-2, 2, sizes[a]).tolist() for a in args]
            np.testing.assert_allclose(np.array(getattr(causal, name)(*values), float),
                                       np.array(getattr(expanded, name)(*values), float),
                                       rtol=1e-9, atol=1e-9, err_msg=f"{form}.{name}")


def _ops(n, rng):
    model = model_from_dict(planar_arm([0.3] * n, [0.5] * n, gravity=9.81))
    forward = operation_counts(expression_set(forward_form(model, "causal"), model.parameters))
    inverse = operation_counts(expression_set(inverse_form(model, mode="causal"), model.parameters))
    return forward["xdot"], inverse["y"]


def test_operation_counts_grow_sub_cubically(rng):
    """Doubling the links: expanded code grows about 8× (n³); the causal inverse about 2×,
    the causal forward (E column by column, then elimination) about 4×."""
    (f3, i3), (f6, i6) = _ops(3, rng), _ops(6, rng)
    assert math.log2(i6 / i3) < 1.5, (i3, i6)
    assert math.log2(f6 / f3) < 2.5, (f3, f6)


def test_cache_keys_distinguish_the_modes(rng, cache):
    path, _ = arm_file(cache, 2, rng)
    expanded = generated_form_module("rigid_inverse", path, cache, "expanded")
    causal = generated_form_module("rigid_inverse", path, cache, "causal")
    assert expanded.CACHE_KEY != causal.CACHE_KEY
    assert expanded.__file__ != causal.__file__
    assert generated_form_module("rigid_inverse", path, cache).CACHE_KEY == expanded.CACHE_KEY
    big, _ = arm_file(cache, 4, rng)
    assert code_mode(path.read_bytes()) == "expanded" and code_mode(big.read_bytes()) == "causal"


def test_unknown_mode_is_refused(cache):
    with pytest.raises(ValueError, match="code mode 'fast' is unknown"):
        load_form("inverse", directory=cache, mode="fast")
    with pytest.raises(ModelError, match="code mode 'fast' is unknown"):
        forward_form(model_from_dict(planar_arm([0.3], [1.0])), "fast")


def test_program_tangent_and_solve():
    x, y = sp.symbols("x y")
    p = Program()
    s = p.assign(sp.sin(x) * y)
    t = p.assign(s ** 2 + x)
    (dt,) = p.tangent({x: 1}, [t])
    value = {x: 0.3, y: -1.7}
    want = sp.diff((sp.sin(x) * y) ** 2 + x, x).subs(value)

    def evaluate(e):
        return float(expand(p.steps, [e])[0].subs(value))
    assert evaluate(dt) == pytest.approx(float(want), rel=1e-12)
    A = sp.Matrix([[4, 1, 0], [1, 3, 1], [0, 1, 2]]) * (1 + x ** 2)
    b = sp.Matrix([1, y, 2])
    got = [evaluate(e) for e in p.solve(A, b)]
    np.testing.assert_allclose(got, np.linalg.solve(np.array(A.subs(value), float),
                                                    np.array(b.subs(value), float)).ravel(), rtol=1e-12)
