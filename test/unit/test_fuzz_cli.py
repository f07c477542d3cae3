"""Malformed CSV files and bags given to the ``dd2lm`` subcommands.

Every case must exit non-zero with one clear line on stderr (``dd2lm CMD:
error: ...`` naming the file, topic, row or column), never a traceback.
"""
import shutil
from pathlib import Path

import numpy as np
import pytest

from dd2lm.cli.main import main
from dd2lm_control import interface
from dd2lm_control.bag import BagWriter, array_msg, joint_state_msg, string_msg

BAG_COMMANDS = [
    ["identify", "{bag}", "--joint", "1"],
    ["validate", "{bag}", "--friction", "viscous"],
    ["report", "{bag}", "--out", "{tmp}/report"],
    ["replay-observer", "{bag}"],
]


def run_cli(argv, capsys) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    return code, capsys.readouterr().err


def assert_one_clear_line(code, err, command, *names):
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert code not in (0, None), err
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"dd2lm {command}: error:"), lines[0]
    assert any(n in lines[0] for n in names), (names, lines[0])


# --- CSV ----------------------------------------------------------------------------------
CSV_CASES = {
    "missing_column": ("q1,q2,v1,v2,a1\n0,0,0,0,0\n", "a2"),
    "non_numeric": ("q1,q2,v1,v2,a1,a2\n0,0,zero,0,0,0\n", "v1"),
    "nan_cell": ("q1,q2,v1,v2,a1,a2\n0,0,0,nan,0,0\n", "v2"),
    "inf_cell": ("q1,q2,v1,v2,a1,a2\n0,0,0,0,inf,0\n", "a1"),
    "ragged_row": ("q1,q2,v1,v2,a1,a2\n0,0,0,0,0\n", "row"),
    "empty_file": ("", "in.csv"),
    "header_only": ("q1,q2,v1,v2,a1,a2\n", "in.csv"),
    "binary": ("\x00\xff\xfe garbage \x01\n\x02", "in.csv"),
}


@pytest.mark.parametrize("case", sorted(CSV_CASES))
@pytest.mark.parametrize("direction", ["inverse", "forward"])
def test_malformed_csv_gives_one_line(case, direction, tmp_path, capsys):
    text, name = CSV_CASES[case]
    if direction == "forward":
        text = text.replace("a1", "u1").replace("a2", "u2")
        name = {"a1": "u1", "a2": "u2"}.get(name, name)
    f = tmp_path / "in.csv"
    f.write_bytes(text.encode("latin-1"))
    code, err = run_cli(["dynamics", direction, str(f)], capsys)
    assert_one_clear_line(code, err, "dynamics", name, "in.csv")


def test_missing_csv_and_directory_give_one_line(tmp_path, capsys):
    for path in (tmp_path / "nope.csv", tmp_path):
        code, err = run_cli(["dynamics", "inverse", str(path)], capsys)
        assert_one_clear_line(code, err, "dynamics", str(path))


# --- bags ---------------------------------------------------------------------------------
def _bag(path: Path, n=200, position=lambda k: [0.001 * k, 0.0], data=lambda k: [1.0, 0.0],
         topics=(interface.JOINT_STATES, interface.APPLIED_VOLTAGE)):
    with BagWriter(path) as w:
        w.write(interface.CONFIG, 0.0, string_msg('{"node": "/dd2lm/x", "parameters": {}}'))
        for k in range(n):
            t = 1.0 + k * 1e-3
            if interface.JOINT_STATES in topics:
                w.write(interface.JOINT_STATES, t, joint_state_msg(t, position(k), [1.0, 0.0]))
            if interface.APPLIED_VOLTAGE in topics:
                w.write(interface.APPLIED_VOLTAGE, t, array_msg(data(k)))
    return path


def _truncated(path: Path) -> Path:
    _bag(path, n=3000)
    mcap = next(path.glob("*.mcap"))
    raw = mcap.read_bytes()
    mcap.write_bytes(raw[: len(raw) // 2])
    return path


BAG_CASES = {
    "missing": lambda p: p,
    "empty_dir": lambda p: (p.mkdir(), p)[1],
    "plain_file": lambda p: (p.write_text("not a bag"), p)[1],
    "garbage_metadata": lambda p: (p.mkdir(), (p / "metadata.yaml").write_text("{:"), p)[2],
    "metadata_without_files": lambda p: (p.mkdir(), (p / "metadata.yaml").write_text(
        "rosbag2_bagfile_information: {version: 9}\n"), p)[2],
    "no_voltage_topic": lambda p: _bag(p, topics=(interface.JOINT_STATES,)),
    "no_messages": lambda p: _bag(p, n=0),
    "truncated_mcap": _truncated,
    "one_position": lambda p: _bag(p, position=lambda k: [0.001 * k]),
    "nan_positions": lambda p: _bag(p, position=lambda k: [np.nan, 0.0]),
    "ragged_volts": lambda p: _bag(p, data=lambda k: [1.0, 0.0] if k < 100 else [1.0]),
    "ragged_positions": lambda p: _bag(p, position=lambda k: [0.0, 0.0] if k < 50 else [0.0]),
}


@pytest.mark.parametrize("case", sorted(BAG_CASES))
@pytest.mark.parametrize("argv", BAG_COMMANDS, ids=lambda a: a[0])
def test_malformed_bag_gives_one_line(case, argv, tmp_path, capsys):
    bag = BAG_CASES[case](tmp_path / "bag")
    args = [a.format(bag=bag, tmp=tmp_path) for a in argv]
    code, err = run_cli(args, capsys)
    # a bag with joint 1 only is well formed for joint 1: the tool may then fail on the data
    names = ("identification", "joint") if case == "one_position" else ()
    assert_one_clear_line(code, err, argv[0], str(bag), interface.JOINT_STATES, interface.APPLIED_VOLTAGE, *names)
    shutil.rmtree(tmp_path, ignore_errors=True)
