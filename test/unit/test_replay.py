"""``dd2lm replay-observer``: the observer over a recorded run (figure 5.8)."""
import json

import numpy as np
import pytest
from arm_run import simulate_arm, write_arm_bag

from dd2lm.cli.main import main
from dd2lm_control import interface


@pytest.fixture(scope="module")
def noisy_run(tmp_path_factory):
    from dd2lm_sim.params import load_params
    params = load_params()
    t, q, v, u = simulate_arm(params, duration=3.0)
    rng = np.random.default_rng(7)
    v_meas = v + rng.standard_normal(v.shape) * [0.05, 0.5]      # the thesis's poor second tachometer
    q_meas = q + rng.standard_normal(q.shape) * 0.002
    path = tmp_path_factory.mktemp("replay") / "run"
    write_arm_bag(path, t, q_meas, v_meas, u)
    return path, t, v


def test_observer_filters_the_second_tachometer(noisy_run, tmp_path, capsys):
    from dd2lm_control.bag import read_topics
    path, t, v_true = noisy_run
    out = tmp_path / "out"
    code = main(["replay-observer", str(path), "--poles=-10,-10,-10,-10",
                 "--poles=-20,-20,-20,-20", "--out", str(out), "--json"])
    text = capsys.readouterr()
    assert code == 0, text.err
    report = json.loads(text.out)
    assert len(report["replays"]) == 2
    bag = report["replays"][0]["bag"]
    obs = read_topics(bag, [interface.OBSERVED_JOINT_STATES])[interface.OBSERVED_JOINT_STATES].values["velocity"]
    err_obs = np.sqrt(np.mean((obs[20:, 1] - v_true[20:, 1]) ** 2))
    assert err_obs < 0.1                   # against 0.5 rad/s of tachometer noise
    assert report["replays"][0]["rms_v_obs_minus_measured"][1] > 0.4
    assert (out / "observer_poles.png").exists() and (out / "metrics.json").exists()


def test_fast_poles_fail_at_the_thesis_rate(noisy_run, params):
    """Figure 5.11: at 34 Hz with Euler, poles at -40 track the noise; -20 is the better choice."""
    from dd2lm_control.observer import Observer, observer_form
    from dd2lm_control.replay import replay_observer
    from dd2lm_control.validation import arm_record_from_bag
    path, t, v_true = noisy_run
    rec = arm_record_from_bag(path)
    err = {}
    for pole in (-20.0, -40.0):
        r = replay_observer(rec, Observer(observer_form(params), poles=(pole,) * 4), rate=34.0)
        truth = np.interp(r.t, t, v_true[:, 1])
        err[pole] = np.sqrt(np.mean((r.v_obs[5:, 1] - truth[5:]) ** 2))
    assert err[-40.0] > 1.5 * err[-20.0]


def test_slow_rate_and_rk4(noisy_run, capsys):
    path, _, _ = noisy_run
    assert main(["replay-observer", str(path), "--form", "appendix-b", "--rate", "34",
                 "--integrator", "rk4", "--poles=-20,-20,-20,-20"]) == 0
    assert "34 Hz" in capsys.readouterr().out
    assert main(["replay-observer", str(path), "--form", "appendix-b", "--poles=-10,-10"]) == 2
    assert "poles" in capsys.readouterr().err
