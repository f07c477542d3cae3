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

Readers validate at the edge: a message with other joint names than
``joint1, joint2`` (in that order), the wrong number of values, a NaN or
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
_NAMES = tuple(n.encode() for n in JOINT_NAMES)

# The exact layouts our own nodes write (little endian, empty frame id, joints
# ``joint1, joint2`` — 6 characters, NUL and one byte of padding each — two
# values per field, zero padding): one struct each, so reading and writing
# them costs a few µs. Anything else takes the general path (CdrReader).
_ENC = CDR_LE + b"\x00\x00"
_FRAME_AND_NAMES = (b"\x01\x00\x00\x00\x00\x00\x00\x00\x02\x00\x00\x00"
                    + b"".join(struct.pack("<I", len(n) + 1) + n + b"\x00\x00" for n in _NAMES))
_TWO = struct.pack("<I", 2) + bytes(4)  # count 2, then padding to the next double
_JOINT_STATE = struct.Struct("<4siI40s2d8s2dI")
_JS_MID = _FRAME_AND_NAMES + struct.pack("<I", 2)
_REFERENCE = struct.Struct("<4siI48s2d8s2d8s2dIiI")
_REF_MID = _FRAME_AND_NAMES + struct.pack("<I", 1) + _TWO
_U32X2 = struct.Struct("<II")
_DIM_TAIL = struct.Struct("<4I")  # size, stride, data_offset, data count
_TWO_DOUBLES = struct.Struct("<2d")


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


def _pair(values, bound: float) -> np.ndarray | None:
    """``values`` as a float array of length 2 when both are finite and within ±bound."""
    if len(values) != 2:
        return None
    x = np.array(values, float)
    return x if -bound <= x[0] <= bound and -bound <= x[1] <= bound else None  # NaN fails


def read_joint_state(data: bytes) -> tuple[int, JointState] | None:
    """(stamp [ns], state) of a sensor_msgs/JointState, or None if it is not valid."""
    if len(data) == _JOINT_STATE.size:
        enc, sec, nanosec, mid, q0, q1, two, v0, v1, effort = _JOINT_STATE.unpack(data)
        if enc[:2] == CDR_LE and mid == _JS_MID and two == _TWO and effort == 0:
            q, v = _pair((q0, q1), MAX_ANGLE), _pair((v0, v1), MAX_VELOCITY)
            return None if q is None or v is None else (ns(sec, nanosec), JointState(q, v))
    try:
        r = CdrReader(data)
        stamp = r.header()
        if r.strings() != _NAMES:
            return None
        q, v = _pair(r.doubles(), MAX_ANGLE), _pair(r.doubles(), MAX_VELOCITY)
    except ValueError:
        return None
    if q is None or v is None:
        return None
    return stamp, JointState(q, v)


def joint_state_angles(data: bytes) -> tuple[int, tuple[float, float]] | None:
    """(stamp [ns], (q1, q2) [rad]) of a valid sensor_msgs/JointState, without arrays (the
    recorder's ``/tf`` path); None if it is not valid."""
    if len(data) == _JOINT_STATE.size:
        enc, sec, nanosec, mid, q0, q1, two, v0, v1, effort = _JOINT_STATE.unpack(data)
        if (enc[:2] == CDR_LE and mid == _JS_MID and two == _TWO and effort == 0
                and -MAX_ANGLE <= q0 <= MAX_ANGLE and -MAX_ANGLE <= q1 <= MAX_ANGLE):
            return ns(sec, nanosec), (q0, q1)
    parsed = read_joint_state(data)
    return None if parsed is None else (parsed[0], (float(parsed[1].q[0]), float(parsed[1].q[1])))


def joint_state_bytes(stamp: int, q, v) -> bytes:
    """sensor_msgs/JointState: ``joint1, joint2``, angles [rad], velocities [rad/s], no effort."""
    sec, nanosec = divmod(stamp, 1_000_000_000)
    return _JOINT_STATE.pack(_ENC, sec, nanosec, _JS_MID, q[0], q[1], _TWO, v[0], v[1], 0)


def read_reference(data: bytes) -> tuple[int, Reference] | None:
    """(stamp [ns], reference) of a one-point trajectory_msgs/JointTrajectory, or None."""
    if len(data) == _REFERENCE.size:
        enc, sec, nanosec, mid, q0, q1, t1, v0, v1, t2, a0, a1, effort, _, _ = _REFERENCE.unpack(data)
        if enc[:2] == CDR_LE and mid == _REF_MID and t1 == t2 == _TWO and effort == 0:
            q, v = _pair((q0, q1), MAX_ANGLE), _pair((v0, v1), MAX_VELOCITY)
            a = _pair((a0, a1), MAX_ACCELERATION)
            if q is None or v is None or a is None:
                return None
            return ns(sec, nanosec), Reference(q, v, a)
    try:
        r = CdrReader(data)
        stamp = r.header()
        if r.strings() != _NAMES or r.count(4) != 1:
            return None
        q = _pair(r.doubles(), MAX_ANGLE)
        v = _pair(r.doubles(), MAX_VELOCITY)
        a = _pair(r.doubles(), MAX_ACCELERATION)
    except ValueError:
        return None
    if q is None or v is None or a is None:
        return None
    return stamp, Reference(q, v, a)


def reference_bytes(stamp: int, ref: Reference) -> bytes:
    """trajectory_msgs/JointTrajectory holding one point (θd, θ̇d, θ̈d; time_from_start 0)."""
    sec, nanosec = divmod(stamp, 1_000_000_000)
    q, v, a = ref.q, ref.v, ref.a
    return _REFERENCE.pack(_ENC, sec, nanosec, _REF_MID, q[0], q[1], _TWO, v[0], v[1], _TWO,
                           a[0], a[1], 0, 0, 0)


def read_volts(data: bytes) -> tuple[str, tuple[float, ...]] | None:
    """(label of the first layout dimension, data) of a std_msgs/Float64MultiArray.

    The values are not checked here: the hardware node's guard rejects (and
    counts) a command of the wrong length or with bad values.
    """
    if data[:2] == CDR_LE and len(data) >= 12:  # one dimension and two values: inline
        dims, n = _U32X2.unpack_from(data, 4)
        p = 8 + n + (-(8 + n) % 4)
        if dims == 1 and len(data) >= 4 + p + 16:
            size, stride, offset, count = _DIM_TAIL.unpack_from(data, 4 + p)
            p += 16 + (-(p + 16) % 8)
            if count == 2 and len(data) >= 4 + p + 16:
                label = data[12:12 + n].rstrip(b"\0").decode("utf-8", "replace")
                return label, _TWO_DOUBLES.unpack_from(data, 4 + p)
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


def volts_bytes(volts, label: str) -> bytes:
    """std_msgs/Float64MultiArray: two volts under one labelled dimension (size 2, stride 2)."""
    text = label.encode() + b"\0"
    p = 8 + len(text) + (-(8 + len(text)) % 4)
    return b"".join((_ENC, _U32X2.pack(1, len(text)), text, bytes(p - 8 - len(text)),
                     _DIM_TAIL.pack(2, 2, 0, 2), bytes(-(p + 16) % 8),
                     _TWO_DOUBLES.pack(volts[0], volts[1])))


def time_msg(stamp_ns: int):
    """builtin_interfaces/Time for ``/clock`` and ``/diagnostics``."""
    from builtin_interfaces.msg import Time
    return Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
