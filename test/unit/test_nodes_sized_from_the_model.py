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
    from dd2lm.nodes.controller_node import GAINS, ControllerParameters, build_switch
    said = []
    p = ControllerParameters(arm=three_link, model_file=MODEL, controller="computed_torque")
    switch = build_switch(p, said.append, frozenset(GAINS))
    # computed torque's 25/10 on any arm; the volt-gain laws' tables are the DD2lm's two joints
    assert set(switch.controllers) == {"computed_torque"}
    law = switch.controllers["computed_torque"]
    assert law.model.joint_names == ("joint1", "joint2", "joint3")
    assert law.kp == (25.0,) * 3 and law.kv == (10.0,) * 3
    assert len(said) == 3 and all("left out" in s and "kp" in s for s in said)
    with pytest.raises(ValueError, match="independent_joint: kp has no default for a 3-joint arm"):
        build_switch(ControllerParameters(arm=three_link, model_file=MODEL), defaulted=frozenset(GAINS))


def test_a_gain_given_is_used_even_when_it_equals_the_dd2lm_default(three_link):
    from dd2lm.nodes.controller_node import GAINS, ControllerParameters, build_switch
    p = ControllerParameters(arm=three_link, model_file=MODEL, controller="computed_torque")
    given = frozenset(GAINS) - {"computed_torque.kp"}   # kp given: (25.0, 25.0), the schema's
    with pytest.raises(ValueError, match=r"'computed_torque.kp' = \[25.0, 25.0\] is invalid \(length 2\)"):
        build_switch(p, defaulted=given)


def test_the_dd2lm_controller_is_unchanged():
    from dd2lm.nodes.controller_node import GAINS, ControllerParameters, build_switch, gains_in_force
    p = ControllerParameters(arm=load_params())
    for defaulted in (frozenset(), frozenset(GAINS)):  # given or not, the DD2lm's tables
        switch = build_switch(p, defaulted=defaulted)
        assert len(switch.controllers) == 4
        assert switch.controllers["independent_joint"].kp == (100.0, 132.0)
        # in force: the schema's defaults, so the DD2lm's recorded configuration is unchanged
        assert gains_in_force(switch, GAINS) == {
            name: getattr(getattr(p.gains, name.split(".")[0]), name.split(".")[1]) for name in GAINS}


def test_the_observer_of_three_joints_takes_every_angle_and_one_pole_for_every_state(three_link):
    from dd2lm.nodes.observer_node import ARM_SIZED, ObserverParameters, build_observer, in_force
    obs = build_observer(ObserverParameters(arm=three_link, model_file=MODEL, poles=(-40.0,)),
                         frozenset({"outputs"}))
    assert obs.gain.outputs == ("th1", "th2", "th3")
    np.testing.assert_allclose(np.sort(obs.gain.achieved.real), [-40.0] * 6, rtol=1e-4)
    default = build_observer(ObserverParameters(arm=three_link, model_file=MODEL), frozenset(ARM_SIZED))
    np.testing.assert_allclose(np.sort(default.gain.achieved.real), [-10.0] * 6, rtol=1e-4)
    assert in_force(default, ARM_SIZED) == {"poles": (-10.0,) * 6, "outputs": "th1,th2,th3"}
    # the DD2lm's outputs given on purpose are used: θ3 is then not measured
    with pytest.raises(ValueError, match="do not make the linearised model observable"):
        build_observer(ObserverParameters(arm=three_link, model_file=MODEL), frozenset({"poles"}))


def test_the_trajectory_has_a_profile_per_joint():
    from dd2lm.nodes.trajectory_node import TrajectoryParameters, build_profile
    profile = build_profile(TrajectoryParameters(profile="demanding", amplitude=0.3), 3)
    assert profile.n_joints == 3


def test_a_gain_of_the_wrong_length_is_named_even_for_a_law_not_in_use(three_link):
    from dataclasses import replace

    from dd2lm.nodes.controller_node import GAINS, ControllerParameters, LawGains, build_switch
    gains = replace(LawGains(), computed_torque=replace(LawGains().computed_torque, kp=(25.0, 5.0)))
    with pytest.raises(ValueError, match=r"parameter 'computed_torque.kp' = \[25.0, 5.0\] is invalid "
                                         r"\(length 2\): must be one number or a list of 3"):
        build_switch(ControllerParameters(arm=three_link, model_file=MODEL,
                                          controller="computed_torque", gains=gains),
                     defaulted=frozenset(GAINS) - {"computed_torque.kp"})


def node_on_three_links(node_class, *extra):
    """``node_class`` started in this process on the three-link arm (``extra``: -p rules); its
    declared parameters and the config it published, read back. Returns (node or NodeExit,
    ``{name: value}`` of the node's declared parameters, config record)."""
    import json

    import rclpy
    from rclpy.parameter import Parameter

    from dd2lm.ros.runtime import NodeExit

    argv = ["x", "--ros-args", "--params-file", str(ROOT / "config" / "three_link.yaml"),
            "-p", f"model_file:={MODEL}", *[a for rule in extra for a in ("-p", rule)]]
    rclpy.init(args=argv)
    try:
        try:
            node = node_class(argv)
        except NodeExit as exc:
            return exc, {}, {}
        published = []
        node._config_pub.publish = lambda msg: published.append(json.loads(msg.data))
        node.publish_config()
        declared = {p.name: p.value for p in node._parameters.values()
                    if p.type_ != Parameter.Type.NOT_SET}
        node.destroy_node()
        return node, declared, published[-1]["parameters"]
    finally:
        rclpy.shutdown()


def test_the_nodes_declare_and_record_the_values_in_force_on_three_links():
    from dd2lm.nodes.controller_node import ControllerNode
    from dd2lm.nodes.observer_node import ObserverNode

    node, declared, config = node_on_three_links(ObserverNode)
    assert declared["poles"] == config["poles"] == [-10.0] * 6
    assert declared["outputs"] == config["outputs"] == "th1,th2,th3"
    node, declared, config = node_on_three_links(ObserverNode, "outputs:=th1,th2,th3,w1")
    assert node.steps.observer.gain.outputs == ("th1", "th2", "th3", "w1")
    assert config["outputs"] == "th1,th2,th3,w1" and config["poles"] == [-10.0] * 6

    node, declared, config = node_on_three_links(ControllerNode, "controller:=computed_torque")
    assert declared["computed_torque.kp"] == config["computed_torque.kp"] == [25.0] * 3
    assert config["computed_torque.i_max"] == list(node.switch.controllers["computed_torque"].i_max)
    # the volt-gain laws have no gains for three joints and none were given: not declared
    assert "independent_joint.kp" not in declared and "independent_joint.kp" not in config
    # a gain given is used: the DD2lm's two computed-torque kp are the wrong length here
    exc, _, _ = node_on_three_links(ControllerNode, "controller:=computed_torque",
                                    "computed_torque.kp:=[25.0, 25.0]")
    assert "'computed_torque.kp' = [25.0, 25.0] is invalid (length 2)" in str(exc)
