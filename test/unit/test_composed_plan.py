"""The composed stack's plan (launcher), its node list (dd2lm_composed --nodes) and the
process's scheduling (the strongest of its nodes')."""
from pathlib import Path

import pytest

from dd2lm.nodes import composed
from dd2lm.ros.scheduling import Scheduling, strongest
from dd2lm.stack.launcher import COMPOSED, make_plan
from dd2lm_control import interface

ROOT = Path(__file__).resolve().parents[2]
STACK = ROOT / "config" / "stack"


def test_compose_puts_the_middle_nodes_in_one_process_and_keeps_hardware_and_recorder_apart():
    plan = make_plan(STACK / "computed_torque.yaml", 1.0, compose=True)
    assert plan.processes() == {
        interface.RECORDER_NODE: [interface.RECORDER_NODE],
        COMPOSED: [interface.TRAJECTORY_NODE, interface.OBSERVER_NODE, interface.CONTROLLER_NODE],
        interface.HW_NODE: [interface.HW_NODE]}
    assert plan.nodes == make_plan(STACK / "computed_torque.yaml", 1.0).nodes  # same nodes
    # without the observer (measured velocities) it is left out of the composed process too
    pd = make_plan(STACK / "independent_joint.yaml", 1.0, compose=True).processes()
    assert pd[COMPOSED] == [interface.TRAJECTORY_NODE, interface.CONTROLLER_NODE]


def test_per_process_plan_is_one_process_per_node():
    plan = make_plan(STACK / "computed_torque.yaml", 1.0)
    assert plan.processes() == {n: [n] for n in plan.nodes}


def test_nodes_option_selects_in_a_fixed_order_and_names_a_bad_node():
    assert composed.members([]) == list(composed.MEMBERS)
    assert composed.members(["--nodes", "dd2lm_controller,dd2lm_trajectory", "--ros-args"]) == [
        interface.TRAJECTORY_NODE, interface.CONTROLLER_NODE]
    # an argument of rcl's after --ros-args is not ours
    assert composed.members(["--ros-args", "--nodes", "x"]) == list(composed.MEMBERS)
    with pytest.raises(ValueError, match=r"--nodes: 'dd2lm_hw' is not one of dd2lm_trajectory"):
        composed.members(["--nodes", "dd2lm_controller,dd2lm_hw"])
    with pytest.raises(ValueError, match="--nodes needs"):
        composed.members(["--nodes"])


def test_bad_nodes_option_exits_2_before_rclpy_starts(capsys):
    assert composed.main(["dd2lm_composed", "--nodes", "bogus"]) == 2
    assert "dd2lm_composed: error: --nodes: 'bogus'" in capsys.readouterr().err


def test_the_process_runs_at_its_strongest_nodes_scheduling():
    fifo40, fifo50, normal, nice5 = (Scheduling(rt_priority=40), Scheduling(rt_priority=50),
                                     Scheduling(), Scheduling(nice=5))
    assert strongest([normal, fifo50, fifo40]) is fifo50
    assert strongest([nice5, normal]) is normal  # none real-time: the lowest nice
    assert strongest([nice5]) is nice5
