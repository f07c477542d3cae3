"""LaTeX, JSON, `dd2lm derive` and `dd2lm draw` end to end."""
import importlib.util
import json
import re

import numpy as np
import pytest
import sympy as sp
from arm_closed_form import thesis_inverse
from codegen_models import oscillator_forward

from dd2lm.cli.main import main
from dd2lm_sim.bondgraph.codegen_json import expression_set_dict, generate_json
from dd2lm_sim.bondgraph.codegen_latex import generate_latex, latex_name


def balanced(tex: str) -> bool:
    depth = 0
    for ch in re.sub(r"\\[{}]", "", tex):
        depth += {"{": 1, "}": -1}.get(ch, 0)
        if depth < 0:
            return False
    begins = re.findall(r"\\begin\{(\w+\*?)\}", tex)
    ends = re.findall(r"\\end\{(\w+\*?)\}", tex)
    return depth == 0 and sorted(begins) == sorted(ends)


def test_latex_names_follow_the_thesis():
    assert [latex_name(n) for n in ("th1", "w2", "wa1", "h1", "ra_1", "l_th2")] == [
        r"\theta_{1}", r"\omega_{2}", r"\omega_{a1}", "h_{1}", r"\mathit{ra}_{1}", r"l_{\theta_{2}}"]


def test_latex_of_a_set_is_well_formed_and_skips_zero_entries():
    tex = generate_latex(oscillator_forward(), values={"m": 2.0, "k": 3.0, "c": 0.5})
    assert balanced(tex) and tex.startswith(r"\documentclass") and r"\frac" in tex
    assert r"E(1, 1) &=" in tex and r"E(1, 2)" not in tex  # E(1, 2) is zero
    assert r"$m$ & 2 \\" in tex


def test_json_round_trips_through_sympify():
    exprs = oscillator_forward()
    data = json.loads(generate_json(exprs, {"m": 2.0, "k": 3.0, "c": 0.5}))
    symbols = {n: sp.Symbol(n) for names in data["vectors"].values() for n in names}
    symbols.update({n: sp.Symbol(n) for n in data["parameters"]})
    for fn in exprs.functions:
        entry = data["functions"][fn.name]
        assert entry["args"] == list(fn.args) and entry["shape"] == list(fn.shape)
        parsed = sp.Matrix(np.array(entry["expr"], dtype=object).reshape(fn.matrix.shape).tolist()).applyfunc(
            lambda s: sp.sympify(s, locals=symbols))
        plain = fn.matrix.xreplace({s: sp.Symbol(s.name) for s in fn.matrix.free_symbols})
        assert sp.simplify(parsed - plain) == sp.zeros(*plain.shape)
    assert data["parameter_values"] == {"m": 2.0, "k": 3.0, "c": 0.5}
    assert expression_set_dict(exprs)["parameter_values"] == {}


def appendix_b28(p, x):
    """E(x) of eq B.28 as printed (x = h1, h2, th1, th2)."""
    a = p.arm
    h1, h2, _, th2 = x
    E = np.eye(4)
    E[0, 0] = 4 * (3 * a.m2 + a.m1 + 3 * a.mm) / a.m1
    E[0, 1] = 6 * np.cos(th2) * a.l1 / a.l2
    E[0, 2] = E[0, 3] = -6 * np.sin(th2) * a.l1 * h2 / a.l2
    E[1, 0] = 6 * np.cos(th2) * a.l2 * a.m2 / (a.l1 * a.m1)
    E[1, 1] = 4
    E[1, 2] = 6 * np.sin(th2) * a.l2 * a.m2 * h1 / (a.l1 * a.m1)
    return E


def load_file(path):
    spec = importlib.util.spec_from_file_location("derived_under_test", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_derive_python_module_from_the_command(tmp_path, params, rng, capsys):
    out = tmp_path / "inverse.py"
    assert main(["derive", "--form", "inverse", "--emit", "python", "--out", str(out)]) == 0
    module = load_file(out)
    inverse = module.bind()  # DEFAULT_PARAMETERS from config/dd2lm.yaml
    for _ in range(20):
        q, v, a = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2), rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(inverse.y((*q, *v), a), thesis_inverse(params, q, v, a), rtol=1e-9, atol=1e-9)
    assert main(["derive", "--form", "inverse", "--set", "b1=0", "--out", str(out)]) == 0
    assert load_file(out).DEFAULT_PARAMETERS["b1"] == 0.0


def test_derive_observer_latex_matches_appendix_b(tmp_path, capsys, params, rng):
    assert main(["derive", "--form", "observer", "--emit", "latex"]) == 0
    tex = capsys.readouterr().out
    assert balanced(tex) and r"\frac" in tex
    for name in (r"h_{1}", r"h_{2}", r"\theta_{1}", r"\theta_{2}", r"l_{h_{1}}", r"\omega_{a2}"):
        assert name in tex
    entries = set(re.findall(r"^E\((\d), (\d)\) &=", tex, re.M))
    assert entries == {("1", "1"), ("1", "2"), ("1", "3"), ("1", "4"), ("2", "1"), ("2", "2"), ("2", "3"),
                       ("3", "3"), ("4", "4")}  # the non-zero entries listed in B.28
    json_out = tmp_path / "observer.json"
    assert main(["derive", "--form", "observer", "--emit", "json", "--out", str(json_out)]) == 0
    data = json.loads(json_out.read_text())
    assert data["vectors"]["x"] == ["h1", "h2", "th1", "th2"]
    symbols = {n: sp.Symbol(n) for n in data["vectors"]["x"] + data["parameters"]}
    E = sp.Matrix(data["functions"]["E"]["expr"]).applyfunc(lambda s: sp.sympify(s, locals=symbols))
    E_num = sp.lambdify(list(symbols.values()), E, "numpy")
    for _ in range(10):
        x = rng.uniform(-2, 2, 4)
        got = E_num(*x, *(data["parameter_values"][n] for n in data["parameters"]))
        np.testing.assert_allclose(np.asarray(got, float), appendix_b28(params, x), rtol=1e-12, atol=1e-12)


def test_derive_reports_bad_input(capsys, tmp_path):
    assert main(["derive", "--form", "sideways"]) == 2
    assert "unknown form 'sideways'" in capsys.readouterr().err
    assert main(["derive", str(tmp_path / "none.yaml")]) == 2
    assert "cannot read bond-graph model file" in capsys.readouterr().err
    assert main(["derive", "--out", str(tmp_path / "no" / "dir.py")]) == 2
    assert "cannot write" in capsys.readouterr().err


def element_names():
    from dd2lm_sim.bondgraph import load_model
    return list(load_model().elements)


@pytest.mark.skipif(__import__("shutil").which("dot") is None, reason="Graphviz 'dot' not installed")
def test_draw_svg_names_every_element(tmp_path, capsys):
    out = tmp_path / "dd2lm.svg"
    assert main(["draw", "--out", str(out)]) == 0
    svg = out.read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    for name in element_names():
        assert f"<title>{name}</title>" in svg
    png = tmp_path / "dd2lm.png"
    assert main(["draw", "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_draw_source_marks_strokes_and_states(tmp_path):
    out = tmp_path / "dd2lm.dot"
    assert main(["draw", "--out", str(out)]) == 0
    dot = out.read_text()
    for name in element_names():
        assert re.search(rf"^\s*{name} \[", dot, re.M)
    # I:h1 is a state in integral causality: it receives the effort, so the stroke is at its end
    assert re.search(r"vtr1 -> h1 \[[^\]]*arrowhead=teelvee", dot)
    # Se:v1 sets the effort on its bond: the stroke is at the junction's end
    assert re.search(r"v1 -> i1 \[[^\]]*arrowhead=teelvee", dot)
    # C:th1 in integral causality sets the effort: its active bond is a dashed full arrow, no stroke
    assert re.search(r"vtr1 -> th1 \[[^\]]*arrowhead=normal[^\]]*style=dashed", dot)
    assert "#ffd9b3" in dot and "derivative causality mx1" in dot


def test_draw_without_dot_is_a_clear_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PATH", str(tmp_path))
    assert main(["draw", "--out", str(tmp_path / "g.svg")]) == 2
    err = capsys.readouterr().err
    assert "Graphviz's 'dot' program is not installed" in err and not (tmp_path / "g.svg").exists()


def test_draw_rejects_unknown_format(tmp_path, capsys):
    assert main(["draw", "--out", str(tmp_path / "g.jpg")]) == 2
    assert "unknown format .jpg; use one of .svg, .png" in capsys.readouterr().err


@pytest.mark.skipif(__import__("shutil").which("pdflatex") is None, reason="pdflatex not installed")
def test_derived_latex_compiles(tmp_path, capsys):
    import subprocess

    tex = tmp_path / "observer.tex"
    assert main(["derive", "--form", "observer", "--emit", "latex", "--out", str(tex)]) == 0
    run = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", tex.name], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:]
    assert (tmp_path / "observer.pdf").stat().st_size > 1000
