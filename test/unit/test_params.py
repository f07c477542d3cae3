"""The parameter loader: thesis defaults and every rejection path."""
import textwrap

import pytest
import yaml

from dd2lm_sim.params import DEFAULT_PARAMS_FILE, ParamError, load_params, parse_overrides


def test_thesis_defaults_load(params):
    a, m, f = params.arm, params.motor, params.friction
    assert (a.l1, a.l2, a.m1, a.m2, a.mm) == (0.34, 0.355, 0.360, 0.33, 0.56)
    assert m.k2 == (0.23, 0.044) and m.ra == (3.4, 5.0) and m.la == (4.0e-3, 1.3e-3)
    assert f.b == (0.03, 0.01)
    assert (f.B_1, f.f1_1, f.f2_1, f.B_2, f.f1_2, f.f2_2) == (0.005, 0.04, 0.055, 0.0, 0.015, 0.015)
    assert params.sensors.tach_gain == (0.1337, 0.0286)
    assert params.sensors.pot_gain == (2.618, 2.618)
    assert params.daq.adc_range == (10.0, 2.5) and params.daq.adc_bits == 12
    amp = params.amplifier
    assert (amp.v_max, amp.i_cont, amp.i_peak) == (24.0, 2.0, 10.0)


def write(tmp_path, mutate):
    doc = yaml.safe_load(DEFAULT_PARAMS_FILE.read_text())
    mutate(doc["/**"]["ros__parameters"])
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize("mutate, expected", [
    (lambda p: p["arm"].pop("m2"), r"parameter 'arm.m2' is missing: must be a number in \(0, 1000\] kg"),
    (lambda p: p["arm"].update(m1=-0.1), r"parameter 'arm.m1' = -0.1 is invalid \(out of range\): must be a number in \(0, "),
    (lambda p: p["motor"].update(ra_1=0.0),
     r"p.yaml: parameter 'motor.ra_1' = 0.0 is invalid \(out of range\): must be a number in \(0, 10000\] ohm "
     r"\(motor 1 armature resistance\)"),
    (lambda p: p["motor"].update(k2_2="fast"), r"parameter 'motor.k2_2' = 'fast' is invalid \(wrong type\)"),
    (lambda p: p["arm"].update(rotor_inertia=1), r"'arm.rotor_inertia' = 1 is invalid \(wrong type\): must be true or false"),
    (lambda p: p["daq"].update(adc_bits=12.5), r"'daq.adc_bits' = 12.5 is invalid \(not an integer\): must be an integer in \[1, 32\] bit"),
    (lambda p: p["friction"].update(b1=float("nan")), r"'friction.b1' = nan is invalid \(not finite\)"),
    (lambda p: p["friction"].update(bb=1.0), r"unknown parameter 'friction.bb'; known: friction.b \(or friction.b1, \.\.\.\), "),
    (lambda p: p.pop("sensors"), r"missing parameter group 'sensors'"),
])
def test_rejections_name_the_key_and_range(tmp_path, mutate, expected):
    with pytest.raises(ParamError, match=expected):
        load_params(write(tmp_path, mutate))


def test_integer_accepted_for_a_double(tmp_path):
    params = load_params(write(tmp_path, lambda p: p["amplifier"].update(v_max=24)))
    assert params.amplifier.v_max == 24.0 and isinstance(params.amplifier.v_max, float)


def test_node_block_refines_wildcard(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(DEFAULT_PARAMS_FILE.read_text() + textwrap.dedent("""
        dd2lm_hw_node:
          ros__parameters:
            friction: {b1: 0.5}
        """))
    assert load_params(path).friction.b1 == 0.5


def test_bad_files(tmp_path):
    (tmp_path / "bad.yaml").write_text("/**: [1, 2\n")
    with pytest.raises(ParamError, match="invalid YAML"):
        load_params(tmp_path / "bad.yaml")
    (tmp_path / "flat.yaml").write_text("arm: {l1: 1}\n")
    with pytest.raises(ParamError, match="no ros__parameters"):
        load_params(tmp_path / "flat.yaml")
    with pytest.raises(ParamError, match="cannot read parameter file"):
        load_params(tmp_path / "absent.yaml")


def test_overrides(params):
    p = load_params(overrides=["b1=0", "motor.ra_2=3.5", "rotor_inertia=true"])
    assert p.friction.b1 == 0.0 and p.motor.ra_2 == 3.5 and p.arm.rotor_inertia
    assert params.friction.b1 == 0.03, "overrides must not change the original"
    with pytest.raises(ParamError, match="unknown parameter 'nope'"):
        load_params(overrides=["nope=1"])
    with pytest.raises(ParamError, match="KEY=VALUE"):
        parse_overrides(["b1"])
    with pytest.raises(ParamError, match=r"override: parameter 'arm.l1' = -1 is invalid \(out of range\)"):
        load_params(overrides={"l1": -1})
    with pytest.raises(ParamError, match="unknown parameter group 'motors'"):
        load_params(overrides=["motors.k2_1=1"])
