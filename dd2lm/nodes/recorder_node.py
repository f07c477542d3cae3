"""``dd2lm_recorder_node``: every stack topic into a rosbag2 bag (MCAP, ``rosbags``).

Subscriptions are raw (the CDR bytes as they came off the wire), written with
:meth:`dd2lm_control.bag.BagWriter.write_raw`, so recording costs no
deserialisation. The subscriptions are polled (:mod:`.inbox`): every
``poll_period`` the recorder takes everything waiting, from the spin loop itself
(:meth:`StackNode.service`), not from an executor timer, which can stop firing. At 1 kHz, waking for
each of the five messages of a tick cost more CPU than the writing; a poll
wakes once per batch, and the readers' history (``interface.RECORDER_DEPTH``)
holds far more than one poll's worth. Topics: the stack's (:data:`dd2lm_control.interface.TOPICS`),
``/diagnostics``, and ``config``, on which every node publishes its full
parameter set as JSON (latched, so nodes that started first are recorded
too). Bag time is the wall-clock time at which DDS received each message, in
lockstep too; header stamps and labels carry the sampling times. The bag is closed cleanly on
SIGINT/SIGTERM. It is written in closed splits of ``split_period`` seconds
(:class:`dd2lm_control.split_bag.SplitBagWriter`), so a recorder killed with
SIGKILL leaves a bag ``rosbags`` reads up to the last closed split.

The arm for Foxglove and RViz: the bag holds the hardware node's URDF
(``robot_description``) and, computed here from it (:class:`FrameRecorder`,
:mod:`dd2lm_control.tf_frames`), ``/tf`` (each link's transform at a
joint-state sample every 1/``tf_frequency`` of sample time, default 100 Hz, or
at every sample; stamped with the sample, at the sample's bag time) and
``/tf_static`` (the fixed joints, once). They go into the split of their
joint states, so a killed recorder's closed splits have them too.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from dd2lm.ros.parameters import Lockstep, declare, on_set
from dd2lm.ros.runtime import NodeExit, run, stack_node_base
from dd2lm.ros.scheduling import Scheduling
from dd2lm_control import interface
from dd2lm_sim.schema import number, text

NAME = interface.RECORDER_NODE


@dataclass(frozen=True, kw_only=True)
class RecorderParameters(Scheduling, Lockstep):
    bag: str = text("directory of the bag to write (must not exist yet)", default="")
    poll_period: float = number("take what the subscriptions hold this often (a batch per poll "
                                "instead of a wake-up per message)", "s", 0.001, 1.0, default=0.01)
    split_period: float = number("close the bag's current MCAP split after this much wall time "
                                 "(a killed recorder loses at most one split)", "s", 0.05, 3600.0,
                                 default=2.0)
    tf_frequency: float = number("/tf at most this often in sample time: the joint-state sample "
                                 "that starts each 1/tf_frequency window of sample stamps (0: every "
                                 "sample), as robot_state_publisher's publish_frequency", "Hz",
                                 0.0, 1e6, default=100.0)


def _reader_qos(name: str):
    """The recorder's reader of topic ``name``: the latched ones (``config``, the URDF) transient
    local, the others reliable with a second of history at 1 kHz."""
    if name == interface.CONFIG:
        return interface.config_qos(interface.RECORDER_DEPTH)
    if name == interface.ROBOT_DESCRIPTION:
        return interface.description_qos()
    return interface.recorder_qos()


def _ros_type(msgtype: str):
    """The rclpy message class for 'pkg/msg/Name'."""
    import importlib
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class FrameRecorder:
    """``/tf`` and ``/tf_static`` for the bag from ``robot_description`` and ``joint_states``
    (raw CDR, read for the URDF's joints in its order); joint states that came before the URDF
    wait for it (up to ``PENDING``). ``/tf`` at ``frequency`` [Hz] in sample time: the first
    sample whose stamp falls in each window of 1/frequency (every sample for 0); a frame per
    sample at 1 kHz cost the recorder a seventh of its CPU, and a viewer needs far fewer."""
    PENDING = 100_000

    def __init__(self, writer, frequency: float = 0.0):
        self.writer = writer
        self.frames = None
        self.pending: list[tuple[int, bytes]] = []
        self.window_ns = int(round(1e9 / frequency)) if frequency else 1
        self.last_window: int | None = None
        self.written = 0

    def description(self, t_ns: int, data: bytes) -> None:
        from dd2lm.ros.wire import CdrReader, JointWire
        from dd2lm_control.tf_frames import ArmFrames, tf_message_bytes

        if self.frames is not None:
            return
        try:
            self.frames = ArmFrames(CdrReader(data).string().decode())
            self.wire = JointWire(self.frames.joint_names)
        except Exception:  # noqa: BLE001 (a URDF we cannot read: the bag just has no /tf)
            self.frames = None
            return
        self.writer.write_raw(interface.TF_STATIC, t_ns * 1e-9, interface.TF_TYPE,
                              tf_message_bytes(t_ns, self.frames.static))
        pending, self.pending = self.pending, []
        for t, raw in pending:
            self.state(t, raw)

    def state(self, t_ns: int, data: bytes) -> None:
        if self.frames is None:
            if len(self.pending) < self.PENDING:
                self.pending.append((t_ns, data))
            return
        parsed = self.wire.joint_state_angles(data)
        if parsed is None:
            return
        stamp, q = parsed
        window = stamp // self.window_ns     # (a lockstep start repeats sample 0: one frame)
        if window == self.last_window:
            return
        self.last_window = window
        self.writer.write_raw(interface.TF, t_ns * 1e-9, interface.TF_TYPE, self.frames.tf_bytes(stamp, q))
        self.written += 1


class RecorderNode(stack_node_base()):
    PARAMETERS = RecorderParameters

    def __init__(self, argv):
        super().__init__(NAME, namespace=interface.NAMESPACE)
        from dd2lm.ros import qos
        from dd2lm_control.split_bag import SplitBagWriter

        self.params = p = declare(self, self.PARAMETERS, argv)
        on_set(self)
        if not p.bag:
            raise NodeExit("parameter 'bag' is empty: give the directory to write the bag to")
        if Path(p.bag).exists():
            raise NodeExit(f"parameter 'bag' = {p.bag!r}: the directory exists; a bag is "
                           "never overwritten")
        self.publish_config()
        ns = self.get_namespace() if self.get_namespace() != "/" else interface.NAMESPACE
        self.writer = SplitBagWriter(p.bag, namespace=ns, split_period=p.split_period)
        self.counts: dict[str, int] = {}
        self.tf = FrameRecorder(self.writer, p.tf_frequency)
        self._open = True
        self.boxes = []
        for name, msgtype in interface.RECORDED.items():
            profile = qos.profile(_reader_qos(name))
            box = self.inbox().subscribe(_ros_type(msgtype), interface.topic_name(name, ns), profile)
            self.boxes.append((name, msgtype, box))
        self.service_period = p.poll_period
        self._next_poll = 0.0

    def service(self, now: float) -> None:
        """Poll every ``poll_period`` and close a split that is due (see the module's text)."""
        if now >= self._next_poll:
            self._next_poll = now + self.params.poll_period
            self.poll()
            self.writer.roll_if_due()

    def poll(self) -> int:
        """Write every message waiting in the subscriptions, in reception order; their count."""
        batch = []
        for name, msgtype, box in self.boxes:
            batch += [(t, name, msgtype, data) for data, t in box.take()]
        if self._open:
            batch.sort(key=lambda m: m[0])
            for t, name, msgtype, data in batch:
                self.writer.write_raw(name, t * 1e-9, msgtype, data)
                self.counts[name] = self.counts.get(name, 0) + 1
                if name == interface.JOINT_STATES:
                    self.tf.state(t, data)
                elif name == interface.ROBOT_DESCRIPTION:
                    self.tf.description(t, data)
        return len(batch)

    def drain(self, executor, quiet: float = 0.25, limit: float = 10.0):
        """Write what is still queued: poll until nothing came for ``quiet`` s."""
        import time
        end = time.monotonic() + limit
        since = time.monotonic()
        while time.monotonic() < end and time.monotonic() - since <= quiet:
            if self.poll():
                since = time.monotonic()
            time.sleep(0.02)

    def close(self):
        if self._open:
            self.poll()
            self._open = False
            self.writer.close()
            self.get_logger().info("bag closed: " + ", ".join(
                f"{k} {v}" for k, v in sorted(self.counts.items())) + f", /tf {self.tf.written}")


def main() -> int:
    return run(RecorderNode, "dd2lm_recorder_node")


if __name__ == "__main__":
    sys.exit(main())
