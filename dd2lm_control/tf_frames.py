"""The arm's coordinate frames for a bag's ``/tf`` and ``/tf_static``, from its URDF (no ROS).

As robot_state_publisher does: one transform parent link -> child link per
URDF joint, the revolute ones on ``/tf`` at every joint-state sample, the
fixed ones once on ``/tf_static``. The kinematics are the URDF's as Pinocchio
parses it (``pinocchio.buildModelFromXML``): for a joint j moving link c on
link p, T(p->c) = F_p⁻¹ · M_j · R(axis_j, q_j) · F_c, with F the links' frame
placements on their joints and M_j the joint's placement, all taken from the
Pinocchio model once. With (s, c) = (sin q_j/2, cos q_j/2) the rotation
of T is linear and its translation quadratic in (s, c), so per sample each
joint is two small constant maps of (s, c) and (s², sc, c²), in plain
floats (a Pinocchio forward-kinematics call per sample cost more than the
recorder's whole poll; the two are tested equal).

:func:`tf_message_bytes` writes a tf2_msgs/msg/TFMessage as CDR bytes
(the layout rosbags' typestore serialises, tested byte for byte against
it): the recorder writes ``/tf`` next to ``joint_states`` without
deserialising anything.
"""
from __future__ import annotations

import math
import struct
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Sequence

import numpy as np

Vec = tuple[float, float, float]
Quat = tuple[float, float, float, float]  # (x, y, z, w)


@dataclass(frozen=True)
class Transform:
    """One parent -> child transform: translation [m] and rotation quaternion (x, y, z, w)."""
    parent: str
    child: str
    translation: Vec
    rotation: Quat


def _quat(rotation: np.ndarray) -> Quat:
    import pinocchio as pin
    x, y, z, w = pin.Quaternion(np.asarray(rotation)).coeffs()
    return (float(x), float(y), float(z), float(w))


def _mul(a: Quat, b: Quat) -> Quat:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def _rotate(q: Quat, v: Vec) -> Vec:
    x, y, z, w = q
    vx, vy, vz = v
    # v + 2w (u × v) + 2 u × (u × v), u = (x, y, z)
    cx, cy, cz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    dx, dy, dz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    return (vx + 2 * (w * cx + dx), vy + 2 * (w * cy + dy), vz + 2 * (w * cz + dz))


@dataclass(frozen=True)
class _Moving:
    parent: str
    child: str
    index: int          # the joint's entry in q
    pre_t: Vec          # F_p⁻¹ · M_j
    pre_q: Quat
    axis: Vec
    post_t: Vec         # F_c
    post_q: Quat


def _pose(m: _Moving, s: float, c: float) -> tuple[Vec, Quat]:
    """T(p->c) of joint ``m`` for the rotation (axis·s, c), composed in full."""
    turn = _mul(m.pre_q, (m.axis[0] * s, m.axis[1] * s, m.axis[2] * s, c))
    t = _rotate(turn, m.post_t)
    return (m.pre_t[0] + t[0], m.pre_t[1] + t[1], m.pre_t[2] + t[2]), _mul(turn, m.post_q)


def _quadratic_form(m: _Moving):
    """(rs, rc, tss, tsc, tcc): rotation = rs·s + rc·c, translation = tss·s² + tsc·sc +
    tcc·c² on the unit circle s² + c² = 1, from :func:`_pose` at (s, c) = (0, 0), (1, 0),
    (0, 1), (1, 1) (exact: the rotation is linear in (s, c), the translation a constant
    plus a quadratic form, and the constant is its value at (0, 0) times s² + c²)."""
    (t00, _), (t10, r10), (t01, r01), (t11, _) = (_pose(m, s, c) for s, c in ((0.0, 0.0), (1.0, 0.0),
                                                                               (0.0, 1.0), (1.0, 1.0)))
    tsc = tuple(a - b - x + y for a, b, x, y in zip(t11, t10, t01, t00))
    return r10, r01, t10, tsc, t01


class ArmFrames:
    """The frames of the robot described by ``urdf_text`` (revolute and fixed joints)."""

    def __init__(self, urdf_text: str):
        import pinocchio as pin

        self.model = model = pin.buildModelFromXML(urdf_text)
        data = model.createData()
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        joints = ET.fromstring(urdf_text).findall("joint")
        self.links = tuple(link.get("name") for link in ET.fromstring(urdf_text).findall("link"))
        self.joint_names = tuple(model.names[1:])
        moving, static = [], []
        for joint in joints:
            kind, name = joint.get("type"), joint.get("name")
            parent, child = joint.find("parent").get("link"), joint.find("child").get("link")
            fp, fc = (model.frames[model.getFrameId(n, pin.FrameType.BODY)] for n in (parent, child))
            if kind == "fixed":
                m = data.oMf[model.getFrameId(parent, pin.FrameType.BODY)].actInv(
                    data.oMf[model.getFrameId(child, pin.FrameType.BODY)])
                static.append(Transform(parent, child, tuple(map(float, m.translation)), _quat(m.rotation)))
                continue
            if kind not in ("revolute", "continuous"):
                raise ValueError(f"URDF joint {name}: type {kind} (only revolute, continuous and fixed)")
            j = model.getJointId(name)
            pre = fp.placement.inverse() * model.jointPlacements[j]
            axis = np.array([float(a) for a in joint.find("axis").get("xyz", "1 0 0").split()])
            axis = tuple(map(float, axis / np.linalg.norm(axis)))
            moving.append(_Moving(parent, child, model.joints[j].idx_v, tuple(map(float, pre.translation)),
                                  _quat(pre.rotation), axis, tuple(map(float, fc.placement.translation)),
                                  _quat(fc.placement.rotation)))
        self._moving = tuple(moving)
        self.static = tuple(static)
        self._packer = _Packer(self.moving)
        self._forms = tuple((m.index, *_quadratic_form(m)) for m in moving)

    @property
    def moving(self) -> tuple[tuple[str, str], ...]:
        """(parent, child) of each revolute joint, the order of :meth:`transforms`."""
        return tuple((m.parent, m.child) for m in self._moving)

    def poses(self, q: Sequence[float]) -> list[tuple[Vec, Quat]]:
        """(translation, rotation) of each revolute joint's child in its parent at ``q`` [rad]."""
        out = []
        for index, rs, rc, tss, tsc, tcc in self._forms:
            half = 0.5 * float(q[index])
            s, c = math.sin(half), math.cos(half)
            ss, sc, cc = s * s, s * c, c * c
            out.append(((tss[0] * ss + tsc[0] * sc + tcc[0] * cc,
                         tss[1] * ss + tsc[1] * sc + tcc[1] * cc,
                         tss[2] * ss + tsc[2] * sc + tcc[2] * cc),
                        (rs[0] * s + rc[0] * c, rs[1] * s + rc[1] * c, rs[2] * s + rc[2] * c,
                         rs[3] * s + rc[3] * c)))
        return out

    def transforms(self, q: Sequence[float]) -> list[Transform]:
        """The revolute joints' transforms at joint angles ``q`` [rad]."""
        return [Transform(p, c, t, r) for (p, c), (t, r) in zip(self.moving, self.poses(q))]

    def tf_bytes(self, stamp_ns: int, q: Sequence[float]) -> bytes:
        """The ``/tf`` message of the sample stamped ``stamp_ns`` at ``q`` [rad]: the bytes of
        :func:`tf_message_bytes` of :meth:`transforms`, packed in one go."""
        return self._packer.pack(stamp_ns, self.poses(q))


# --- CDR of tf2_msgs/msg/TFMessage ------------------------------------------------------------
def _string(out: bytearray, text: str) -> None:
    raw = text.encode() + b"\0"
    _align(out, 4)
    out += struct.pack("<I", len(raw)) + raw


def _align(out: bytearray, n: int) -> None:
    out += b"\0" * ((-(len(out) - 4)) % n)  # (offsets count after the 4-byte encapsulation header)


class _Packer:
    """One ``struct`` for a TFMessage of fixed frame names: the same bytes as
    :func:`tf_message_bytes` (the names and their padding are constants)."""

    def __init__(self, names: Sequence[tuple[str, str]]):
        fmt, pos = ["<4sI"], 8
        self._names = []
        for parent, child in names:
            for pad_to, size, part in ((4, 8, "iI"), (4, None, parent), (4, None, child), (8, 56, "7d")):
                pad = (-(pos - 4)) % pad_to
                fmt.append(f"{pad}x" if pad else "")
                pos += pad
                if size is None:
                    raw = part.encode() + b"\0"
                    fmt.append(f"I{len(raw)}s")
                    pos += 4 + len(raw)
                    self._names.append((len(raw), raw))
                else:
                    fmt.append(part)
                    pos += size
        self._struct = struct.Struct("".join(fmt))
        self._count = len(names)

    def pack(self, stamp_ns: int, poses) -> bytes:
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        args = [b"\x00\x01\x00\x00", self._count]
        for k, (t, r) in enumerate(poses):
            (n1, p), (n2, c) = self._names[2 * k], self._names[2 * k + 1]
            args += (sec, nanosec, n1, p, n2, c, *t, *r)
        return self._struct.pack(*args)


def tf_message_bytes(stamp_ns: int, transforms: Sequence[Transform]) -> bytes:
    """A tf2_msgs/msg/TFMessage, CDR little endian, every transform stamped ``stamp_ns``."""
    out = bytearray(b"\x00\x01\x00\x00")
    out += struct.pack("<I", len(transforms))
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    for tr in transforms:
        _align(out, 4)
        out += struct.pack("<iI", sec, nanosec)
        _string(out, tr.parent)
        _string(out, tr.child)
        _align(out, 8)
        out += struct.pack("<7d", *tr.translation, *tr.rotation)
    return bytes(out)
