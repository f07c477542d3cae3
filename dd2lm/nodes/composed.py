"""``dd2lm_composed``: the trajectory, observer and controller nodes in one process, on one executor.

    dd2lm_composed [--nodes dd2lm_trajectory,dd2lm_observer,dd2lm_controller] --ros-args ...

ROS 2 composition for the stack's middle: the same node classes, names,
parameters (each node reads its own block of the same parameter files) and
topics as one process each, spun by one rclpy EventsExecutor
(:func:`dd2lm.ros.runtime.run_nodes`). The messages between them still go
through DDS — Fast DDS hands a sample to a reader of the same participant in
the writer's thread, without the other process's wake-up — so the recorder,
in its own process, receives every one, and slot matching and the one-tick-
ahead references and estimates are unchanged: a lockstep run gives the same
bag as the per-process stack. The process runs at the strongest scheduling
of its nodes' (the controller's ``rt_priority`` in the shipped config). On
SIGINT/SIGTERM every node's close runs and its last messages are flushed to
the recorder. ``--nodes`` (default: all three) leaves the observer out when
the controller does not use it. A ``-p name:=value`` without a node prefix
applies to every node of the process (ROS's rule), so it must be a parameter
they all have; ``-p dd2lm_controller:name:=value`` addresses one.
"""
from __future__ import annotations

import sys
from typing import Sequence

from dd2lm.ros.runtime import run_nodes
from dd2lm_control import interface

NAME = "dd2lm_composed"
#: composable node name -> its module (the same classes as the per-process executables)
MEMBERS = {
    interface.TRAJECTORY_NODE: "dd2lm.nodes.trajectory_node",
    interface.OBSERVER_NODE: "dd2lm.nodes.observer_node",
    interface.CONTROLLER_NODE: "dd2lm.nodes.controller_node",
}
_CLASSES = {interface.TRAJECTORY_NODE: "TrajectoryNode", interface.OBSERVER_NODE: "ObserverNode",
            interface.CONTROLLER_NODE: "ControllerNode"}


def members(argv: Sequence[str]) -> list[str]:
    """The node names ``--nodes A,B`` asks for (before ``--ros-args``), in the order of
    :data:`MEMBERS`; all of them without the option. Raises ValueError for an unknown name."""
    ros = list(argv).index("--ros-args") if "--ros-args" in argv else len(argv)
    own = list(argv)[:ros]
    if "--nodes" not in own:
        return list(MEMBERS)
    i = own.index("--nodes")
    if i + 1 >= len(own) or not own[i + 1].strip():
        raise ValueError(f"--nodes needs a comma-separated list of {', '.join(MEMBERS)}")
    asked = [n.strip() for n in own[i + 1].split(",") if n.strip()]
    unknown = [n for n in asked if n not in MEMBERS]
    if unknown:
        raise ValueError(f"--nodes: {unknown[0]!r} is not one of {', '.join(MEMBERS)}")
    return [n for n in MEMBERS if n in asked]


def main(argv: Sequence[str] | None = None) -> int:
    import importlib

    from dd2lm.ros.parameters import wants_help

    argv = list(sys.argv if argv is None else argv)
    if wants_help(argv):  # what it runs; each node's own --help lists its parameters
        print(__doc__.split("\n\n")[1].strip() + "\n\n" + __doc__.split("\n\n")[2].replace("``", ""))
        return 0
    try:
        names = members(argv[1:])
    except ValueError as exc:
        print(f"{NAME}: error: {exc}", file=sys.stderr, flush=True)
        return 2
    makers = [getattr(importlib.import_module(MEMBERS[n]), _CLASSES[n]) for n in names]
    return run_nodes(makers, NAME, argv)


if __name__ == "__main__":
    sys.exit(main())
