"""MatchedPublisher sends nothing until its readers have matched, then everything, and stops
asking the middleware once they have."""
from dd2lm.ros.matched import MatchedPublisher


class CountingPublisher:
    """An rclpy Publisher's two calls: matched subscriptions as scripted, messages kept."""

    def __init__(self, counts):
        self.counts, self.asked, self.sent = list(counts), 0, []

    def get_subscription_count(self):
        self.asked += 1
        return self.counts.pop(0) if self.counts else 99

    def publish(self, msg):
        self.sent.append(msg)


def test_nothing_goes_out_until_the_readers_have_matched_then_everything():
    raw = CountingPublisher([0, 1, 2, 1])  # the hardware node, then the recorder; a reader leaves
    pub = MatchedPublisher(raw, readers=2)
    assert [pub.publish(k) for k in range(5)] == [False, False, True, True, True]
    assert raw.sent == [2, 3, 4] and raw.asked == 3  # once matched it stops asking (and keeps on)


def test_zero_readers_publishes_at_once_without_asking():
    raw = CountingPublisher([])
    pub = MatchedPublisher(raw, readers=0)
    assert pub.publish("a") and raw.sent == ["a"] and raw.asked == 0
