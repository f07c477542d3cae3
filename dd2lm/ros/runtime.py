"""Running one stack node as a process: init, spin, clean stop on SIGINT/SIGTERM.

rclpy's own signal handlers are disabled: SIGINT and SIGTERM only set a flag,
so the node's :meth:`StackNode.close` still runs with the ROS context alive
(the hardware node outputs 0 V and publishes that it did, the recorder closes
its bag). The executor is rclpy's EventsExecutor: at 1 kHz the default
executor's per-callback overhead saturates a core on this machine. Before
spinning, the objects of the start-up are frozen out of the garbage
collector (``gc.freeze``): a full collection over them paused a node for
20-45 ms. The automatic collector is then off, and its schedule is kept by
the spin loop between callbacks (:func:`collect_when_due`). Periodic work that
must never be lost goes in a node's :meth:`StackNode.service`, which the spin
loop itself calls at least every ``service_period``: the EventsExecutor's
timers can stop firing (rclcpp issues 2803, 2889), and a recorder that stopped
polling overflowed its readers' history mid-run.
"""
from __future__ import annotations

import gc
import signal
import sys
import time
from typing import Callable, Sequence

#: How often the spin loop returns to Python to look at the stop flag [s].
POLL = 0.02


class NodeExit(Exception):
    """Raised by a node that cannot run; the message is printed, exit status ``code``."""

    def __init__(self, message: str, code: int = 2):
        super().__init__(message)
        self.code = code


def stack_node_base():
    """The rclpy ``Node`` subclass every stack node derives from (imported lazily)."""
    from rclpy.node import Node

    class StackNode(Node):
        """A node that can ask to stop (``finished``) and cleans up in :meth:`close`."""
        finished = False
        exit_code = 0
        PARAMETERS: type = None  # the node's parameter schema (``--help`` lists it)
        params = None  # the node's parameter object (its schema, :mod:`.parameters`)
        undeclared = frozenset()  # its names not declared, out of ``config`` (:func:`.parameters.declare`)
        periods = None  # its inputs' PeriodWatch (:mod:`dd2lm_control.cores.input_period`)
        _inbox = None
        _config_again = False
        trace = None  # the node's StageTrace (:mod:`.trace`), written after close
        service_period = POLL  # [s] the spin loop calls :meth:`service` at least this often

        def service(self, now: float) -> None:
            """Called by the spin loop after every callback and at least every
            ``service_period`` [s] (``now``: monotonic time [s]); periodic work goes here,
            not on an executor timer."""

        def check_period(self, name: str, stamp: int | None) -> None:
            """Feed ``periods`` a sample of input ``name`` stamped ``stamp`` [ns]; log when
            its period stops (a warning) or starts again (info) matching the node's."""
            message = self.periods.arrive(name, stamp)
            if message is None:
                return
            if name in self.periods.mismatched:  # (rclpy wants one severity per call site)
                self.get_logger().warning(message)
            else:
                self.get_logger().info(message)

        def inbox(self):
            """This node's polled subscriptions (:mod:`.inbox`), closed with the node."""
            if self._inbox is None:
                from dd2lm.ros.inbox import Inbox
                self._inbox = Inbox(self)
            return self._inbox

        def destroy_node(self):
            if self._inbox is not None:
                self._inbox.close()
                self._inbox = None
            super().destroy_node()

        def close(self) -> None:
            """Called once, after the spin loop and before the context shuts down."""

        def drain(self, executor) -> None:
            """Called after a stop request, before :meth:`close`: finish queued work."""

        def publish_config(self) -> None:
            """Publish this node's full parameter set (``self.params``, flat dotted names, but
            for those not declared) as JSON on ``config`` (latched)."""
            import json

            from std_msgs.msg import String

            from dd2lm.ros import qos
            from dd2lm_control import interface
            from dd2lm_sim.schema import values
            if not hasattr(self, "_config_pub"):
                self._config_pub = self.create_publisher(String, interface.CONFIG, qos.profile(interface.config_qos()))
            self._config_pub.publish(String(data=json.dumps(
                {"node": self.get_fully_qualified_name(),
                 "parameters": {k: v for k, v in values(self.params).items() if k not in self.undeclared}})))

        def republish_config_once(self) -> None:
            """Publish the parameter set again once the data flows (a late-joining
            recorder can miss a latched sample sent while discovery was under way)."""
            if not self._config_again:
                self._config_again = True
                self.publish_config()

    return StackNode


def lifecycle_node_base():
    """The managed (ROS 2 lifecycle) variant of :func:`stack_node_base`: rclpy's
    ``LifecycleNodeMixin`` over a stack node, so the node has the standard
    ``<node>/get_state``, ``change_state``, ... services and ``transition_event``, and its
    ``on_configure`` ... ``on_error`` callbacks."""
    from rclpy.lifecycle import LifecycleNodeMixin

    base = stack_node_base()

    class LifecycleStackNode(LifecycleNodeMixin, base):
        def __init__(self, node_name, **kwargs):
            base.__init__(self, node_name, **kwargs)
            LifecycleNodeMixin.__init__(self, enable_communication_interface=True)

        @property
        def lifecycle_state(self) -> str:
            """The current state's label: unconfigured, inactive, active, finalized, or a
            transition state (configuring, ..., errorprocessing)."""
            return self._state_machine.current_state[1]

    return LifecycleStackNode


def run(make_node: Callable[[Sequence[str]], object], name: str,
        argv: Sequence[str] | None = None) -> int:
    """Create the node with ``make_node(argv)``, spin it until stopped, return the exit code;
    with ``-h``/``--help`` print its usage (``make_node.PARAMETERS``, its module's first
    paragraph) and return 0 instead."""
    argv = list(sys.argv if argv is None else argv)
    from dd2lm.ros.parameters import usage, wants_help
    if wants_help(argv):  # the parameters, their ranges and defaults; no node starts
        doc = sys.modules[make_node.__module__].__doc__ or ""
        print(usage(name, make_node.PARAMETERS, doc.split("\n\n")[0].replace("``", "")), end="")
        return 0
    return run_nodes([make_node], name, argv)


def run_nodes(makers: Sequence[Callable[[Sequence[str]], object]], name: str,
              argv: Sequence[str]) -> int:
    """Create one node per maker (``maker(argv)``, in order) in this process, spin them all on
    one EventsExecutor until a stop signal or until one is ``finished``, then drain, close and
    flush each (in order) and return the first non-zero exit code (0 if none). The process
    runs at the strongest scheduling of the nodes' (:func:`scheduling.strongest`)."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    from dd2lm_sim.schema import ParamError

    stop: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, frame: stop.append(signum))
    signal.signal(signal.SIGTERM, lambda signum, frame: stop.append(signum))
    try:
        rclpy.init(args=list(argv), signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # rcl's RCLError: e.g. a parameter file it cannot parse
        print(f"{name}: error: {exc}", file=sys.stderr, flush=True)
        return 2
    nodes: list = []
    try:
        for make_node in makers:
            nodes.append(make_node(argv))
    except (ParamError, NodeExit) as exc:
        print(f"{name}: error: {exc}", file=sys.stderr, flush=True)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        return getattr(exc, "code", 2)
    from dd2lm.ros import scheduling
    strongest = scheduling.strongest([node.params for node in nodes])
    in_force = scheduling.apply(strongest, nodes[0].get_logger().warning)
    for node in nodes:
        node.get_logger().info(f"scheduling: {in_force}")
    # The objects of the start-up (rclpy, numpy, the models: some 80 000) stay for
    # the whole run: leave them out of every later garbage collection, whose full
    # pass over them cost 20-45 ms, 20-45 missed ticks at 1 kHz.
    gc.collect()
    gc.freeze()
    gc.disable()  # collections run between callbacks instead (collect_when_due)
    executor = EventsExecutor()  # after: its threads inherit the policy
    for node in nodes:
        executor.add_node(node)
    failed = 0
    wait = min([POLL] + [node.service_period for node in nodes])
    try:
        while not stop and not any(node.finished for node in nodes):
            executor.spin_once(timeout_sec=wait)  # (returns after each callback)
            now = time.monotonic()
            for node in nodes:
                node.service(now)
            collect_when_due()
        for node in nodes:
            node.drain(executor)
    except NodeExit as exc:
        print(f"{name}: error: {exc}", file=sys.stderr, flush=True)
        failed = exc.code
    finally:
        for node in nodes:
            node.close()
            if node.trace is not None:
                node.trace.write()
            node.get_logger().info("closed")
        for node in nodes:
            _flush(node)
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return failed or next((node.exit_code for node in nodes if node.exit_code), 0)


def collect_when_due() -> None:
    """The garbage collector's own schedule (its thresholds), run after a callback
    has done its tick's work, not inside one: a collection of the young objects
    (about 0.1 ms, a few a second) no longer delays a sample or a command."""
    t0, t1, t2 = gc.get_threshold()
    c0, c1, c2 = gc.get_count()
    if c0 > t0:
        gc.collect(2 if c1 >= t1 and c2 >= t2 else 1 if c1 >= t1 else 0)


def _flush(node, limit: float = 10.0) -> None:
    """Wait up to ``limit`` s in all for reliable readers (the recorder) to acknowledge
    what this node published, its :meth:`close` included (the hardware node's final
    0 V): a node that stops must not take its last samples with it."""
    import time

    from rclpy.duration import Duration

    end = time.monotonic() + limit
    for pub in list(node.publishers):
        left = end - time.monotonic()
        if left <= 0:
            return
        pub.wait_for_all_acked(Duration(seconds=left))
