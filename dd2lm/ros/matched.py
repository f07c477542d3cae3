"""A publisher that sends nothing until its readers have matched it.

A message published before a reader's subscription has matched the writer
never reaches that reader: on a slow host the recorder's subscription to the
controller's commands once matched 344 ms into a lockstep run, and the bag
lacked the commands of the run's start. :class:`MatchedPublisher` holds back
(drops) what would go out before ``readers`` subscriptions have matched, then
publishes everything from then on (it stops looking once they have). The
nodes that use it answer a repeated input again (the hardware node's
lockstep start-up sample until a command comes) or the next one (real time's
start-up handshake), so nothing of the run proper is lost.
"""
from __future__ import annotations


class MatchedPublisher:
    """``publisher`` (an rclpy Publisher) that publishes only once ``readers`` subscriptions
    have matched it (0: at once)."""

    def __init__(self, publisher, readers: int):
        self.publisher = publisher
        self.readers = readers
        self.matched = readers <= 0

    def publish(self, msg) -> bool:
        """Publish ``msg`` if the readers have matched; returns whether it went out."""
        if not self.matched:
            if self.publisher.get_subscription_count() < self.readers:
                return False
            self.matched = True
        self.publisher.publish(msg)
        return True
