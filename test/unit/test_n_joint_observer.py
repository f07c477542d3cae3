"""The bond-graph observer of an arm of three joints (config/models/three_link.yaml): outputs
per joint, pole placement on its linearisation, the error decaying at the designed rate and
converging on the nonlinear generated forward model."""
import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from dd2lm_control.observer import (Observer, default_outputs, design_gain, measured_output, observer_form,
                                    parse_outputs)
from dd2lm_sim.bondgraph.numeric import JointMap, load_form
from dd2lm_sim.signals import JointState
from three_link import MODEL_FILE, three_link_params

POLES = (-6.0, -7.0, -8.0, -9.0, -10.0, -11.0)


@pytest.fixture(scope="module")
def form3():
    return observer_form(three_link_params(), model_file=MODEL_FILE)


def test_outputs_are_named_per_joint():
    q, v = [0.1, 0.2, 0.3], [1.0, 2.0, 4.0]
    assert [measured_output(o)(q, v) for o in ("th3", "w2", "wa1", "wa3")] == [0.3, 2.0, 1.0, 7.0]
    assert parse_outputs("th1, dth3,wa2") == ("th1", "w3", "wa2")
    assert default_outputs(2) == ("th1", "th2", "w1") and default_outputs(3) == ("th1", "th2", "th3")
    with pytest.raises(ValueError, match="observer output 'x3'"):
        measured_output("x3")


def test_pole_placement_on_the_3_link_linearisation(form3):
    assert form3.n_joints == 3 and len(form3.state_names) == 6
    gain = design_gain(form3, POLES, ("th1", "th2", "th3"))
    np.testing.assert_allclose(np.sort(gain.achieved.real), sorted(POLES), rtol=1e-8)
    assert gain.T.shape == (6, 3)
    every = design_gain(form3, -10.0, ("th1", "th2", "th3", "wa2"))      # one pole for all six states
    np.testing.assert_allclose(every.achieved, -10.0, rtol=1e-3)
    assert np.allclose(every.requested, -10.0) and len(every.requested) == 6
    with pytest.raises(ValueError, match="do not make the linearised model observable"):
        design_gain(form3, POLES, ("th1", "th3"))         # at rest θ2 moves nothing that is measured
    with pytest.raises(ValueError, match="poles: 4 given, the observer has 6 states"):
        design_gain(form3, (-1, -2, -3, -4), ("th1", "th2", "th3"))
    with pytest.raises(ValueError, match=r"outputs \['th4'\] are not outputs of the observer form"):
        design_gain(form3, POLES, ("th1", "th2", "th4"))


def test_small_error_decays_at_the_designed_poles(form3):
    """Arm at rest, estimate off by a small x̂ − x (1e-4 rad, 1e-4 rad/s): the observer's error
    follows expm((E⁻¹A − L·C)·t)·e0, the design's linear error dynamics, to 1 % of e0."""
    obs = Observer(form3, POLES, ("th1", "th2", "th3"), integrator="rk4")
    obs.reset([1e-4, -2e-4, 1e-4], [2e-4, -1e-4, 1e-4])
    e0 = obs.x.copy()                                          # [N·m·s] momenta, then [rad] angles
    lin = form3.linearize(np.zeros(6), np.zeros(3))
    closed = np.linalg.solve(lin["E"], lin["A"]) - obs.gain.L @ lin["C"][list(obs.gain.output_index)]
    rest, u = JointState(np.zeros(3), np.zeros(3)), np.zeros(3)
    for k in range(1, 801):
        obs.update(1e-3, rest, u)
        if k % 200 == 0:
            np.testing.assert_allclose(obs.x, expm(closed * k * 1e-3) @ e0, atol=1e-2 * np.abs(e0).max())
    assert np.abs(obs.x).max() < 0.05 * np.abs(e0).max()         # slowest pole −6: e^(−4.8) and its modes


def test_observer_converges_on_the_nonlinear_3_link_arm(form3):
    """The 3-link arm of the generated forward model (solve_ivp) driven by motor volts; the
    observer, fed the three angles and started 0.2 rad and 0.5 rad/s off, converges to within
    what the arm moves in one sample (its measurement is held over the sample)."""
    fwd = load_form("forward", three_link_params(), MODEL_FILE)
    joints = JointMap(fwd)

    def volts(t):
        return np.array([3.0 * np.sin(3 * t), 1.0 * np.cos(5 * t), 0.3 * np.sin(7 * t)])

    dt, steps = 1e-3, 2000
    t = np.arange(steps + 1) * dt
    x0 = joints.state([0.3, -0.5, 0.2], [0.0, 0.0, 0.0])
    truth = solve_ivp(lambda s, x: fwd.xdot(x, volts(s)), (0.0, t[-1]), x0, t_eval=t,
                      rtol=1e-10, atol=1e-12, method="DOP853").y.T
    obs = Observer(form3, POLES, ("th1", "th2", "th3"), integrator="rk4")
    obs.reset([0.5, -0.3, 0.0], [0.5, -0.5, 0.5])
    errors, speeds = [], []
    for k in range(steps):
        q, v = joints.joint(truth[k])
        speeds.append(v)
        est = obs.estimate()
        errors.append(np.r_[est.q - q, est.v - v])
        obs.update(dt, JointState(q, v), volts(t[k] + 0.5 * dt))   # the sample's mean voltage
    errors, speeds = np.abs(np.array(errors)), np.array(speeds)
    assert errors[0].max() > 0.19 and errors[0, 3:].max() > 0.45      # started far off
    per_sample = np.abs(speeds).max() * dt                            # [rad] one sample's motion
    accel = np.abs(np.diff(speeds, axis=0)).max()                     # [rad/s] one sample's change
    assert np.abs(truth[:, 3:] - truth[0, 3:]).max() > 0.3            # the arm moves
    assert errors[-200:, :3].max() < 0.5 * per_sample                 # the last 0.2 s: half a sample
    assert errors[-200:, 3:].max() < accel


def test_observer_gains_linearize_and_derive_take_the_model(capsys):
    from dd2lm.cli.main import main
    assert main(["observer-gains", "--model", str(MODEL_FILE), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["outputs"] == ["th1", "th2", "th3"] and np.array(out["T"]).shape == (6, 3)
    assert out["requested_poles"] == [-10.0] * 6                      # one pole per state by default
    np.testing.assert_allclose(out["achieved_poles"], -10.0, rtol=1e-4)
    assert main(["observer-gains", "--model", str(MODEL_FILE), "--at", "0,0,0,0", "--json"]) == 2
    assert "--at '0,0,0,0' must be 6 finite numbers h1,h2,h3,th1,th2,th3" in capsys.readouterr().err
    for command in (["linearize", "--at", "q1=0"], ["derive"]):     # --model or MODEL, once
        assert main([command[0], "dd2lm.yaml", "--model", str(MODEL_FILE), *command[1:]]) == 2
        assert f"MODEL dd2lm.yaml and --model {MODEL_FILE}: give the model file once" in capsys.readouterr().err
