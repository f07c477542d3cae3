"""``dd2lm plant``: the simulated arm open loop from a CSV of voltages."""

import numpy as np
import pytest
from cli_run import csv_table, run_cli

from dd2lm_sim.arm_model import build_arm_model
from dd2lm_sim.params import load_params
from dd2lm_sim.plant import Plant


def voltages(n=200, dt=1e-3):
    t = np.arange(n) * dt
    rows = "\n".join(f"{float(a)!r},{float(3 * np.sin(20 * a))!r},{-1.0 if a < 0.1 else 2.0}"
                     for a in t)
    return "t,u1,u2\n" + rows + "\n", t


def test_matches_a_direct_plant_run(capsys, monkeypatch):
    text, t = voltages()
    code, out, err = run_cli(["plant", "-", "--friction", "stiction,viscous", "--q0", "0.2,-0.1"],
                         text, capsys, monkeypatch)
    assert code == 0, err
    header, data = csv_table(out)
    assert header[:9] == ["t", "q1", "q2", "v1", "v2", "i1", "i2", "ua1", "ua2"]
    plant = Plant(build_arm_model(load_params()), friction=("stiction", "viscous"))
    plant.reset(q=(0.2, -0.1))
    for k in range(len(t) - 1):
        plant.step(t[k + 1] - t[k], (3 * np.sin(20 * t[k]), -1.0 if t[k] < 0.1 else 2.0))
    np.testing.assert_allclose(data[-1, 1:5], np.r_[plant.q, plant.v], rtol=0, atol=1e-12)
    np.testing.assert_allclose(data[:, 0], t)


def test_sensors_are_seeded(capsys, monkeypatch):
    text, _ = voltages(50)
    outs = [run_cli(["plant", "-", "--sensors", "--seed", str(s)], text, capsys, monkeypatch)[1]
            for s in (1, 1, 2)]
    assert outs[0] == outs[1] != outs[2]
    header, data = csv_table(outs[0])
    assert header[-6:] == ["pot1", "tach1", "pot2", "tach2", "vmon1", "vmon2"]


@pytest.mark.parametrize("text, argv, message", [
    ("t,u1,u2\n0,1,1\n0.001,1,1\n0.001,1,1\n", [], "row 4, column 't': time must increase"),
    ("t,u1\n0,1\n", [], "missing column 'u2'"),
    ("t,u1,u2\n0,1,1\n0.001,1,1\n", ["--friction", "sticky"], "friction model 'sticky'"),
    ("t,u1,u2\n0,1,1\n0.001,1,1\n", ["--set", "v_max=-1"], "parameter 'amplifier.v_max' = -1 is invalid (out of range)"),
])
def test_errors_name_the_problem(capsys, monkeypatch, text, argv, message):
    code, out, err = run_cli(["plant", "-", *argv], text, capsys, monkeypatch)
    assert code == 2 and message in err and out == ""


def test_three_link_model_runs_with_its_parameters(capsys, monkeypatch):
    from dd2lm_sim.paths import config_dir

    model, params = config_dir() / "models" / "three_link.yaml", config_dir() / "three_link.yaml"
    text = "t,u1,u2,u3\n0,2,1,0.5\n0.01,2,1,0.5\n0.02,-1,0,0\n"
    argv = ["plant", "-", "--model", str(model), "--params", str(params), "--q0", "0.1,0.2,0.3"]
    code, out, err = run_cli(argv + ["--sensors", "--no-noise"], text, capsys, monkeypatch)
    assert code == 0, err
    header, data = csv_table(out)
    assert header[:7] == ["t", "q1", "q2", "q3", "v1", "v2", "v3"] and header[13:16] == ["stuck1", "stuck2", "stuck3"]
    assert header[-3:] == ["vmon1", "vmon2", "vmon3"] and data.shape == (3, 16 + 9)
    plant = Plant(build_arm_model(load_params(params), model_file=model), friction="stiction")
    plant.reset(q=(0.1, 0.2, 0.3))
    code, out, err = run_cli(argv, text, capsys, monkeypatch)
    for u in ((2.0, 1.0, 0.5), (2.0, 1.0, 0.5)):
        plant.step(0.01, u)
    np.testing.assert_allclose(csv_table(out)[1][-1, 1:7], np.r_[plant.q, plant.v], rtol=0, atol=1e-12)
    code, out, err = run_cli(["plant", "-", "--model", str(model)], text, capsys, monkeypatch)
    assert code == 2 and "has 3 joints (joint1, joint2, joint3) but the parameters have 2" in err
