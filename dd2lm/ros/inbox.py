"""Subscriptions that no executor spins: a node takes their messages when it chooses.

Each time a process wakes for a message costs it about 100 µs of CPU on this
2-core machine (rclpy's executor thread and Python, on top of the DDS
receive thread, which runs either way), while a message taken in the same
wake-up as another costs a few µs (``bench.stack_rate`` and the README's
Timing section). So each stack node wakes for one input per tick, its
trigger, and takes the inputs published ahead of it from an :class:`Inbox`
then: the controller wakes for ``joint_states`` and takes the reference and
the estimate; the observer wakes for ``applied_voltage`` (published right
after ``joint_states``) and takes the state; the hardware node, in real
time, takes the newest command at its tick; the recorder wakes on a timer
and takes everything.

The inbox is a second rclpy node, ``<node>_inbox``, in the same context and
namespace, that is never added to an executor. Its readers keep their QoS
history until taken, so a reader's depth must hold what arrives between two
takes.
"""
from __future__ import annotations

#: lockstep: how often a node that lacks an input published ahead looks again [s]
RETRY = 2e-4


class Mailbox:
    """One subscription of an inbox; :meth:`take` empties it."""

    def __init__(self, msg_type, subscription):
        self._type = msg_type
        self._sub = subscription
        self._handle = subscription.handle

    @property
    def topic_name(self) -> str:
        """The resolved topic (remaps applied)."""
        return self._sub.topic_name

    def get_publisher_count(self) -> int:
        """Matched writers, as rclpy's ``Subscription.get_publisher_count``."""
        return self._sub.get_publisher_count()

    def take(self) -> list[tuple[bytes, int]]:
        """Every waiting message as (CDR bytes, DDS reception time [ns]), oldest first."""
        out = []
        while (taken := self._handle.take_message(self._type, True)) is not None:
            out.append((taken[0], taken[1]["received_timestamp"]))
        return out


class Inbox:
    """The polled subscriptions of ``node`` (an rclpy node)."""

    def __init__(self, node):
        import rclpy

        name = f"{node.get_name()}_inbox"
        # A local name remap: a global ``__node:=`` (ros2 launch's ``name=``) would
        # otherwise give the inbox the node's own name. Topic remaps still apply.
        self._node = rclpy.create_node(name, namespace=node.get_namespace(), context=node.context,
                                       start_parameter_services=False,
                                       cli_args=["--ros-args", "-r", f"__node:={name}"])

    @property
    def fully_qualified_name(self) -> str:
        return self._node.get_fully_qualified_name()

    def subscribe(self, msg_type, topic: str, qos) -> Mailbox:
        """A raw, polled subscription to ``topic`` (resolved in the node's namespace)."""
        sub = self._node.create_subscription(msg_type, topic, _never_called, qos, raw=True)
        return Mailbox(msg_type, sub)

    def unsubscribe(self, mailbox: Mailbox) -> None:
        """Remove one subscription (a managed node's cleanup)."""
        self._node.destroy_subscription(mailbox._sub)

    def close(self) -> None:
        self._node.destroy_node()


def retry_timer(node, look):
    """A steady timer of period RETRY calling ``look``, created cancelled: ``reset()`` it
    while a lockstep sample waits for an input that has not come, ``cancel()`` it after."""
    from rclpy.clock import Clock, ClockType

    timer = node.create_timer(RETRY, look, clock=Clock(clock_type=ClockType.STEADY_TIME))
    timer.cancel()
    return timer


def _never_called(data: bytes) -> None:
    raise AssertionError("an inbox subscription is polled, never spun")
