"""Bond graph of a planar serial chain of rigid bodies with parallel joint axes.

The general form of the n-link pattern (:mod:`nlink`, thesis §2.3.2): link i
is a rigid body of mass m_i and inertia J_i about the joint axis direction
through its centre of mass, on the absolute angular-velocity junction vta_i
(for link 1 the joint's own vtr1). A point fixed on link i at offset
r = (rx, ry) from joint i's axis (in the plane's axes x, y with every joint
at zero) moves at the velocity of joint i's axis plus α̇_i·(−rx sin α_i −
ry cos α_i, rx cos α_i − ry sin α_i), α_i = s_1·th_1 + … + s_i·th_i the
link's absolute angle: modulated transformers turn vta_i into those
contributions and 0 junctions add them along the chain, for the centre of
mass and for the axis of joint i + 1. s_i = ±1 is the sense of joint i's
axis against the plane's normal (joint 1's axis): a TF of modulus −1 flips
the relative velocity vtr_i of a joint whose axis points the other way.
Gravity (its component in the plane, along −y) is Se:−m_i·g on every
vertical centre-of-mass velocity. Each joint is driven by a torque source
``tau_i`` or by a voltage-driven d.c. motor (Se:u_i, optional amplifier
TF:gain_i, R:ra_i, GY:k2_i) with viscous friction R:b_i.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

#: below this a length [m] (an offset) counts as zero: the term is left out of the file
TINY_LENGTH = 1e-12
#: keys of one joint's motor block: torque constant [N·m/A], armature resistance [Ω],
#: viscous joint friction [N·m·s/rad], amplifier voltage gain [V/V]
MOTOR_KEYS = ("k2", "ra", "b", "gain")


@dataclass(frozen=True)
class PlanarLink:
    """One moving body of the chain, everything measured with every joint at zero.

    ``joint``: the joint that moves it (its name becomes the model joint's ``name``);
    ``mass`` [kg]; ``inertia`` [kg·m²] about the axis direction through the centre of
    mass; ``com`` [m]: centre of mass from the joint's axis in the plane's (x, y);
    ``next_axis`` [m]: the next joint's axis from this one's (None for the last link);
    ``sense``: +1 if the joint's axis is the plane's normal, −1 if it points the other way.
    """
    joint: str
    mass: float
    inertia: float
    com: tuple[float, float]
    next_axis: tuple[float, float] | None = None
    sense: int = 1


#: significant digits of the numbers written (drops float noise such as 0.35500000000000004)
DIGITS = 12


def _number(value: float) -> float:
    """A plain float for the YAML file (numpy scalars do not dump), to :data:`DIGITS` digits."""
    return float(f"{float(value):.{DIGITS}g}")


class _Builder:
    """The model data being built: parameters, elements, bonds."""

    def __init__(self):
        self.params: dict[str, float] = {}
        self.el: dict[str, dict] = {}
        self.bonds: list = []

    def param(self, name: str, value: float) -> str:
        self.params[name] = _number(value)
        return name

    def rotation_rate(self, i: int, r: tuple[float, float], label: str, alpha: str) -> dict:
        """Moduli (x, y) of d/dα (R(α)·r), the parameters r named ``<label>x<i>``, ``<label>y<i>``."""
        rx = self.param(f"{label}x{i}", r[0]) if abs(r[0]) > TINY_LENGTH else None
        ry = self.param(f"{label}y{i}", r[1]) if abs(r[1]) > TINY_LENGTH else None
        sin, cos = f"sin({alpha})", f"cos({alpha})"
        return {"x": _sum([(-1, rx, sin), (-1, ry, cos)]), "y": _sum([(1, rx, cos), (-1, ry, sin)])}

    def point(self, i: int, r, what: str, base: dict | None, alpha: str) -> dict | None:
        """1 junctions (x, y) whose flows are the velocity of the point of link i at offset
        ``r`` from joint i's axis (``base``: that axis' junctions, None at the fixed base)."""
        if abs(r[0]) <= TINY_LENGTH and abs(r[1]) <= TINY_LENGTH:
            return base
        moduli = self.rotation_rate(i, r, "c" if what == "c" else "d", alpha)
        out = {}
        for axis in ("x", "y"):
            tf, junction = f"t{what}{axis}{i}", f"v{what}{axis}{i}"
            self.el[tf] = {"type": "MTF", "modulus": moduli[axis]}
            self.el[junction] = {"type": "1"}
            self.bonds.append([self.velocity(i), tf])
            if base is None:
                self.bonds.append([tf, junction])
            else:
                add = f"s{what}{axis}{i}"
                self.el[add] = {"type": "0"}
                self.bonds += [[tf, add], [base[axis], add], [add, junction]]
            out[axis] = junction
        return out

    @staticmethod
    def velocity(i: int) -> str:
        """Junction of link i's absolute angular velocity."""
        return "vtr1" if i == 1 else f"vta{i}"


def _sum(terms) -> str:
    """``±name*trig`` terms joined (a term whose name is None is left out)."""
    out = ""
    for sign, name, trig in terms:
        if name is None:
            continue
        if out:
            out += (" - " if sign < 0 else " + ") + f"{name}*{trig}"
        else:
            out = ("-" if sign < 0 else "") + f"{name}*{trig}"
    return out


def planar_chain(links: Sequence[PlanarLink], *, gravity: float | None = None,
                 motors: Sequence[Mapping[str, float]] | None = None,
                 name: str = "planar_chain", description: str | None = None) -> dict:
    """Model data (the YAML schema) of the chain ``links``, joint 1's axis the plane's normal.

    ``gravity`` [m/s²]: the gravity component in the plane, along −y (None: none);
    ``motors``: one mapping per joint with ``k2``, ``ra``, optional ``b`` and ``gain``
    (:data:`MOTOR_KEYS`), or None for torque inputs ``tau_i``.
    """
    n = len(links)
    if n < 1:
        raise ValueError("a chain needs at least one link")
    if motors is not None and len(motors) != n:
        raise ValueError(f"need one motor per joint: {n} joints, {len(motors)} motors")
    b = _Builder()
    for i in range(1, n + 1):                   # states first: h1..hn, th1..thn
        b.el[f"h{i}"] = {"type": "I", "inertia": f"J{i}"}
    for i in range(1, n + 1):
        b.el[f"th{i}"] = {"type": "C", "compliance": 1}
    if gravity is not None:
        b.param("g", gravity)
    outputs: dict[str, str] = {}
    joints: list[dict] = []
    axis = None                                  # junctions of joint i's axis velocity
    alpha = ""
    for i, link in enumerate(links, start=1):
        if link.sense not in (1, -1):
            raise ValueError(f"joint '{link.joint}': sense must be +1 or -1, got {link.sense!r}")
        if i == 1 and link.sense != 1:
            raise ValueError(f"joint '{link.joint}': the first joint's axis is the plane's normal")
        b.param(f"J{i}", link.inertia)
        alpha += ("" if i == 1 else (" + " if link.sense > 0 else " - ")) + f"th{i}"
        vtr, w = f"vtr{i}", b.velocity(i)
        b.el[vtr] = {"type": "1"}
        if i > 1:
            et = f"et{i}"
            b.el[w], b.el[et] = {"type": "1"}, {"type": "0"}
            if link.sense > 0:
                b.bonds.append([vtr, et])
            else:
                b.el[f"sg{i}"] = {"type": "TF", "modulus": -1}
                b.bonds += [[vtr, f"sg{i}"], [f"sg{i}", et]]
            b.bonds += [[b.velocity(i - 1), et], [et, w]]
        b.bonds += [[w, f"h{i}"], [vtr, f"th{i}", "active"]]
        joints.append(_actuator(b, i, link.joint, None if motors is None else motors[i - 1]))
        com = b.point(i, link.com, "c", axis, alpha)
        if link.mass > 0 and com is not None:
            m = b.param(f"m{i}", link.mass)
            for ax in ("x", "y"):
                b.el[f"mc{ax}{i}"] = {"type": "I", "inertia": m}
                b.bonds.append([com[ax], f"mc{ax}{i}"])
            if gravity is not None:
                b.el[f"gc{i}"] = {"type": "Se", "effort": f"-{m}*g"}
                b.bonds.append([f"gc{i}", com["y"]])
        if i < n:
            if link.next_axis is None:
                raise ValueError(f"joint '{link.joint}': link {i} needs next_axis (not the last link)")
            axis = b.point(i, link.next_axis, "j", axis, alpha)
        outputs[f"w{i}"] = vtr
        outputs[f"wa{i}"] = w
    for i in range(1, n + 1):
        outputs[f"th{i}"] = f"th{i}"
    data = {"name": name}
    if description:
        data["description"] = description
    data.update(parameters=b.params, elements=b.el, bonds=b.bonds, outputs=outputs, joints=joints)
    return data


def _actuator(b: _Builder, i: int, joint: str, motor: Mapping[str, float] | None) -> dict:
    vtr = f"vtr{i}"
    if motor is None:
        b.el[f"tau{i}"] = {"type": "Se"}
        b.bonds.append([f"tau{i}", vtr])
        return {"name": joint, "angle": f"th{i}", "velocity": vtr, "actuator": f"tau{i}"}
    b.el[f"u{i}"], b.el[f"i{i}"] = {"type": "Se"}, {"type": "1"}
    b.el[f"ra{i}"] = {"type": "R", "resistance": b.param(f"ra_{i}", motor["ra"])}
    b.el[f"k{i}"] = {"type": "GY", "modulus": b.param(f"k2_{i}", motor["k2"])}
    if motor.get("gain") is not None:
        # the engine's TF: e_in = modulus·e_out, so motor volts = gain·u for modulus 1/gain
        b.el[f"amp{i}"] = {"type": "TF", "modulus": "1/" + b.param(f"gain_{i}", motor["gain"])}
        b.bonds += [[f"u{i}", f"amp{i}"], [f"amp{i}", f"i{i}"]]
    else:
        b.bonds.append([f"u{i}", f"i{i}"])
    b.bonds += [[f"i{i}", f"ra{i}"], [f"i{i}", f"k{i}"], [f"k{i}", vtr]]
    entry = {"name": joint, "angle": f"th{i}", "velocity": vtr, "actuator": f"k{i}"}
    if motor.get("b"):
        b.el[f"rb{i}"] = {"type": "R", "resistance": b.param(f"b_{i}", motor["b"])}
        b.bonds.append([vtr, f"rb{i}"])
        entry["friction"] = [f"rb{i}"]
    return entry
