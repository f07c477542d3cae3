"""The parameter schema: specs from frozen dataclasses, the one validator, the node schemas."""
from dataclasses import FrozenInstanceError, dataclass

import pytest

from dd2lm_sim import schema
from dd2lm_sim.schema import ParamError, choice, group, number, numbers


@dataclass(frozen=True, kw_only=True)
class Inner:
    gain: float = number("a gain", "V/rad", 0.0, 10.0, lo_open=True, default=1.0)
    pair: tuple = numbers("a pair", "rad", -1.0, 1.0, length=2, default=(0, 0))


@dataclass(frozen=True, kw_only=True)
class Outer:
    mode: str = choice("the mode", {"fast": "quick", "slow": "careful"}, default="fast",
                       read_only=False)
    inner: Inner = group(Inner)
    flat: Inner = group(Inner, flatten=True)
    needed: float = number("no default", "s", 0.0, 1.0)


def test_specs_have_dotted_names_for_groups_and_their_own_for_flattened_ones():
    names = [s.name for s in schema.specs(Outer)]
    assert names == ["mode", "inner.gain", "inner.pair", "gain", "pair", "needed"]
    mode = schema.specs(Outer)[0]
    assert mode.choices == ("fast", "slow") and not mode.read_only and mode.default == "fast"
    assert schema.specs(Outer)[-1].default is schema.REQUIRED


def test_build_validates_fills_defaults_and_round_trips_through_values():
    obj = schema.build(Outer, {"inner.gain": 2, "pair": [1, -1], "needed": 0.5}, "here")
    assert obj.inner.gain == 2.0 and isinstance(obj.inner.gain, float)
    assert obj.flat.pair == (1.0, -1.0) and obj.inner.pair == (0.0, 0.0) and obj.mode == "fast"
    assert schema.build(Outer, schema.values(obj), "again") == obj
    with pytest.raises(FrozenInstanceError):
        obj.mode = "slow"


def test_build_names_a_missing_an_unknown_and_a_bad_value():
    with pytest.raises(ParamError, match=r"^here: parameter 'needed' is missing: must be a number in "
                                         r"\[0, 1\] s \(no default\)$"):
        schema.build(Outer, {}, "here")
    with pytest.raises(ParamError, match=r"^here: unknown parameter 'inner.gian'; known: inner.gain, "
                                         r"inner.pair$"):
        schema.build(Outer, {"needed": 0.1, "inner.gian": 1}, "here")
    with pytest.raises(ParamError, match=r"^here: parameter 'inner.gain' = 0 is invalid \(out of range\): "
                                         r"must be a number in \(0, 10\] V/rad \(a gain\)$"):
        schema.build(Outer, {"needed": 0.1, "inner.gain": 0}, "here")
    assert schema.build(Outer, {"needed": 0.1, "gain": 10}, "here").flat.gain == 10.0


def test_replace_validates_the_change_and_keeps_the_rest():
    obj = schema.build(Outer, {"needed": 0.5}, "here")
    new = schema.replace(obj, {"mode": "slow"}, "set")
    assert new.mode == "slow" and new.needed == 0.5 and obj.mode == "fast"
    with pytest.raises(ParamError, match=r"set: parameter 'mode' = 'quick' is invalid \(unknown name\): "
                                         r"must be one of fast, slow"):
        schema.replace(obj, {"mode": "quick"}, "set")


@pytest.mark.parametrize("value, why", [
    (float("inf"), "not finite"), (10**400, "out of range"), ("1", "wrong type"), (None, "wrong type"),
    (10.5, "out of range"), (-0.0, "out of range"),
])
def test_every_number_problem_has_its_reason(value, why):
    spec = schema.specs(Inner)[0]
    with pytest.raises(ParamError, match=rf"is invalid \({why}\): must be a number in \(0, 10\] V/rad"):
        spec.validate(value, "w")


def test_node_choices_come_from_the_registries():
    from dd2lm.nodes.controller_node import ControllerParameters
    from dd2lm.nodes.hw_node import HwParameters
    from dd2lm.nodes.observer_node import ObserverParameters
    from dd2lm.nodes.trajectory_node import TrajectoryParameters
    from dd2lm_control.controllers import CONTROLLERS
    from dd2lm_control.cores.feedback import VELOCITY_SOURCES
    from dd2lm_control.observer import FORMS, FRICTIONS, INTEGRATORS
    from dd2lm_control.trajectories import PROFILES
    from dd2lm_hw.backends import BACKENDS as DAQ_BACKENDS
    from dd2lm_sim.arm_model import BACKENDS
    from dd2lm_sim.friction import FRICTION_MODELS

    def choices(cls):
        return {s.name: s.choices for s in schema.specs(cls) if s.choices}

    c = choices(ControllerParameters)
    assert c == {"controller": tuple(CONTROLLERS), "model_backend": tuple(BACKENDS),
                 "velocity_source": tuple(VELOCITY_SOURCES), "model_friction": FRICTION_MODELS}
    o = choices(ObserverParameters)
    assert o == {"form": FORMS, "integrator": INTEGRATORS, "model_friction": FRICTIONS}   # the observer's laws
    assert choices(TrajectoryParameters) == {"profile": tuple(PROFILES)}
    h = choices(HwParameters)
    assert h["backend"] == tuple(DAQ_BACKENDS) and h["sim_backend"] == tuple(BACKENDS)
    assert h["sim_friction"] == FRICTION_MODELS and set(h["sim_integrator"]) == {"euler", "rk4"}


def test_controller_gains_come_from_the_controller_classes():
    from dd2lm.nodes.controller_node import ControllerParameters
    from dd2lm_control.controllers import CONTROLLERS

    by_name = {s.name: s for s in schema.specs(ControllerParameters)}
    for name, (_, law) in CONTROLLERS.items():
        kp, kv = by_name[f"{name}.kp"], by_name[f"{name}.kv"]
        # the DD2lm's gains by default; any length (one per joint or one for all, checked
        # against the model's joints when the law is built)
        assert kp.default == tuple(map(float, law.defaults["kp"])) and kp.length is None
        assert (kp.unit, kv.unit) == law.gain_units
    assert by_name["computed_torque.kp"].unit == "1/s^2"
    assert ControllerParameters().gains.computed_torque.kv == (10.0, 10.0)


def test_nodes_share_the_blocks_and_declare_the_arm_with_the_shipped_defaults(params):
    from dd2lm.nodes.hw_node import HwParameters
    from dd2lm.nodes.recorder_node import RecorderParameters
    from dd2lm.nodes.trajectory_node import TrajectoryParameters

    hw, rec = schema.specs(HwParameters), schema.specs(RecorderParameters)
    shared = {"lockstep", "rt_priority", "nice"}
    assert shared <= {s.name for s in rec} and shared <= {s.name for s in hw}
    rate = [s for s in schema.specs(TrajectoryParameters) if s.name == "rate_hz"]
    assert rate == [s for s in hw if s.name == "rate_hz"]
    assert HwParameters().arm == params
    assert not any(s.name.startswith("motor.") for s in rec)
