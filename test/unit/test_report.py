"""``dd2lm report``: the run's figures of merit and its plots."""
import json

import numpy as np
import pytest

from dd2lm.cli.main import main
from dd2lm_control import interface
from dd2lm_control.bag import BagWriter, array_msg, joint_state_msg, reference_msg, string_msg
from dd2lm_control.report import run_summary
from dd2lm_control.validation import arm_record_from_bag


def _bag(path, with_extras=True):
    t = np.arange(200) * 0.005                       # 200 Hz
    with BagWriter(path) as bag:
        if with_extras:
            bag.write(interface.CONFIG, 0.0, string_msg(json.dumps(
                {"controller": {"controller": "independent_joint"}, "profile": "smooth"})))
        for k, tk in enumerate(t):
            q = np.array([np.sin(tk), 0.5 * tk])
            bag.write(interface.JOINT_STATES, tk, joint_state_msg(tk, q, [np.cos(tk), 0.5]))
            u = [24.0 if k % 2 else 12.0, -6.0]       # joint 1 at the +24 V limit half the time
            bag.write(interface.APPLIED_VOLTAGE, tk, array_msg(u))
            if with_extras:
                bag.write(interface.REFERENCE, tk, reference_msg(tk, q + [0.1, -0.2], [0, 0], [0, 0]))
                bag.write(interface.OBSERVED_JOINT_STATES, tk, joint_state_msg(tk, q, [np.cos(tk) + 0.05, 0.5]))
                bag.write(interface.VOLTAGE_COMMAND, tk, array_msg([30.0, -6.0]))


def test_summary_figures(tmp_path):
    _bag(tmp_path / "run")
    s = run_summary(arm_record_from_bag(tmp_path / "run"), v_max=24.0)
    assert s["timing"]["rate_hz"] == pytest.approx(200.0) and s["timing"]["gaps"] == 0
    j1, j2 = s["joints"]
    assert j1["rms_error"] == pytest.approx(0.1) and j2["max_error"] == pytest.approx(0.2)
    assert j1["saturated_fraction"] == pytest.approx(0.5) and j2["saturated_fraction"] == 0.0
    assert j1["rms_voltage"] == pytest.approx(np.sqrt((24 ** 2 + 12 ** 2) / 2))
    assert j1["rms_observed_minus_measured_velocity"] == pytest.approx(0.05)
    assert j2["peak_velocity"] == pytest.approx(0.5)


def test_cli_writes_plots_and_summary(tmp_path, capsys):
    _bag(tmp_path / "run")
    assert main(["report", str(tmp_path / "run"), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "controller independent_joint" in out and "| RMS tracking error [rad] | 0.1000 | 0.2000 |" in out
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "positions.png", "summary.md", "velocities.png", "voltages.png"]
    _bag(tmp_path / "bare", with_extras=False)            # only the two required topics
    assert main(["report", str(tmp_path / "bare")]) == 0
    out = capsys.readouterr().out
    assert "tracking error" not in out and (tmp_path / "bare-report" / "summary.md").exists()
    assert main(["report", str(tmp_path / "nothing")]) == 2
    assert "does not exist" in capsys.readouterr().err
