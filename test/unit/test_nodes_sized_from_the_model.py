"""The nodes' cores built for the model file's arm (issue 16): the laws, the observer and the
profile of a 3-link arm from the same parameters that build the DD2lm's."""
from pathlib import Path

import numpy as np
import pytest

from dd2lm_sim.params import load_params

ROOT = Path(__file__).resolve().parents[2]
MODEL = str(ROOT / "config" / "models" / "three_link.yaml")


@pytest.fixture(scope="module")
def three_link():
    return load_params(ROOT / "config" / "three_link.yaml")


def test_the_controller_builds_the_laws_that_have_gains_for_three_joints(three_link):
    from dd2lm.nodes.controller_node import ControllerParameters, build_switch
    said = []
    p = ControllerParameters(arm=three_link, model_file=MODEL, controller="computed_torque")
    switch = build_switch(p, said.append)
    # computed torque's 25/10 on any arm; the volt-gain laws' tables are the DD2lm's two joints
    assert set(switch.controllers) == {"computed_torque"}
    law = switch.controllers["computed_torque"]
    assert law.model.joint_names == ("joint1", "joint2", "joint3")
    assert law.kp == (25.0,) * 3 and law.kv == (10.0,) * 3
    assert len(said) == 3 and all("left out" in s and "kp" in s for s in said)
    with pytest.raises(ValueError, match="independent_joint: kp has no default for a 3-joint arm"):
        build_switch(ControllerParameters(arm=three_link, model_file=MODEL))


def test_the_dd2lm_controller_is_unchanged():
    from dd2lm.nodes.controller_node import ControllerParameters, build_switch
    switch = build_switch(ControllerParameters(arm=load_params()))
    assert len(switch.controllers) == 4
    assert switch.controllers["independent_joint"].kp == (100.0, 132.0)


def test_the_observer_of_three_joints_takes_every_angle_and_one_pole_for_every_state(three_link):
    from dd2lm.nodes.observer_node import ObserverParameters, build_observer
    obs = build_observer(ObserverParameters(arm=three_link, model_file=MODEL, poles=(-40.0,)))
    assert obs.gain.outputs == ("th1", "th2", "th3")
    np.testing.assert_allclose(np.sort(obs.gain.achieved.real), [-40.0] * 6, rtol=1e-4)
    default = build_observer(ObserverParameters(arm=three_link, model_file=MODEL))
    np.testing.assert_allclose(np.sort(default.gain.achieved.real), [-10.0] * 6, rtol=1e-4)


def test_the_trajectory_has_a_profile_per_joint():
    from dd2lm.nodes.trajectory_node import TrajectoryParameters, build_profile
    profile = build_profile(TrajectoryParameters(profile="demanding", amplitude=0.3), 3)
    assert profile.n_joints == 3


def test_a_gain_of_the_wrong_length_is_named_even_for_a_law_not_in_use(three_link):
    from dataclasses import replace

    from dd2lm.nodes.controller_node import ControllerParameters, LawGains, build_switch
    gains = replace(LawGains(), computed_torque=replace(LawGains().computed_torque, kp=(25.0, 5.0)))
    with pytest.raises(ValueError, match=r"parameter 'computed_torque.kp' = \[25.0, 5.0\] is invalid "
                                         r"\(length 2\): must be one number or a list of 3"):
        build_switch(ControllerParameters(arm=three_link, model_file=MODEL,
                                          controller="computed_torque", gains=gains))
