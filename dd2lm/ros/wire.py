"""The stack's control-path messages as CDR bytes, read and written without rclpy objects.

The nodes subscribe raw and publish bytes: turning wire bytes into an rclpy
message (or back) runs Python property setters for every field, which at
1 kHz costs more CPU than the control law itself (``bench.stack_rate``).
The layouts are XCDR1 as ``rmw_fastrtps_cpp`` writes them: a 4-byte
encapsulation header, then fields aligned to their size from the end of it;
strings as uint32 length (NUL included) + bytes + NUL; sequences as uint32
count + elements (an empty sequence adds no padding). Only little-endian
payloads are read (what x86 and ARM hosts write; others are dropped as
malformed). Trailing bytes after the last field are ignored.

Readers validate at the edge (:class:`JointWire`, one per arm, sized from its
joint names): a message with other joint names (or order), the wrong number of values, a NaN or
inf, a value beyond the sanity bounds below, or bytes that do not parse is
turned into None and dropped by the node (never an exception).
"""
from __future__ import annotations

import struct

import numpy as np

from dd2lm_control.interface import JOINT_NAMES, ns
from dd2lm_sim.signals import JointState, Reference

#: Sanity bounds on incoming values: angle [rad], velocity [rad/s], acceleration [rad/s²].
MAX_ANGLE = 100.0
MAX_VELOCITY = 1.0e3
MAX_ACCELERATION = 1.0e6

CDR_LE = b"\x00\x01"  # encapsulation: XCDR1, little endian
_ENC = CDR_LE + b"\x00\x00"
_U32X2 = struct.Struct("<II")
_CLOCK = struct.Struct("<iI")
_DIM_TAIL = struct.Struct("<4I")  # size, stride, data_offset, data count


class CdrReader:
    """Sequential reader of one XCDR1 payload; raises ValueError on anything malformed."""

    def __init__(self, data: bytes):
        if len(data) < 4 or data[:2] != CDR_LE:
            raise ValueError("not a little-endian XCDR1 payload")
        self.data, self.pos = data, 4

    def _align(self, n: int) -> None:
        self.pos += -(self.pos - 4) % n

    def _unpack(self, fmt: str, size: int, align: int):
        self._align(align)
        try:
            out = struct.unpack_from("<" + fmt, self.data, self.pos)
        except struct.error as exc:
            raise ValueError("payload too short") from exc
        self.pos += size
        return out

    def u32(self) -> int:
        return self._unpack("I", 4, 4)[0]

    def time(self) -> int:
        """builtin_interfaces/Time (int32 sec, uint32 nanosec) in ns."""
        sec, nanosec = self._unpack("iI", 8, 4)
        return ns(sec, nanosec)

    def string(self) -> bytes:
        n = self.u32()
        end = self.pos + n
        if end > len(self.data):
            raise ValueError("string past the end")
        raw = self.data[self.pos:end]
        self.pos = end
        return raw[:-1] if raw.endswith(b"\0") else raw

    def strings(self) -> tuple[bytes, ...]:
        return tuple(self.string() for _ in range(self.count(4)))

    def count(self, item_size: int) -> int:
        """A sequence length, checked against what is left of the payload."""
        n = self.u32()
        if n * item_size > len(self.data) - self.pos:
            raise ValueError("sequence past the end")
        return n

    def doubles(self) -> tuple[float, ...]:
        n = self.count(8)
        return self._unpack(f"{n}d", 8 * n, 8) if n else ()

    def header(self) -> int:
        """std_msgs/Header: the stamp in ns (the frame id is skipped)."""
        stamp = self.time()
        self.string()
        return stamp


def _checked(values, n: int, bound: float) -> np.ndarray | None:
    """``values`` as a float array of length n when all are finite and within ±bound."""
    if len(values) != n:
        return None
    for e in values:
        if not -bound <= e <= bound:  # (NaN fails)
            return None
    return np.array(values, float)


def _floats(values, n: int):
    """The first n of ``values`` (a numpy array, list or tuple) as a list or tuple of floats;
    a shorter sequence raises (struct.error), as a wrong-sized message must."""
    return values.tolist()[:n] if isinstance(values, np.ndarray) else values[:n]


def _pad(offset: int, align: int) -> int:
    """Bytes of padding after ``offset`` (counted from the end of the encapsulation header)."""
    return -offset % align


class JointWire:
    """The control-path messages of one arm, its joints named ``names`` (in order).

    The exact layouts our nodes write get one struct each (a few µs to read or write);
    anything else — another writer's padding, trailing bytes — takes the general path
    (:class:`CdrReader`). Readers return None for a message naming other joints, holding
    another number of values, a NaN or inf, or a value beyond the sanity bounds.
    """

    def __init__(self, names):
        self.names = tuple(names)
        if not self.names or len(set(self.names)) != len(self.names):
            raise ValueError(f"joint names {self.names!r} must be distinct and at least one")
        n = self.n = len(self.names)
        self._names = tuple(x.encode() for x in self.names)
        head = b"\x01\x00\x00\x00\x00\x00\x00\x00" + struct.pack("<I", n)  # empty frame id, count
        for x in self._names:
            head += struct.pack("<I", len(x) + 1) + x + b"\x00"
            head += bytes(_pad(8 + len(head), 4))
        off = 8 + len(head)  # offset after the 8-byte stamp, the frame id and the names

        def sequence(off):  # a double sequence's count and padding as bytes; the offset after it
            pad = _pad(off + 4, 8)
            return struct.pack("<I", n) + bytes(pad), off + 4 + pad + 8 * n
        q_count, off_v = sequence(off)
        self._js_head = head + q_count
        self._js_v_count, _ = sequence(off_v)
        self._joint_state = struct.Struct(f"<4siI{len(self._js_head)}s{n}d"
                                          f"{len(self._js_v_count)}s{n}dI")
        # JointTrajectory with one point: the names, points count 1, then q, v, a, effort, time
        q_count, off_v = sequence(off + 4)
        self._ref_head = head + struct.pack("<I", 1) + q_count
        self._ref_v_count, off_a = sequence(off_v)
        self._ref_a_count, _ = sequence(off_a)
        self._reference = struct.Struct(f"<4siI{len(self._ref_head)}s{n}d{len(self._ref_v_count)}s"
                                        f"{n}d{len(self._ref_a_count)}s{n}dIiI")
        self._n_doubles = struct.Struct(f"<{n}d")

    # --- sensor_msgs/JointState ------------------------------------------------------------
    def read_joint_state(self, data: bytes) -> tuple[int, JointState] | None:
        """(stamp [ns], state) of a sensor_msgs/JointState, or None if it is not valid."""
        n = self.n
        if len(data) == self._joint_state.size:
            f = self._joint_state.unpack(data)
            if (f[0][:2] == CDR_LE and f[3] == self._js_head and f[4 + n] == self._js_v_count
                    and f[-1] == 0):
                q = _checked(f[4:4 + n], n, MAX_ANGLE)
                v = _checked(f[5 + n:5 + 2 * n], n, MAX_VELOCITY)
                return None if q is None or v is None else (ns(f[1], f[2]), JointState(q, v))
        try:
            r = CdrReader(data)
            stamp = r.header()
            if r.strings() != self._names:
                return None
            q, v = _checked(r.doubles(), n, MAX_ANGLE), _checked(r.doubles(), n, MAX_VELOCITY)
        except ValueError:
            return None
        if q is None or v is None:
            return None
        return stamp, JointState(q, v)

    def joint_state_angles(self, data: bytes) -> tuple[int, tuple[float, ...]] | None:
        """(stamp [ns], angles [rad]) of a valid sensor_msgs/JointState, without arrays (the
        recorder's ``/tf`` path); None if it is not valid."""
        n = self.n
        if len(data) == self._joint_state.size:
            f = self._joint_state.unpack(data)
            q = f[4:4 + n]
            if (f[0][:2] == CDR_LE and f[3] == self._js_head and f[4 + n] == self._js_v_count
                    and f[-1] == 0 and all(-MAX_ANGLE <= x <= MAX_ANGLE for x in q)):
                return ns(f[1], f[2]), q
        parsed = self.read_joint_state(data)
        return None if parsed is None else (parsed[0], tuple(float(x) for x in parsed[1].q))

    def joint_state_bytes(self, stamp: int, q, v) -> bytes:
        """sensor_msgs/JointState: the joints' names, angles [rad], velocities [rad/s], no effort."""
        sec, nanosec = divmod(stamp, 1_000_000_000)
        n = self.n
        return self._joint_state.pack(_ENC, sec, nanosec, self._js_head, *_floats(q, n),
                                      self._js_v_count, *_floats(v, n), 0)

    # --- trajectory_msgs/JointTrajectory (one point) ----------------------------------------
    def read_reference(self, data: bytes) -> tuple[int, Reference] | None:
        """(stamp [ns], reference) of a one-point trajectory_msgs/JointTrajectory, or None."""
        n = self.n
        if len(data) == self._reference.size:
            f = self._reference.unpack(data)
            if (f[0][:2] == CDR_LE and f[3] == self._ref_head and f[4 + n] == self._ref_v_count
                    and f[5 + 2 * n] == self._ref_a_count and f[6 + 3 * n] == 0):
                q = _checked(f[4:4 + n], n, MAX_ANGLE)
                v = _checked(f[5 + n:5 + 2 * n], n, MAX_VELOCITY)
                a = _checked(f[6 + 2 * n:6 + 3 * n], n, MAX_ACCELERATION)
                if q is None or v is None or a is None:
                    return None
                return ns(f[1], f[2]), Reference(q, v, a)
        try:
            r = CdrReader(data)
            stamp = r.header()
            if r.strings() != self._names or r.count(4) != 1:
                return None
            q = _checked(r.doubles(), n, MAX_ANGLE)
            v = _checked(r.doubles(), n, MAX_VELOCITY)
            a = _checked(r.doubles(), n, MAX_ACCELERATION)
        except ValueError:
            return None
        if q is None or v is None or a is None:
            return None
        return stamp, Reference(q, v, a)

    def reference_bytes(self, stamp: int, ref: Reference) -> bytes:
        """trajectory_msgs/JointTrajectory holding one point (θd, θ̇d, θ̈d; time_from_start 0)."""
        sec, nanosec = divmod(stamp, 1_000_000_000)
        n = self.n
        return self._reference.pack(_ENC, sec, nanosec, self._ref_head, *_floats(ref.q, n),
                                    self._ref_v_count, *_floats(ref.v, n), self._ref_a_count,
                                    *_floats(ref.a, n), 0, 0, 0)

    # --- std_msgs/Float64MultiArray (volts) -------------------------------------------------
    def read_volts(self, data: bytes) -> tuple[str, tuple[float, ...]] | None:
        """(label of the first layout dimension, data) of a std_msgs/Float64MultiArray.

        The values are not checked here: the hardware node's guard rejects (and
        counts) a command of the wrong length or with bad values.
        """
        n = self.n
        if data[:2] == CDR_LE and len(data) >= 12:  # one dimension and n values: inline
            dims, k = _U32X2.unpack_from(data, 4)
            p = 8 + k + (-(8 + k) % 4)
            if dims == 1 and len(data) >= 4 + p + 16:
                size, stride, offset, count = _DIM_TAIL.unpack_from(data, 4 + p)
                p += 16 + (-(p + 16) % 8)
                if count == n and len(data) >= 4 + p + 8 * n:
                    label = data[12:12 + k].rstrip(b"\0").decode("utf-8", "replace")
                    return label, self._n_doubles.unpack_from(data, 4 + p)
        try:
            r = CdrReader(data)
            labels = []
            for _ in range(r.count(12)):
                labels.append(r.string())
                r.u32(), r.u32()  # size, stride
            r.u32()  # data_offset
            values = r.doubles()
        except ValueError:
            return None
        return (labels[0].decode("utf-8", "replace") if labels else ""), values

    def volts_bytes(self, volts, label: str) -> bytes:
        """std_msgs/Float64MultiArray: n volts under one labelled dimension (size n, stride n)."""
        n = self.n
        text = label.encode() + b"\0"
        p = 8 + len(text) + (-(8 + len(text)) % 4)
        return b"".join((_ENC, _U32X2.pack(1, len(text)), text, bytes(p - 8 - len(text)),
                         _DIM_TAIL.pack(n, n, 0, n), bytes(-(p + 16) % 8),
                         self._n_doubles.pack(*_floats(volts, n))))


#: The DD2lm's wire (``joint1, joint2``); the module functions below use it.
DD2LM = JointWire(JOINT_NAMES)
read_joint_state = DD2LM.read_joint_state
joint_state_angles = DD2LM.joint_state_angles
joint_state_bytes = DD2LM.joint_state_bytes
read_reference = DD2LM.read_reference
reference_bytes = DD2LM.reference_bytes
read_volts = DD2LM.read_volts
volts_bytes = DD2LM.volts_bytes


def clock_bytes(stamp_ns: int) -> bytes:
    """rosgraph_msgs/Clock at ``stamp_ns`` [ns] as CDR bytes (int32 sec, uint32 nanosec)."""
    return _ENC + _CLOCK.pack(stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)


def time_msg(stamp_ns: int):
    """builtin_interfaces/Time for ``/clock`` and ``/diagnostics``."""
    from builtin_interfaces.msg import Time
    return Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
