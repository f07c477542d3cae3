"""``dd2lm report``, ``dd2lm animate``: the run's figures of merit, its plots and the arm's GIF."""
import json

import numpy as np
import pytest
from stack_bag import PERIOD, write_stack_bag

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
    assert "independent_joint, smooth profile" in out and "| RMS tracking error [rad] | 0.1000 | 0.2000 |" in out
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "positions.png", "summary.md", "tracking_error.png", "velocities.png", "voltages.png"]
    _bag(tmp_path / "bare", with_extras=False)            # only the two required topics
    assert main(["report", str(tmp_path / "bare")]) == 0
    out = capsys.readouterr().out
    assert "tracking error" not in out and (tmp_path / "bare-report" / "summary.md").exists()
    assert main(["report", str(tmp_path / "nothing")]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.fixture
def figures(monkeypatch):
    """Every figure the plotting module saves: {file name: figure}, recorded before it is closed."""
    from dd2lm_control import plotting
    seen, save = {}, plotting.save

    def recording(fig, path):
        seen[path.name] = fig
        return save(fig, path)
    monkeypatch.setattr(plotting, "save", recording)
    return seen


def _x_range(ax, label=None):
    lines = [ln for ln in ax.get_lines() if label is None or ln.get_label() == label]
    xs = np.concatenate([np.asarray(ln.get_xdata(), float) for ln in lines if len(ln.get_xdata()) > 2])
    return xs.min(), xs.max()


@pytest.mark.parametrize("lockstep, handshake", [(True, 0), (False, 40)])
def test_every_plot_is_on_the_run_s_time_axis(tmp_path, figures, lockstep, handshake):
    """Lockstep stamps are sim time, real-time ones the wall clock; the recorder's bag time is
    always its wall clock. Every plot's data starts at 0 s and spans the run, commanded and
    applied voltage on the same axis; the handshake is neither a sample nor a gap."""
    from dd2lm_control.report import write_report
    run = write_stack_bag(tmp_path / "bag", ticks=300, lockstep=lockstep, handshake=handshake)
    rec = arm_record_from_bag(tmp_path / "bag")
    summary, files = write_report(rec, tmp_path / "out", v_max=24.0)
    span = run["t"][-1]                                                   # 0.299 s
    assert summary["timing"]["samples"] == 300 and summary["timing"]["gaps"] == 0
    assert summary["timing"]["duration_s"] == pytest.approx(span)
    assert set(figures) == {"positions.png", "velocities.png", "voltages.png", "tracking_error.png"}
    for name, fig in figures.items():
        for ax in fig.axes:
            lo, hi = _x_range(ax)
            assert lo == pytest.approx(0.0, abs=1e-9), name
            assert span - 1e-9 <= hi <= span + PERIOD + 1e-9, name   # estimates: one tick ahead
            assert ax.get_xlim() == pytest.approx((0.0, span)), name
            assert "[" in ax.get_ylabel() and ax.get_ylabel().endswith("]"), name
        assert fig.axes[-1].get_xlabel() == "time from the run's start [s]"
        title = fig.axes[0].get_title()
        assert "computed_torque" in title and "observer bondgraph" in title and "demanding profile" in title
        assert "1000 Hz" in title and ("lockstep" if lockstep else "real time") in title
    for ax in figures["voltages.png"].axes:
        applied, commanded = _x_range(ax, "applied"), _x_range(ax, "commanded")
        assert applied == pytest.approx((0.0, span)) and commanded == pytest.approx((0.0, span))
        texts = [t.get_text() for t in ax.get_legend().get_texts()] if ax.get_legend() else None
        assert texts is None or "±v_max = ±24 V" in texts
    assert "±v_max = ±24 V" in [t.get_text() for t in figures["voltages.png"].axes[0].get_legend().get_texts()]
    # tracking error: set point − measured, on the samples
    err = figures["tracking_error.png"].axes[0].get_lines()[0].get_ydata()
    np.testing.assert_allclose(err, run["q_ref"][:, 0] - run["q"][:, 0], atol=1e-12)


def test_summary_states_the_configuration(tmp_path):
    """Not "Configuration: .": the run's line and each node's own parameters."""
    from dd2lm_control.report import write_report
    write_stack_bag(tmp_path / "bag", ticks=50)
    write_report(arm_record_from_bag(tmp_path / "bag"), tmp_path / "out", v_max=24.0)
    md = (tmp_path / "out" / "summary.md").read_text()
    assert ("computed_torque (bondgraph), observer bondgraph (rk4, poles -40), demanding profile "
            "(amplitude 0.6, ramp 1.2), 1000 Hz, lockstep.") in md
    assert "`/dd2lm/dd2lm_controller`: controller = computed_torque, model_backend = bondgraph" in md
    assert "computed_torque.kp = [25, 25]" in md and "poles = [-40, -40, -40, -40]" in md
    assert "Every node ran with the same arm parameters (4 values)." in md


def test_offline_plots_share_the_time_axis_and_label_the_limits(tmp_path, figures, model):
    """dd2lm simulate's plots: applied and commanded voltage on one axis, ±v_max in the legend."""
    from dd2lm_control.experiments import ScenarioOptions, run_scenario
    run_scenario("test2-smooth-measured", model, ScenarioOptions(duration=0.2), tmp_path, write_bag=False)
    volts = [f for n, f in figures.items() if n == "voltages.png"]
    assert volts
    ax = volts[0].axes[0]
    assert _x_range(ax, "applied") == _x_range(ax, "commanded") == pytest.approx((0.0, 0.2))
    assert "±v_max = ±24 V" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert "tracking_error.png" in figures and "independent_joint" in ax.get_title()


def test_arm_points():
    from dd2lm_control.animation import arm_points
    np.testing.assert_allclose(arm_points(np.array([0.0, 0.0]), 0.34, 0.355), [[0, 0], [0.34, 0], [0.695, 0]])
    # joint 2 relative to link 1: link 1 up, link 2 turned back to the x direction
    np.testing.assert_allclose(arm_points(np.array([np.pi / 2, -np.pi / 2]), 0.34, 0.355),
                               [[0, 0], [0, 0.34], [0.355, 0.34]], atol=1e-12)


def test_animate_writes_one_frame_per_tick_of_the_gif_clock(tmp_path, capsys):
    from PIL import Image
    write_stack_bag(tmp_path / "bag", ticks=401, records=None)      # 0.4 s
    assert main(["animate", str(tmp_path / "bag"), "--out", str(tmp_path / "arm.gif"), "--fps", "20"]) == 0
    assert "9 frames at 20 fps, 0.40 s, links 0.34 m and 0.355 m" in capsys.readouterr().out
    gif = Image.open(tmp_path / "arm.gif")
    assert gif.n_frames == 9 and gif.info["duration"] == 50          # ms per frame: real time
    with pytest.raises(SystemExit):
        main(["animate", str(tmp_path / "bag"), "--fps", "x"])
    assert main(["animate", str(tmp_path / "bag"), "--fps", "0"]) == 2
    assert "--fps 0.0 is out of range" in capsys.readouterr().err


def test_animation_frames_are_the_recorded_arm(tmp_path):
    """Frame k draws the joint state at k/fps s: link 1 at θ1, link 2 at θ1 + θ2; the ghost
    is the set point."""
    from dd2lm_control.animation import arm_frames
    run = write_stack_bag(tmp_path / "bag", ticks=401)
    times, arm, ghost = arm_frames(arm_record_from_bag(tmp_path / "bag"), (0.34, 0.355), fps=20)
    np.testing.assert_allclose(times, np.arange(9) * 0.05)
    k = np.rint(times / PERIOD).astype(int)                         # the sample at each frame
    for q, points in ((run["q"][k], arm), (run["q_ref"][k], ghost)):
        tip = np.column_stack([0.34 * np.cos(q[:, 0]) + 0.355 * np.cos(q.sum(axis=1)),
                               0.34 * np.sin(q[:, 0]) + 0.355 * np.sin(q.sum(axis=1))])
        np.testing.assert_allclose(points[:, 2], tip, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(points[:, 1], axis=1), 0.34)
