"""``dd2lm bondgraph causality|nlink`` and the n-link file round trip."""
import subprocess
import sys

import numpy as np
import pytest
from lambdified import lambdify

from dd2lm_sim.bondgraph import load_model
from dd2lm_sim.bondgraph.forms import inverse_form


def dd2lm(*args):
    return subprocess.run([sys.executable, "-m", "dd2lm.cli.main", *args],
                          capture_output=True, text=True)


def test_causality_report_of_the_shipped_model():
    out = dd2lm("bondgraph", "causality")
    assert out.returncode == 0
    assert "4 states (h1, h2, th1, th2)" in out.stdout
    assert "derivative causality: mx1, my1, mmx, mmy, mx2, my2" in out.stdout
    assert "bond 0 (v1 -> i1): effort set by v1, flow set by i1" in out.stdout


def test_nlink_file_round_trip(tmp_path):
    path = tmp_path / "arm.yaml"
    out = dd2lm("bondgraph", "nlink", "3", "--lengths", "0.4,0.3,0.2", "--masses", "2,1,0.5",
                "--tip-masses", "0.3,0.2", "--gravity", "9.81", "--out", str(path))
    assert out.returncode == 0, out.stderr
    model = load_model(path)
    inv = lambdify(inverse_form(model))
    p = inv.params({k: float(v) for k, v in model.parameters.items()})
    tau = inv.y(np.zeros(6), np.zeros(3), p)     # stretched along x: static gravity moments
    g = 9.81
    assert tau[2] == pytest.approx(g * 0.5 * 0.1)
    assert tau[1] == pytest.approx(g * (1 * 0.15 + 0.2 * 0.3 + 0.5 * 0.4))
    lin = dd2lm("linearize", str(path), "--at", "q1=0,q2=0,q3=0,v1=0,v2=0,v3=0", "--json")
    assert lin.returncode == 0, lin.stderr


def test_linearize_a_pendulum_file_with_a_model_parameter_override(tmp_path):
    """Hanging rod: ±j·sqrt(m g lc / (J + m lc²)); --set g overrides the file's number."""
    import json
    path = tmp_path / "rod.yaml"
    assert dd2lm("bondgraph", "nlink", "1", "--lengths", "0.5", "--masses", "1", "--gravity",
                 "9.81", "--out", str(path)).returncode == 0
    for g in (9.81, 1.62):
        out = dd2lm("linearize", str(path), "--at", f"q1={-np.pi / 2!r},v1=0", "--set", f"g={g}",
                    "--json")
        assert out.returncode == 0, out.stderr
        ev = np.array(json.loads(out.stdout)["eigenvalues"])
        w = np.sqrt(g * 0.25 / (0.25 ** 2 + 0.5 ** 2 / 12))
        np.testing.assert_allclose(sorted(ev[:, 1]), [-w, w], rtol=1e-9)
        np.testing.assert_allclose(ev[:, 0], 0, atol=1e-9)


@pytest.mark.parametrize("args, message", [
    (["3", "--lengths", "0.4,0.3", "--masses", "1,1,1"], "--lengths: need 3 values, got 2"),
    (["2", "--lengths", "0.4,-0.3", "--masses", "1,1"], "--lengths: -0.3 is out of range"),
    (["2", "--lengths", "0.4,0.3", "--masses", "1,1", "--k2", "0.2,0.1"], "need all of --k2, --ra and --b"),
    (["0", "--lengths", "", "--masses", ""], "N = 0 is out of range"),
])
def test_nlink_rejects_bad_options(args, message):
    out = dd2lm("bondgraph", "nlink", *args)
    assert out.returncode == 2 and message in out.stderr


def test_bad_model_file_is_a_one_line_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("elements: {a: {type: Se}, j: {type: '1'}}\nbonds: [[a, j]]\n")
    out = dd2lm("bondgraph", "causality", str(bad))
    assert out.returncode == 2
    assert "junction 'j' has 1 bond" in out.stderr


def test_causality_report_names_an_algebraic_loop(tmp_path):
    ladder = tmp_path / "ladder.yaml"
    ladder.write_text(
        "parameters: {r1: 1.0, r2: 2.0, r3: 3.0, L: 0.1}\n"
        "elements: {V: {type: Se}, a: {type: '1'}, R1: {type: R, resistance: r1}, b: {type: '0'},\n"
        "  R2: {type: R, resistance: r2}, c: {type: '1'}, R3: {type: R, resistance: r3},\n"
        "  Lp: {type: I, inertia: L}}\n"
        "bonds: [[V, a], [a, R1], [a, b], [b, R2], [b, c], [c, R3], [c, Lp]]\n")
    out = dd2lm("bondgraph", "causality", str(ladder))
    assert out.returncode == 0, out.stderr
    assert "algebraic loops: R1" in out.stdout
    assert "algebraic loop solved jointly: " in out.stdout and "bond 1 (a -> R1)" in out.stdout
