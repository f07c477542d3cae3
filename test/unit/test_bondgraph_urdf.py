"""`dd2lm bondgraph from-urdf`: planar URDFs as bond graphs, against Pinocchio on the same URDF
(its own parser and RNEA/ABA), and every refusal (exit 2, the joint named, no file written)."""
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from cli_run import run_cli
from lambdified import lambdify

from dd2lm_sim.bondgraph import model_from_dict
from dd2lm_sim.bondgraph.forms import forward_form, inverse_form, motor_law
from dd2lm_sim.bondgraph.numeric import JointMap
from dd2lm_sim.bondgraph.urdf_import import UrdfError, model_from_urdf, motors_from_data

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "test" / "data" / "urdf"
THREE_LINK = ROOT / "config" / "models" / "three_link"
PIN_GRAVITY = 9.81          # Pinocchio's default, along -z: from-urdf's default too


def pinocchio_of(path):
    model = pin.buildModelFromXML(Path(path).read_text())
    return model, model.createData()


def pin_q(model, q):
    """Pinocchio's configuration for joint angles q: a continuous joint is (cos q, sin q)."""
    out = []
    for joint, angle in zip(model.joints[1:], q):
        out += [math.cos(angle), math.sin(angle)] if joint.nq == 2 else [angle]
    return np.array(out)


def lambdified_forms(data):
    model = model_from_dict(data, "imported")
    fwd, inv = lambdify(forward_form(model)), lambdify(inverse_form(model))
    values = {k: float(v) for k, v in model.parameters.items()}
    pf, pi = fwd.params(values), inv.params(values)
    return model, fwd, pf, inv, pi, JointMap(fwd.bind(pf))


@pytest.mark.parametrize("name", ["vertical_double_pendulum", "horizontal_three_link",
                                  "tilted_continuous", "centres_on_axes"])
def test_imported_forward_is_aba_and_inverse_is_rnea(name, rng):
    path = DATA / f"{name}.urdf"
    _, fwd, pf, inv, pi, joints = lambdified_forms(model_from_urdf(path))
    pm, pd = pinocchio_of(path)
    n = pm.nv
    for _ in range(5):
        q, v = rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n)
        tau, a = rng.uniform(-5, 5, n), rng.uniform(-20, 20, n)
        x = joints.state(q, v)
        np.testing.assert_allclose(joints.joint(x)[1], v, atol=1e-12)
        np.testing.assert_allclose(fwd.joint_acceleration(x, tau, pf), pin.aba(pm, pd, pin_q(pm, q), v, tau),
                                   rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(inv.y(np.r_[q, v], a, pi), pin.rnea(pm, pd, pin_q(pm, q), v, a),
                                   rtol=1e-9, atol=1e-9)


def test_gravity_in_the_plane_fixed_links_merged_and_a_reversed_axis():
    vertical = model_from_urdf(DATA / "vertical_double_pendulum.urdf")
    assert vertical["parameters"]["g"] == PIN_GRAVITY                 # x-z plane: all of it
    horizontal = model_from_urdf(DATA / "horizontal_three_link.urdf")
    assert "g" not in horizontal["parameters"] and not any(
        e.get("effort") for e in horizontal["elements"].values())     # axes along gravity: none
    assert horizontal["parameters"]["m3"] == pytest.approx(0.5 + 0.3)  # tool merged into link 3
    tilted = model_from_urdf(DATA / "tilted_continuous.urdf")
    # plane normal tilted 60 degrees from vertical: g*sin(60 deg) lies in the plane
    assert tilted["parameters"]["g"] == pytest.approx(PIN_GRAVITY * math.sin(math.pi / 3), rel=1e-12)
    # the wrist's frame is rolled by pi: its axis points against the others, a TF of -1 flips it
    assert tilted["elements"]["sg3"] == {"type": "TF", "modulus": -1}
    assert [j["name"] for j in tilted["joints"]] == ["base_joint", "elbow", "wrist_roll"]


def test_hanging_pendulum_static_torque_is_the_weight_moment():
    """Hanging at zero, each joint holds m2·g times link 2's centre's horizontal offset, 0.02 m
    (by hand from the URDF: the centre sits at (0.02, 0.01, −0.18) in link 2's frame, link 1's
    on the vertical): τ = dV/dq = −0.02·m2·g for both joints."""
    _, _, _, inv, pi, _ = lambdified_forms(model_from_urdf(DATA / "vertical_double_pendulum.urdf"))
    tau = inv.y(np.r_[0.0, 0.0, 0, 0], np.zeros(2), pi)   # hanging straight down
    np.testing.assert_allclose(tau, [0.7 * PIN_GRAVITY * -0.02, 0.7 * PIN_GRAVITY * -0.02], atol=1e-12)


def test_three_link_file_is_the_urdf_through_from_urdf():
    shipped = yaml.safe_load(THREE_LINK.with_suffix(".yaml").read_text())
    again = model_from_urdf(THREE_LINK.with_suffix(".urdf"), f"{THREE_LINK}_motors.yaml")
    assert shipped.pop("urdf") == "three_link.urdf"  # from-urdf names its source, for robot_description
    assert shipped == again


def test_three_link_with_motors_against_pinocchio(rng):
    """Forward: volts in, ABA of the motor torque k2/ra·(u − k2·v) − b·v; inverse: RNEA plus
    friction, and the motor law's volts u = ra/k2·τ + k2·v."""
    data = yaml.safe_load(THREE_LINK.with_suffix(".yaml").read_text())
    model, fwd, pf, inv, pi, joints = lambdified_forms(data)
    motors = yaml.safe_load(Path(f"{THREE_LINK}_motors.yaml").read_text())
    k2, ra, b = (np.array([motors[f"joint{i}"][k] for i in (1, 2, 3)]) for k in ("k2", "ra", "b"))
    pm, pd = pinocchio_of(THREE_LINK.with_suffix(".urdf"))
    law = motor_law(model)
    import sympy as sp
    volts = sp.lambdify([list(law.velocities), list(law.torques)],
                        law.input.xreplace({s: model.parameters[s.name] for s in law.input.free_symbols
                                            if s.name in model.parameters}), "numpy")
    for _ in range(5):
        q, v = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-3, 3, 3)
        u, a = rng.uniform(-24, 24, 3), rng.uniform(-20, 20, 3)
        x = joints.state(q, v)
        tau = k2 / ra * (u - k2 * v) - b * v
        np.testing.assert_allclose(fwd.joint_acceleration(x, u, pf), pin.aba(pm, pd, q, v, tau),
                                   rtol=1e-9, atol=1e-9)
        tau_joint = inv.y(np.r_[q, v], a, pi)
        np.testing.assert_allclose(tau_joint, pin.rnea(pm, pd, q, v, a) + b * v, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(np.ravel(volts(v, tau_joint)), ra / k2 * tau_joint + k2 * v, rtol=1e-12)


def test_amplifier_gain_divides_the_motor_volts(rng):
    """u = (ra/k2·τ + k2·w)/gain with an amplifier, ra/k2·τ + k2·w without."""
    import sympy as sp

    from dd2lm_sim.bondgraph.planar_chain import planar_chain
    from dd2lm_sim.bondgraph.urdf_import import read_urdf
    arm = read_urdf(DATA / "vertical_double_pendulum.urdf")
    blocks = motors_from_data({"shoulder": {"k2": 0.2, "ra": 2.0, "gain": 2.5},
                               "elbow": {"k2": 0.05, "ra": 4.0}}, ["shoulder", "elbow"])
    model = model_from_dict(planar_chain(arm.links, gravity=arm.gravity, motors=blocks))
    law = motor_law(model)
    params = sorted(model.parameters)
    volts = sp.lambdify([list(law.velocities), list(law.torques), [sp.Symbol(n) for n in params]],
                        law.input, "numpy")
    w, tau = rng.uniform(-5, 5, 2), rng.uniform(-2, 2, 2)
    expected = [(2.0 / 0.2 * tau[0] + 0.2 * w[0]) / 2.5, 4.0 / 0.05 * tau[1] + 0.05 * w[1]]
    np.testing.assert_allclose(np.ravel(volts(w, tau, [model.parameters[n] for n in params])), expected,
                               rtol=1e-12)
    assert model_from_urdf(DATA / "vertical_double_pendulum.urdf")["joints"][0]["actuator"] == "tau1"


PENDULUM = (DATA / "vertical_double_pendulum.urdf").read_text()


def _edit(old, new):
    assert old in PENDULUM
    return PENDULUM.replace(old, new, 1)


BRANCH = _edit("</robot>", """  <link name="second">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <joint name="side_arm" type="revolute">
    <parent link="upper"/><child link="second"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>""")
FLOATING = _edit("""<link name="base"/>""", """<link name="world"/>
  <joint name="free_base" type="floating"><parent link="world"/><child link="base"/></joint>
  <link name="base"/>""")


@pytest.mark.parametrize("text, message", [
    (_edit('name="elbow" type="revolute"', 'name="elbow" type="prismatic"'),
     "joint 'elbow': a prismatic joint slides"),
    (_edit('<origin xyz="0 0.03 -0.5"/>', '<origin xyz="0 0.03 -0.5" rpy="0.3 0 0"/>'),
     "joint 'elbow': axis (0, 0.955336, 0.29552) (in the root frame, joints at zero) is not parallel "
     "to joint 'shoulder''s axis (0, 1, 0)"),
    (BRANCH, "joint 'side_arm': link 'upper' has moving joints on two branches ('elbow' and 'side_arm')"),
    (FLOATING, "joint 'free_base': a floating joint is a floating base"),
    (_edit('<axis xyz="0 1 0"/>\n    <limit lower="-3.14" upper="3.14" effort="10"',
           '<axis xyz="0 1"/>\n    <limit lower="-3.14" upper="3.14" effort="10"'),
     "joint 'elbow' axis xyz: '0 1' must be 3 finite numbers"),
    (_edit("<child link=\"lower\"/>", "<child link=\"lowr\"/>"),
     "joint 'elbow': child link 'lowr' is not a <link> of the file"),
    (PENDULUM.replace("</robot>", ""), "not well-formed XML"),
    (_edit('<mass value="0.7"/>', '<mass value="-0.7"/>'),
     "link 'lower' inertial mass = -0.7 kg is out of range: must be >= 0 kg"),
])
def test_refusals_name_the_culprit_and_write_nothing(text, message, tmp_path, capsys, monkeypatch):
    urdf, out = tmp_path / "robot.urdf", tmp_path / "robot.yaml"
    urdf.write_text(text)
    code, stdout, err = run_cli(["bondgraph", "from-urdf", str(urdf), "-o", str(out)], "", capsys, monkeypatch)
    assert code == 2 and message in err, err
    assert err.startswith("dd2lm bondgraph: error: ") and stdout == "" and not out.exists()


@pytest.mark.parametrize("motors, message", [
    ({"shoulder": {"k2": 0.2, "ra": 2.0}}, "joint 'elbow': needs a block"),
    ({"shoulder": {"k2": 0.2, "ra": 2.0}, "elbow": {"k2": 0.1, "ra": 0}},
     "joint 'elbow': ra (armature resistance) = 0 is out of range: must be > 0 ohm"),
    ({"shoulder": {"k2": 0.2, "ra": 2.0, "la": 1e-3}, "elbow": {"k2": 0.1, "ra": 1}},
     "joint 'shoulder': la (armature inductance) is not modelled"),
    ({"shoulder": {"k2": 0.2, "ra": 2.0}, "elbow": {"k2": 0.1, "ra": 1}, "wrist": {"k2": 1, "ra": 1}},
     "joint 'wrist' is not a moving joint of the URDF (moving joints: shoulder, elbow)"),
])
def test_bad_motor_file_is_refused(motors, message, tmp_path, capsys, monkeypatch):
    path, out = tmp_path / "motors.yaml", tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(motors))
    code, _, err = run_cli(["bondgraph", "from-urdf", str(DATA / "vertical_double_pendulum.urdf"),
                            "-o", str(out), "--motors", str(path)], "", capsys, monkeypatch)
    assert code == 2 and message in err, err
    assert not out.exists()


def test_a_urdf_where_nothing_moves_is_refused():
    with pytest.raises(UrdfError, match="no revolute or continuous joint"):
        from dd2lm_sim.bondgraph.urdf_import import planar_from_urdf
        planar_from_urdf('<robot name="r"><link name="a"/></robot>')


def _csv(columns, rows):
    return ",".join(columns) + "\n" + "\n".join(",".join(repr(float(x)) for x in row) for row in rows) + "\n"


def test_dynamics_model_three_link_against_pinocchio_and_round_trip(rng, capsys, monkeypatch):
    """`dynamics inverse --model` prints tau1..3 (RNEA + friction) and u1..3; `forward` takes
    u1..3 back to the accelerations."""
    from cli_run import csv_table
    model_file = str(THREE_LINK.with_suffix(".yaml"))
    pm, pd = pinocchio_of(THREE_LINK.with_suffix(".urdf"))
    b = np.array([0.03, 0.01, 0.002])
    states = np.c_[rng.uniform(-3, 3, (4, 3)), rng.uniform(-3, 3, (4, 3)), rng.uniform(-20, 20, (4, 3))]
    cols = [f"{k}{i}" for k in "qva" for i in (1, 2, 3)]
    code, out, err = run_cli(["dynamics", "inverse", "-", "--model", model_file], _csv(cols, states),
                             capsys, monkeypatch)
    assert code == 0, err
    header, inv = csv_table(out)
    assert header == ["tau1", "tau2", "tau3", "u1", "u2", "u3"]
    for s, row in zip(states, inv):
        np.testing.assert_allclose(row[:3], pin.rnea(pm, pd, s[:3], s[3:6], s[6:]) + b * s[3:6],
                                   rtol=1e-9, atol=1e-9)
    fwd_cols = cols[:6] + ["u1", "u2", "u3"]
    code, out, err = run_cli(["dynamics", "forward", "-", "--model", model_file],
                             _csv(fwd_cols, np.c_[states[:, :6], inv[:, 3:]]), capsys, monkeypatch)
    assert code == 0, err
    header, acc = csv_table(out)
    assert header == ["a1", "a2", "a3"]
    np.testing.assert_allclose(acc, states[:, 6:], rtol=1e-9, atol=1e-9)


def test_dynamics_model_with_torque_inputs(tmp_path, rng, capsys, monkeypatch):
    """A model without motors: inverse prints tau1, tau2 only; forward takes them (ABA)."""
    from cli_run import csv_table
    urdf = DATA / "vertical_double_pendulum.urdf"
    model_file = tmp_path / "pendulum.yaml"
    assert run_cli(["bondgraph", "from-urdf", str(urdf), "-o", str(model_file)], "", capsys,
                   monkeypatch)[0] == 0
    pm, pd = pinocchio_of(urdf)
    states = np.c_[rng.uniform(-3, 3, (3, 4)), rng.uniform(-5, 5, (3, 2))]
    code, out, err = run_cli(["dynamics", "inverse", "-", "--model", str(model_file)],
                             _csv(["q1", "q2", "v1", "v2", "a1", "a2"], states), capsys, monkeypatch)
    assert code == 0, err
    header, tau = csv_table(out)
    assert header == ["tau1", "tau2"]
    for s, t in zip(states, tau):
        np.testing.assert_allclose(t, pin.rnea(pm, pd, s[:2], s[2:4], s[4:]), rtol=1e-9, atol=1e-9)
    code, out, err = run_cli(["dynamics", "forward", "-", "--model", str(model_file)],
                             _csv(["q1", "q2", "v1", "v2", "tau1", "tau2"], np.c_[states[:, :4], tau]),
                             capsys, monkeypatch)
    assert code == 0, err
    np.testing.assert_allclose(csv_table(out)[1], states[:, 4:], rtol=1e-9, atol=1e-9)
    code, _, err = run_cli(["dynamics", "inverse", "-", "--model", str(model_file), "--backend",
                            "pinocchio"], "", capsys, monkeypatch)
    assert code == 2 and "--backend pinocchio: not with --model" in err


def test_linearize_three_link_at_rest_is_the_motor_damping(capsys, monkeypatch):
    """At rest E⁻¹A has three zero eigenvalues (the angles) and those of −M⁻¹·D, D the joint
    damping b + k2²/ra (friction plus back-emf through the armature), M from Pinocchio's CRBA."""
    import json
    code, out, err = run_cli(["linearize", str(THREE_LINK.with_suffix(".yaml")), "--at",
                              "q1=0.3,q2=-0.5,q3=1.0,v1=0,v2=0,v3=0", "--json"], "", capsys, monkeypatch)
    assert code == 0, err
    ev = np.array(json.loads(out)["eigenvalues"])
    pm, pd = pinocchio_of(THREE_LINK.with_suffix(".urdf"))
    M = pin.crba(pm, pd, np.array([0.3, -0.5, 1.0]))
    M = np.triu(M) + np.triu(M, 1).T
    D = np.diag([0.03 + 0.23 ** 2 / 3.4, 0.01 + 0.044 ** 2 / 5.0, 0.002 + 0.02 ** 2 / 8.0])
    expected = np.sort(np.r_[np.zeros(3), np.linalg.eigvals(-np.linalg.solve(M, D)).real])
    np.testing.assert_allclose(np.sort(ev[:, 0]), expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ev[:, 1], 0, atol=1e-9)


def test_the_docs_walk_through_runs_and_rebuilds_the_shipped_file(tmp_path):
    """Every line of docs/bondgraph.md's from-urdf walk-through runs (from a directory with the
    repository's config/), and its first command writes config/models/three_link.yaml exactly."""
    import os
    import re
    import subprocess
    import sys
    text = (ROOT / "docs" / "bondgraph.md").read_text()
    (block,) = [b for b in re.findall(r"```sh\n(.*?)```", text, re.S) if "from-urdf config/models" in b]
    (tmp_path / "config").symlink_to(ROOT / "config")
    script = f'set -e\ndd2lm() {{ "{sys.executable}" -m dd2lm.cli.main "$@"; }}\n' + block
    proc = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True, text=True,
                          timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr[-2000:]
    written, shipped = (tmp_path / "three_link.yaml").read_text(), THREE_LINK.with_suffix(".yaml").read_text()
    # the same bytes but for the URDF's name, relative to each file: both the same URDF
    assert written.replace("urdf: config/models/three_link.urdf\n", "urdf: three_link.urdf\n") == shipped
    assert "causality of three_link: 6 states (h1, h2, h3, th1, th2, th3)" in proc.stdout
    assert "tau1,tau2,tau3,u1,u2,u3" in proc.stdout and "eigenvalues of E^-1 A:" in proc.stdout
