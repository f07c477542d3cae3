"""The dd2lm command end to end: CSV round trip, URDF, error messages."""
import subprocess
import sys

import numpy as np
import pytest
from cli_run import csv_table, run_cli

CSV = "q1,q2,v1,v2,a1,a2\n0.1,0.5,1.0,-2.0,3.0,4.0\n-1.0,2.0,0.0,0.5,-10.0,2.0\n"


def test_inverse_then_forward_round_trip(capsys, monkeypatch):
    code, out, _ = run_cli(["dynamics", "inverse", "-"], CSV, capsys, monkeypatch)
    assert code == 0
    header, inv = csv_table(out)
    assert header == ["tau1", "tau2", "u1", "u2"]
    _, states = csv_table(CSV)
    fwd_in = "q1,q2,v1,v2,u1,u2\n" + "\n".join(
        ",".join(repr(float(x)) for x in np.concatenate([s[:4], row[2:]])) for s, row in zip(states, inv))
    code, out, _ = run_cli(["dynamics", "forward", "-"], fwd_in, capsys, monkeypatch)
    assert code == 0
    header, acc = csv_table(out)
    assert header == ["a1", "a2"]
    np.testing.assert_allclose(acc, states[:, 4:], rtol=1e-9, atol=1e-9)


def test_set_override_changes_result(capsys, monkeypatch):
    _, base, _ = run_cli(["dynamics", "inverse", "-"], CSV, capsys, monkeypatch)
    _, changed, _ = run_cli(["dynamics", "inverse", "-", "--set", "b1=0"], CSV, capsys, monkeypatch)
    (_, a), (_, b) = csv_table(base), csv_table(changed)
    np.testing.assert_allclose(a[:, 0] - b[:, 0], 0.03 * np.array([1.0, 0.0]), atol=1e-12)


@pytest.mark.parametrize("text, message", [
    ("q1,q2,v1,v2,a1\n0,0,0,0,0\n", "missing column 'a2'"),
    ("q1,q2,v1,v2,a1,a2\n0,0,0,x,0,0\n", "row 2, column 'v2': 'x' is not a number"),
    ("q1,q2,v1,v2,a1,a2\n0,0,0,0,0,0\n0,nan,0,0,0,0\n", "row 3, column 'q2': 'nan' is not finite"),
    ("q1,q2,v1,v2,a1,a2\n0,0,0\n", "row 2, column 'v2': missing value"),
    ("", "empty file"),
])
def test_bad_csv_names_row_and_column(capsys, monkeypatch, text, message):
    code, out, err = run_cli(["dynamics", "inverse", "-"], text, capsys, monkeypatch)
    assert code == 2 and message in err and out == ""


def test_bad_override_is_reported(capsys, monkeypatch):
    code, _, err = run_cli(["dynamics", "forward", "-", "--set", "ra_1=0"], CSV, capsys, monkeypatch)
    assert code == 2 and "override: parameter 'motor.ra_1' = 0 is invalid (out of range)" in err


def test_console_script_prints_urdf():
    out = subprocess.run([sys.executable, "-m", "dd2lm.cli.main", "urdf"],
                         capture_output=True, text=True, check=True).stdout
    assert out.startswith("<?xml") and '<joint name="joint2" type="revolute">' in out


def test_every_subcommand_has_help():
    from dd2lm.cli.main import build_parser
    parser = build_parser()
    for name in parser._subparsers._group_actions[0].choices:
        proc = subprocess.run([sys.executable, "-m", "dd2lm.cli.main", name, "--help"],
                              capture_output=True, text=True)
        assert proc.returncode == 0 and "usage: dd2lm" in proc.stdout
