"""What one rclpy publish and one round trip cost here: the floor under the stack's tick.

    python -m bench.publish_cost [--messages 3000] [--readers 0,1,2] [--repeats 3]

The stack's lockstep step and real-time tick are chains of publishes and hops
between processes (``bench.stage_trace``). This measures the two links of
such a chain with nothing else in them, with the stack's transport (rclpy
raw bytes, rmw_fastrtps_cpp, EventsExecutor, depth 10, a claimed local ROS
domain): the wall time of ``Publisher.publish`` of a 4-double
Float64MultiArray with 0, 1 or 2 readers in other processes, reliable and
best effort (one message a millisecond; median and p90 over ``--messages``,
each case ``--repeats`` times, the median of each and their range printed),
and the round trip of a message echoed back by another process (p50 / p90 /
p99). The ratio printed beside a publish is to the same publish with no
reader: what each matched reader adds to the publisher's call.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOPIC, ECHO = "bench_publish_cost", "bench_publish_cost_echo"


def _qos(reliable: bool):
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT)


def _payload() -> bytes:
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray

    return serialize_message(Float64MultiArray(data=[0.1, 0.2, 0.3, 0.4]))


def _spin_until(executor, done, limit: float) -> None:
    end = time.monotonic() + limit
    while not done() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)


def reader(reliable: bool, echo: bool, seconds: float) -> None:
    """A child process: a raw subscription (echoing each message back on ECHO if ``echo``)."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from std_msgs.msg import Float64MultiArray

    rclpy.init()
    node = rclpy.create_node(f"bench_reader_{os.getpid()}")
    back = node.create_publisher(Float64MultiArray, ECHO, _qos(reliable)) if echo else None
    node.create_subscription(Float64MultiArray, TOPIC, back.publish if echo else (lambda data: None),
                             _qos(reliable), raw=True)
    executor = EventsExecutor()
    executor.add_node(node)
    _spin_until(executor, lambda: False, seconds)


def _readers(count: int, reliable: bool, echo: bool, env: dict, seconds: float) -> list:
    return [subprocess.Popen([sys.executable, "-m", "bench.publish_cost", "--reader",
                              "reliable" if reliable else "best_effort", "--echo" if echo else "--no-echo",
                              "--seconds", str(seconds)], env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL) for _ in range(count)]


def publish_times(node, executor, readers: int, reliable: bool, messages: int) -> list[float]:
    """Wall times [s] of ``messages`` publishes, one a millisecond, once ``readers`` matched."""
    from std_msgs.msg import Float64MultiArray

    pub = node.create_publisher(Float64MultiArray, TOPIC, _qos(reliable))
    _spin_until(executor, lambda: pub.get_subscription_count() >= readers, 30.0)
    if pub.get_subscription_count() < readers:
        raise SystemExit(f"bench.publish_cost: {pub.get_subscription_count()} of {readers} readers matched")
    time.sleep(0.5)
    raw, times = _payload(), []
    for _ in range(messages):
        t0 = time.perf_counter()
        pub.publish(raw)
        times.append(time.perf_counter() - t0)
        time.sleep(0.001)
    node.destroy_publisher(pub)
    return times[len(times) // 10:]          # (the first tenth: caches, allocation)


def round_trips(node, executor, messages: int) -> list[float]:
    """Round trips [s] to an echoing reader, each message sent when the last came back."""
    from std_msgs.msg import Float64MultiArray

    pub = node.create_publisher(Float64MultiArray, TOPIC, _qos(True))
    raw, trips, sent = _payload(), [], [0.0]

    def back(_data):
        trips.append(time.perf_counter() - sent[0])
        if len(trips) < messages:
            sent[0] = time.perf_counter()
            pub.publish(raw)
    node.create_subscription(Float64MultiArray, ECHO, back, _qos(True), raw=True)
    _spin_until(executor, lambda: pub.get_subscription_count() >= 1, 30.0)
    time.sleep(0.5)
    sent[0] = time.perf_counter()
    pub.publish(raw)
    _spin_until(executor, lambda: len(trips) >= messages, 60.0)
    return trips[len(trips) // 10:]


def _pct(values: list[float], q: int) -> float:
    """The ``q``-th percentile (1-99) of ``values`` [s], in µs."""
    return statistics.quantiles(values, n=100)[q - 1] * 1e6


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--messages", type=int, default=3000, help="publishes per case (default 3000)")
    ap.add_argument("--readers", default="0,1,2", help="reader counts (default 0,1,2)")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each case (default 3)")
    ap.add_argument("--reader", choices=("reliable", "best_effort"), help=argparse.SUPPRESS)
    ap.add_argument("--echo", action=argparse.BooleanOptionalAction, default=False, help=argparse.SUPPRESS)
    ap.add_argument("--seconds", type=float, default=60.0, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.reader:
        reader(args.reader == "reliable", args.echo, args.seconds)
        return
    import rclpy
    from rclpy.experimental import EventsExecutor

    from dd2lm.stack.launcher import claim_domain, stack_env

    domain, lock = claim_domain()
    env = stack_env(domain)
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE",
                                            "RMW_IMPLEMENTATION")})
    rclpy.init()
    node = rclpy.create_node("bench_publisher")
    executor = EventsExecutor()
    executor.add_node(node)
    counts = [int(c) for c in args.readers.split(",")]
    print(f"rclpy publish, raw 4-double Float64MultiArray, depth 10, ROS domain {domain}; "
          f"{args.messages} messages per run, {args.repeats} runs per case [µs]")
    for reliable in (True, False):
        base = None
        for count in counts:
            p50s, p90s = [], []
            for _ in range(args.repeats):
                children = _readers(count, reliable, False, env, 60.0)
                try:
                    times = publish_times(node, executor, count, reliable, args.messages)
                finally:
                    for child in children:
                        child.terminate()
                        child.wait()
                p50s.append(statistics.median(times) * 1e6)
                p90s.append(_pct(times, 90))
            p50 = statistics.median(p50s)
            base = p50 if count == 0 else base
            ratio = f"; ratio to no reader {p50 / base:.2f}" if base and count else ""
            print(f"  {'reliable' if reliable else 'best effort':11s} {count} reader(s): publish p50 "
                  f"{p50:6.1f} (runs {min(p50s):.1f}-{max(p50s):.1f}), p90 {statistics.median(p90s):6.1f}{ratio}")
    children = _readers(1, True, True, env, 120.0)
    try:
        trips = round_trips(node, executor, args.messages)
    finally:
        for child in children:
            child.terminate()
            child.wait()
    print(f"  round trip to an echoing process (reliable): p50 {_pct(trips, 50):.0f}, p90 {_pct(trips, 90):.0f}, "
          f"p99 {_pct(trips, 99):.0f} µs over {len(trips)} ({1e6 / _pct(trips, 50):.0f} per second at the p50)")
    lock.close()


if __name__ == "__main__":
    main()
