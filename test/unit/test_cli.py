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


def _parsers(parser, prefix=()):
    """(command words, parser) of every subcommand, nested ones (dynamics inverse) too."""
    import argparse
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield prefix + (name,), sub
                yield from _parsers(sub, prefix + (name,))


def _renderings(value) -> set[str]:
    if isinstance(value, (list, tuple)):
        parts = [_renderings(v) for v in value]
        return {sep.join(sorted(p, key=len)[0] for p in parts) for sep in (",", ", ", " ")} | \
               {sep.join(max(p, key=len) for p in parts) for sep in (",", ", ", " ")}
    out = {str(value)}
    if isinstance(value, float):
        out.add(f"{value:g}")
    return out


def test_every_help_default_is_the_value_used():
    """A help text that names a default names the option's real default (it is formatted from
    it: `dd2lm dynamics --help` once said pinocchio while the default was bondgraph)."""
    import argparse

    from dd2lm.cli.main import build_parser
    checked = 0
    for words, parser in _parsers(build_parser()):
        formatter = parser._get_formatter()
        for action in parser._actions:
            if not action.help or "default" not in action.help or action.default in (None, False, [],
                                                                                      argparse.SUPPRESS):
                continue
            text = " ".join(formatter._expand_help(action).split())
            assert any(r in text for r in _renderings(action.default)), (words, action.dest, action.default, text)
            checked += 1
    assert checked > 30


def test_model_choices_default_to_the_factories():
    """--backend of every command is build_arm_model's default; --form observer_form's."""
    from dd2lm.cli.common import default_of
    from dd2lm.cli.main import build_parser
    from dd2lm_control.observer import observer_form
    from dd2lm_sim.arm_model import build_arm_model
    assert default_of(build_arm_model, "backend") == "bondgraph"
    seen = set()
    for words, parser in _parsers(build_parser()):
        for action in parser._actions:
            if action.dest == "backend":
                assert action.default == default_of(build_arm_model, "backend"), words
                seen.add(words[0])
            if action.dest == "form" and words[0] != "derive":
                assert action.default == default_of(observer_form, "form"), words
    assert seen >= {"dynamics", "plant", "validate", "simulate"}
    out = subprocess.run([sys.executable, "-m", "dd2lm.cli.main", "dynamics", "inverse", "--help"],
                         capture_output=True, text=True, check=True).stdout
    assert "(default: bondgraph)" in " ".join(out.split())


def test_identify_defaults_are_the_library_s():
    """identify's options are read without importing the identification (scipy.signal): its
    defaults are literals, held to the library's here."""
    from dd2lm.cli.common import default_of
    from dd2lm.cli.main import build_parser
    from dd2lm_control.identification import identify
    args = build_parser().parse_args(["identify", "BAG", "--joint", "1"])
    for option, name in (("method", "method"), ("cutoff", "cutoff"), ("svf_pole", "svf_pole"),
                         ("velocity", "velocity"), ("rate", "rate"), ("stationary_threshold", "threshold")):
        assert getattr(args, option) == default_of(identify, name), option
