"""The stack launcher's lifecycle manager: it drives the managed hardware node.

    python -m dd2lm.stack.lifecycle --node /dd2lm/dd2lm_hw --wait-for NAME[,NAME...]

Run by :class:`dd2lm.stack.launcher.Stack` beside the nodes (with the
hardware node's command prefix, so in its network namespace): once every
node named in ``--wait-for`` is on the graph and the hardware node's
``change_state`` service answers, it calls ``configure`` and then
``activate`` (the hardware node then starts its clock once its readers
have matched); on SIGINT or SIGTERM it calls ``deactivate`` if the node is
still active (0 V before the other nodes stop) and exits. Exit status 1
when a transition fails or the graph does not connect within ``--timeout``.
What ``ros2 lifecycle set`` does, through the standard services
(``<node>/get_state``, ``<node>/change_state``; :func:`change_state`).
"""
from __future__ import annotations

import argparse
import signal
import sys
import time

from dd2lm_control.interface import HW_NODE, NAMESPACE

NAME = "dd2lm_lifecycle_manager"
CALL_TIMEOUT = 10.0  # s for one transition (configure builds the simulated arm)


class Manager:
    """A small rclpy node with the two lifecycle clients of one managed node."""

    def __init__(self, target: str, context=None):
        import rclpy
        from lifecycle_msgs.srv import ChangeState, GetState
        from rclpy.executors import SingleThreadedExecutor

        self.target = target
        self.node = rclpy.create_node(NAME, namespace=NAMESPACE, context=context,
                                      start_parameter_services=False)
        self.change = self.node.create_client(ChangeState, f"{target}/change_state")
        self.get = self.node.create_client(GetState, f"{target}/get_state")
        self.executor = SingleThreadedExecutor(context=self.node.context)
        self.executor.add_node(self.node)

    def nodes_up(self, names) -> bool:
        """Every node in ``names`` (full names) is on the graph."""
        have = {f"{ns.rstrip('/')}/{n}" for n, ns in self.node.get_node_names_and_namespaces()}
        return all(name in have for name in names)

    def _call(self, client, request, timeout: float):
        if not client.wait_for_service(timeout_sec=min(timeout, 1.0)):
            return None
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        return future.result() if future.done() else None

    def state(self, timeout: float = 1.0) -> str | None:
        """The managed node's state label, None when it does not answer."""
        from lifecycle_msgs.srv import GetState

        response = self._call(self.get, GetState.Request(), timeout)
        return None if response is None else response.current_state.label

    def transition(self, label: str, timeout: float = CALL_TIMEOUT) -> bool:
        """Ask for the transition ``label`` (configure, activate, deactivate, cleanup, shutdown)."""
        return change_state(self, label, timeout)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


def change_state(manager: Manager, label: str, timeout: float = CALL_TIMEOUT) -> bool:
    """``<node>/change_state`` with the transition's label; True when it succeeded."""
    from lifecycle_msgs.srv import ChangeState

    request = ChangeState.Request()
    request.transition.label = label
    response = manager._call(manager.change, request, timeout)
    return bool(response is not None and response.success)


def main(argv=None) -> int:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    parser = argparse.ArgumentParser(prog="python -m dd2lm.stack.lifecycle")
    parser.add_argument("--node", default=f"{NAMESPACE}/{HW_NODE}", help="the managed node")
    parser.add_argument("--wait-for", default="", help="comma-separated full node names that must "
                        "be on the graph before configure")
    parser.add_argument("--timeout", type=float, default=90.0, help="for the graph [s]")
    args = parser.parse_args(argv)
    stop: list[int] = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    manager = Manager(args.node)
    log = manager.node.get_logger()
    names = [n for n in args.wait_for.split(",") if n] + [args.node]
    code = 0
    try:
        end = time.monotonic() + args.timeout
        while not stop and not (manager.nodes_up(names) and manager.state() == "unconfigured"):
            if time.monotonic() > end:
                log.error(f"the graph did not show {', '.join(names)} (unconfigured) within "
                          f"{args.timeout:g} s")
                return 1
            manager.executor.spin_once(timeout_sec=0.05)
        for label in ("configure", "activate"):
            if stop:
                break
            if not manager.transition(label):
                log.error(f"{args.node}: {label} failed")
                return 1
            log.info(f"{args.node}: {label} done")
        while not stop:
            time.sleep(0.02)
        if manager.state(timeout=0.5) == "active":  # before the other nodes stop: 0 V
            ok = manager.transition("deactivate", timeout=2.0)
            log.info(f"{args.node}: deactivate {'done' if ok else 'failed'}")
            code = 0 if ok else 1
    finally:
        manager.close()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
