"""Per-joint parameters: lists for n joints, the DD2lm's names, per-joint blocks, overrides and
the errors that name the key, the joint and the counts."""
import textwrap

import pytest
import yaml

from dd2lm_sim import schema
from dd2lm_sim.params import ParamError, load_params
from dd2lm_sim.paths import config_dir

THREE = config_dir() / "three_link.yaml"


def test_three_link_file_gives_three_values_per_joint_key():
    p = load_params(THREE)
    assert p.n_joints == 3
    assert p.motor.k2 == (0.23, 0.044, 0.02) and p.motor.ra == (3.4, 5.0, 8.0)
    assert p.sensors.tach_segments == (13, 7, 7) and all(isinstance(n, int) for n in p.sensors.tach_segments)
    assert p.amplifier.v_max == 24.0 and p.amplifier.i_peak == (10.0, 10.0, 3.0)
    # the DD2lm's names read one joint of the lists
    assert (p.motor.k2_3, p.friction.b3, p.friction.f1_3, p.daq.adc_range_3) == (0.02, 0.002, 0.004, 2.5)
    with pytest.raises(AttributeError, match="joint 4, but 'k2' has 3 values"):
        p.motor.k2_4


def test_dd2lm_names_and_lists_read_the_same_values(params, tmp_path):
    doc = yaml.safe_load((config_dir() / "dd2lm.yaml").read_text())
    block = doc["/**"]["ros__parameters"]
    for group in ("motor", "friction", "sensors", "daq"):
        lists = {}
        for key in list(block[group]):
            hit = schema.alias(type(getattr(params, group)), key)
            if hit is not None:
                lists.setdefault(hit[0].name, {})[hit[1]] = block[group].pop(key)
        block[group].update({k: [v[j] for j in sorted(v)] for k, v in lists.items()})
    path = tmp_path / "lists.yaml"
    path.write_text(yaml.safe_dump(doc))
    assert load_params(path) == params
    assert params.n_joints == 2 and params.motor.k2 == (0.23, 0.044)


def test_per_joint_blocks_and_overrides_set_one_joint(tmp_path):
    path = tmp_path / "blocks.yaml"
    path.write_text(THREE.read_text() + textwrap.dedent("""
        /dd2lm/dd2lm_hw:
          ros__parameters:
            motor:
              joint3: {ra: 9.0}
            friction: {f2_2: 0.02}
        """))
    p = load_params(path)
    assert p.motor.ra == (3.4, 5.0, 9.0) and p.friction.f2 == (0.055, 0.02, 0.004)
    q = load_params(THREE, ["k2_3=0.03", "friction.b=[0, 0, 0]", "motor.joint1.la=0.005"])
    assert q.motor.k2 == (0.23, 0.044, 0.03) and q.friction.b == (0.0, 0.0, 0.0)
    assert q.motor.la[0] == 0.005
    # an overlay's whole list replaces the base's joint-by-joint values
    overlay = tmp_path / "overlay.yaml"
    overlay.write_text("/**:\n  ros__parameters:\n    friction: {b: [0.1, 0.2]}\n")
    assert load_params([config_dir() / "dd2lm.yaml", overlay]).friction.b == (0.1, 0.2)


@pytest.mark.parametrize("overrides, expected", [
    (["motor.ra=[3.4, 5.0, -8.0]"],
     r"override: parameter 'motor.ra' joint 3 = -8.0 is invalid \(out of range\): must be a number in "
     r"\(0, 10000\] ohm \(motor armature resistance, one per joint\)"),
    (["ra_2=0"], r"parameter 'motor.ra_2' = 0 is invalid \(out of range\): must be a number in \(0, 10000\] "
                 r"ohm \(motor 2 armature resistance\)"),
    (["k2_4=0.1"], r"parameter 'motor.k2_4' names joint 4, but 'motor.k2' has 3 values"),
    (["motor.k2=[0.2, 0.1]"], r"parameter 'motor.ra' has 3 values but 'motor.k2' has 2: each per-joint"),
    (["i_peak=[10, 3]"], r"parameter 'amplifier.i_peak' has 2 values but 'motor.k2' has 3"),
    (["tach_segments=[13, 7.5, 7]"], r"'sensors.tach_segments' joint 2 = 7.5 is invalid \(not an integer\)"),
])
def test_errors_name_the_key_the_joint_and_the_range(overrides, expected):
    with pytest.raises(ParamError, match=expected):
        load_params(THREE, overrides)


def test_a_missing_joint_is_named(tmp_path):
    path = tmp_path / "gap.yaml"
    path.write_text((config_dir() / "dd2lm.yaml").read_text().replace("k2_2: 0.044", "k2_3: 0.044"))
    with pytest.raises(ParamError, match=r"parameter 'motor.k2_2' is missing: must be a number in \(0, 100\]"):
        load_params(path)


def test_a_recorded_three_link_arm_applies_over_the_dd2lm_file():
    """What a bag's config holds (every per-joint value joint by joint) gives the 3-link arm
    again over config/dd2lm.yaml, as ``dd2lm report``-style tools load it."""
    three = load_params(THREE)
    recorded = {k: v for k, v in schema.values(three).items() if not k.startswith("arm.")}
    assert "motor.k2_3" in recorded
    assert load_params(None, recorded) == three
