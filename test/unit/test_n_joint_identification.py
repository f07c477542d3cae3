"""Identification of any joint j of an n-joint record: joint 3 of a 3-link arm's bag, its motor
constants from the model file's motor law; validation reads every joint of the bag."""
import json

import numpy as np
import pytest
from joint_sim import Joint, simulate, write_bag
from three_link import MODEL_FILE, three_link_params

from dd2lm.cli.main import main
from dd2lm_control.identification import (
    IdentificationError,
    identify,
    model_motor_constants,
    motor_constants,
    record_from_bag,
)

# the 3-link arm's third joint: motor k2 = 0.02 N·m/A, ra = 8 Ω; link 3 about its joint
# (J3 + m3·cx3², config/models/three_link.yaml); stiction 0.004 N·m, no viscous slope
JOINT3 = Joint(I=7.2e-5 + 0.06 * 0.06 ** 2, B=0.0, f1=0.004, f2=0.004, k2=0.02, ra=8.0)


@pytest.fixture(scope="module")
def bag3(tmp_path_factory):
    path = tmp_path_factory.mktemp("ident3") / "joint3"
    write_bag(path, simulate(JOINT3, seed=7, kp=13.0, kd=3.0), joint=3, n_joints=3)
    return path


def test_motor_constants_of_joint_3_from_the_model_file():
    m = model_motor_constants(MODEL_FILE, 3, three_link_params())
    assert (m.k2, m.k3) == pytest.approx((0.02, 0.02), rel=1e-12) and m.ra == pytest.approx(8.0, rel=1e-12)
    assert model_motor_constants(MODEL_FILE, 1, three_link_params()).ra == pytest.approx(3.4, rel=1e-12)
    with pytest.raises(IdentificationError, match=r"joint 4 is out of range: must be 1\.\.3"):
        model_motor_constants(MODEL_FILE, 4, three_link_params())
    with pytest.raises(IdentificationError, match="joint 3 is out of range: must be 1 or 2"):
        from dd2lm_sim.params import load_params
        motor_constants(load_params(), 3)


def test_svf_and_svd_on_joint_3_of_a_3_joint_record(bag3):
    record = record_from_bag(bag3, 3)
    motor = model_motor_constants(MODEL_FILE, 3, three_link_params())
    for method in ("svf", "svd"):
        r = identify(record, motor, method)
        assert r.joint == 3
        assert r.I == pytest.approx(JOINT3.I, rel=0.05)
        assert r.f1 == pytest.approx(JOINT3.f1, rel=0.2) and r.f2 == pytest.approx(JOINT3.f2, rel=0.2)


def test_cli_identify_joint_3_with_the_model(bag3, capsys):
    code = main(["identify", str(bag3), "--joint", "3", "--model", str(MODEL_FILE), "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    result = json.loads(out.out)
    assert (result["k2"], result["ra"]) == pytest.approx((0.02, 8.0), rel=1e-12)
    assert result["I"] == pytest.approx(JOINT3.I, rel=0.05)
    assert np.isfinite(result["B"])


def test_validation_reads_every_joint_of_a_3_joint_bag(bag3):
    from dd2lm_control.validation.arm_record import arm_record_from_bag
    rec = arm_record_from_bag(bag3)
    assert rec.q.shape[1] == rec.v.shape[1] == rec.u.shape[1] == rec.q_ref.shape[1] == 3
    assert np.abs(rec.q[:, 2]).max() > 0.5 and np.all(rec.q[:, :2] == 0.0)   # joint 3 moved alone
