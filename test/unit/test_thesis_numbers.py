"""`dd2lm thesis`'s rows run as tests: a row that reproduced the thesis and stops doing so fails.

The expected verdict of every row is checked in (``thesis_verdicts.json``):
a reproduced row that differs now fails with its id and numbers; a row that
starts to reproduce, or a new row, fails until the file says so. All rows
run once, in two processes (module-scoped fixture), without figures; the module
is one xdist group, so under ``make test`` one worker runs them, not both.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dd2lm.cli.main import main

EXPECTED = json.loads((Path(__file__).with_name("thesis_verdicts.json")).read_text())
pytestmark = pytest.mark.xdist_group("thesis")
FIELDS = ("id", "source", "quantity", "thesis", "project", "tolerance", "verdict", "reason")


@pytest.fixture(scope="module")
def rerun():
    from dd2lm_control.thesis import rerun as run_all
    return run_all(jobs=2)


def test_every_task_runs(rerun):
    assert not rerun.errors, "\n".join(f"{name}:\n{error}" for name, error in rerun.errors)


def test_rows_are_the_checked_in_ones(rerun):
    got = [r["id"] for r in rerun.rows]
    assert len(got) == len(set(got))
    assert sorted(got) == sorted(EXPECTED), (f"new rows {sorted(set(got) - set(EXPECTED))}, gone "
                                             f"{sorted(set(EXPECTED) - set(got))}: update thesis_verdicts.json")


@pytest.mark.parametrize("row_id", [k for k, v in EXPECTED.items() if v == "reproduced"])
def test_reproduced_row_still_reproduces(rerun, row_id):
    row = next(r for r in rerun.rows if r["id"] == row_id)
    assert row["verdict"] == "reproduced", (f"{row_id} ({row['source']}: {row['quantity']}) no longer "
                                            f"reproduces: thesis {row['thesis']}, ours {row['project']}, "
                                            f"tolerance {row['tolerance']}")


def test_differing_rows_are_the_expected_ones(rerun):
    now = {r["id"] for r in rerun.rows if r["verdict"] == "differs"}
    expected = {k for k, v in EXPECTED.items() if v == "differs"}
    assert now <= expected, f"rows that reproduced and now differ: {sorted(now - expected)}"
    assert now == expected, (f"rows that now reproduce: {sorted(expected - now)}: "
                             "update thesis_verdicts.json")


def test_rows_carry_what_the_report_needs(rerun):
    """Every row: the issue's fields; numbers or lists of numbers of the same shape; a cause
    when it differs; at least 35 rows, three quarters reproduced."""
    rows = rerun.rows
    for r in rows:
        assert all(k in r for k in FIELDS), r["id"]
        assert r["verdict"] in ("reproduced", "differs")
        assert np.shape(r["thesis"]) == np.shape(r["project"]), r["id"]
        assert np.all(np.isfinite(np.asarray(r["project"], float))), r["id"]
        assert (r["verdict"] == "reproduced") != bool(r["reason"].strip()), r["id"]
        assert r["source"][0].islower() or r["source"][0] == "§", r["id"]   # "table 4.1", "fig 5.11"
    good = sum(r["verdict"] == "reproduced" for r in rows)
    assert len(rows) >= 35 and good >= 0.75 * len(rows), f"{good} of {len(rows)} reproduced"


def test_report_and_rows_json(rerun, tmp_path):
    from dd2lm_control.thesis import report

    paths = report.write(tmp_path, rerun.rows, rerun.errors, rerun.wall_s, rerun.jobs)
    text = paths[0].read_text()
    for heading in ("## Chapter 4", "## Chapter 5", "## Chapter 6", "## Appendix C", "## Closing note"):
        assert heading in text
    differs = [r for r in rerun.rows if r["verdict"] == "differs"]
    assert all(f"`{r['id']}` differs: " in text for r in differs)
    assert json.loads(paths[1].read_text()) == {"rows": rerun.rows}


def test_thesis_command_only_and_list(capsys):
    assert main(["thesis", "--list"]) == 0
    ids = capsys.readouterr().out.split()
    assert ids == list(EXPECTED) or sorted(ids) == sorted(EXPECTED)
    assert main(["thesis", "--only", "obfb-T", "s5.4.1-link-limit", "--json", "--jobs", "1",
                 "--stack", "none"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [r["id"] for r in rows] == ["obfb-T", "s5.4.1-link-limit"]
    assert main(["thesis", "--only", "no-such-row"]) == 2
    assert "unknown row id 'no-such-row'" in capsys.readouterr().err
