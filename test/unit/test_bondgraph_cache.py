"""Generated-module cache and the generated DD2lm forms (numeric.load_form) against independent models."""
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import sympy as sp
from arm_closed_form import thesis_inverse
from codegen_models import oscillator_forward
from lambdified import lambdify

from dd2lm_sim.bondgraph import cache
from dd2lm_sim.bondgraph.codegen_python import generate_module
from dd2lm_sim.bondgraph.numeric import generated_form_module, load_form


class CountingBuilder:
    def __init__(self):
        self.calls = 0

    def __call__(self, key):
        self.calls += 1
        return generate_module(oscillator_forward(), key)


def test_cache_dir_follows_environment(monkeypatch, tmp_path):
    monkeypatch.delenv(cache.ENV_VAR, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_dir() == tmp_path / "xdg" / "dd2lm"
    monkeypatch.setenv(cache.ENV_VAR, str(tmp_path / "mine"))
    assert cache.cache_dir() == tmp_path / "mine"


def test_key_depends_on_model_form_and_variant():
    keys = {cache.cache_key(b"model A", "forward"), cache.cache_key(b"model B", "forward"),
            cache.cache_key(b"model A", "inverse"), cache.cache_key(b"model A", "forward", "n=3")}
    assert len(keys) == 4
    assert cache.cache_key("model A", "forward") == cache.cache_key(b"model A", "forward")


def test_hit_does_not_regenerate(tmp_path):
    build = CountingBuilder()
    first = cache.cached_module(b"osc", "forward", build, directory=tmp_path)
    second = cache.cached_module(b"osc", "forward", build, directory=tmp_path)
    assert build.calls == 1
    assert first.bind((1.0, 2.0, 0.0)).energy((0.0, 1.0)) == second.bind((1.0, 2.0, 0.0)).energy((0.0, 1.0)) == 1.0
    assert list(tmp_path.glob("*.py")) == [cache.entry_path(first.CACHE_KEY, "forward", tmp_path)]


@pytest.mark.parametrize("damage", [
    lambda text: text[: len(text) // 2],                       # truncated
    lambda text: "this is not python\n" + text,                # corrupt
    lambda text: text.replace("CACHE_KEY = '", "CACHE_KEY = 'stale"),  # another key
    lambda text: "",
])
def test_damaged_entry_is_regenerated(tmp_path, damage):
    build = CountingBuilder()
    module = cache.cached_module(b"osc", "forward", build, directory=tmp_path)
    path = cache.entry_path(module.CACHE_KEY, "forward", tmp_path)
    path.write_text(damage(path.read_text()))
    again = cache.cached_module(b"osc", "forward", build, directory=tmp_path)
    assert build.calls == 2
    assert again.bind((1.0, 2.0, 0.0)).energy((0.0, 1.0)) == 1.0
    assert cache._load(path, module.CACHE_KEY) is not None


def test_unwritable_cache_still_loads_with_a_warning(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.warns(UserWarning, match="cannot write the generated-code cache"):
        module = cache.cached_module(b"osc", "forward", CountingBuilder(), directory=blocker / "cache")
    assert module.bind((1.0, 2.0, 0.0)).energy((0.0, 1.0)) == 1.0


# --- the DD2lm forms from the shipped bond graph ------------------------------------------

@pytest.fixture(scope="module")
def dd2lm_cache(tmp_path_factory):
    directory = tmp_path_factory.mktemp("dd2lm_cache")
    for form in ("forward", "observer", "inverse"):
        generated_form_module(form, directory=directory)
    return directory


def test_generated_inverse_equals_thesis_eq_6_34(dd2lm_cache, params, rng):
    inverse = load_form("inverse", params, directory=dd2lm_cache)
    for _ in range(100):
        q, v, a = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2), rng.uniform(-20, 20, 2)
        x = np.concatenate([q, v])
        np.testing.assert_allclose(inverse.y(x, a), thesis_inverse(params, q, v, a), rtol=1e-9, atol=1e-9)
        assert inverse.fns.joint_angles(x) == tuple(q) and inverse.fns.joint_velocities(x) == tuple(v)


def test_generated_forms_equal_the_core_forms(dd2lm_cache, params, rng):
    from dd2lm_sim.bondgraph import bind_parameters, load_model
    from dd2lm_sim.bondgraph.forms import dd2lm_forms

    values = bind_parameters(load_model(), params)
    for name, form in dd2lm_forms().items():
        if name not in ("forward", "observer", "inverse"):
            continue
        compiled = lambdify(form)
        p = compiled.params(values)
        z = sp.lambdify((list(form.states), list(form.parameters)), form.z, "numpy")
        bound = load_form(name, params, directory=dd2lm_cache)
        for _ in range(20):
            x = rng.uniform(-2, 2, len(form.states))
            u = rng.uniform(-10, 10, len(form.inputs))
            for got, want in ((bound.E(x), compiled.E(x, p)), (bound.rhs(x, u), compiled.rhs(x, u, p)),
                              (bound.y(x, u), compiled.y(x, u, p)), (bound.fns.z(x), z(x, p).reshape(-1))):
                want = np.asarray(want)
                np.testing.assert_allclose(np.asarray(got).reshape(want.shape), want, rtol=1e-12,
                                           atol=1e-12 * max(1.0, np.abs(want).max()), err_msg=name)


def test_overrides_apply_by_model_parameter_name(dd2lm_cache, params):
    x, a = (0.3, 0.5, 1.5, -2.0), (0.0, 0.0)
    base = load_form("inverse", params, directory=dd2lm_cache).y(x, a)
    free = load_form("inverse", params, overrides={"b1": 0.0}, directory=dd2lm_cache).y(x, a)
    assert base[0] - free[0] == pytest.approx(params.friction.b1 * 1.5, rel=1e-12)
    with pytest.raises(ValueError, match="unknown model parameter 'b9'"):
        load_form("inverse", params, overrides={"b9": 0.0}, directory=dd2lm_cache)


def test_unknown_form_and_missing_model_are_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown form 'sideways'; choose one of forward"):
        generated_form_module("sideways", directory=tmp_path)
    with pytest.raises(ValueError, match="cannot read bond-graph model file .*nope.yaml"):
        generated_form_module("inverse", model_path=tmp_path / "nope.yaml", directory=tmp_path)


def test_cached_load_imports_no_sympy(dd2lm_cache):
    script = textwrap.dedent(f"""
        import sys
        sys.modules["sympy"] = None   # any import of sympy now fails
        from pathlib import Path
        from dd2lm_sim.bondgraph.numeric import load_form
        inverse = load_form("inverse", directory=Path({str(dd2lm_cache)!r}))
        print(repr(inverse.fns.y((0.3, 0.5, 1.0, -2.0), (3.0, 4.0))))
        """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    from dd2lm_sim.params import load_params
    p = load_params()
    np.testing.assert_allclose(eval(out.stdout), thesis_inverse(p, (0.3, 0.5), (1.0, -2.0), (3.0, 4.0)),
                               rtol=1e-9)


def test_generated_xdot_solves_the_constrained_state_form(dd2lm_cache, params, rng):
    for name in ("forward", "observer", "inverse"):
        bound = load_form(name, params, directory=dd2lm_cache).fns
        n = len(bound.rhs((0.0,) * 4, (0.0,) * (6 if name == "observer" else 2)))
        for _ in range(20):
            x = rng.uniform(-3, 3, n)
            u = rng.uniform(-10, 10, 6 if name == "observer" else 2)
            want = np.linalg.solve(np.array(bound.E(x)), np.array(bound.rhs(x, u)))
            np.testing.assert_allclose(bound.xdot(x, u), want, rtol=1e-10, atol=1e-10 * np.abs(want).max())
