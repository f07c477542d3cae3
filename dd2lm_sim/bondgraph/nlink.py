"""Planar n-link arm as a bond graph (Gawthrop's pattern, §2.3.2, figures 2.24-2.26).

Link i is a uniform rod (mass m_i, length l_i, J = m_i l_i²/12 about its
mid-length centre of mass) on the absolute angular-velocity junction w_i.
Modulated transformers with moduli −r·sin α_i and r·cos α_i (α_i = th_1 +
… + th_i, the absolute angle) turn w_i into velocity contributions; 0
junctions add them along the chain, so the tip velocity of link i feeds
both the centre of mass and the tip of link i + 1 (eq 2.25-2.28). The
relative joint velocity vtr_i = w_i − w_{i−1} comes from a 0 junction
(figure 2.25); the joint angle th_i is a unit C on an active bond from it.
Each joint is driven by a torque source ``tau_i`` or, with motors, by a
voltage-driven d.c. motor (Se:v_i, R:ra_i, GY:k2_i) with viscous friction
R:b_i; with gravity, Se:−m·g acts on every vertical velocity (vertical
plane, gravity along −y). Optional point masses sit at link tips.
"""
from __future__ import annotations

from typing import Sequence

G_STANDARD = 9.80665  # standard gravity [m/s²]


def planar_arm(lengths: Sequence[float], masses: Sequence[float], *,
               tip_masses: Sequence[float] | None = None, gravity: float | None = None,
               motors: dict[str, Sequence[float]] | None = None, name: str | None = None) -> dict:
    """Model data (the YAML schema) of a planar arm with ``len(lengths)`` links.

    ``lengths`` [m] and ``masses`` [kg] per link; ``tip_masses`` [kg] at the
    end of links 1 … n−1 (e.g. the next motor); ``gravity`` g [m/s²] or None
    for a horizontal arm; ``motors`` {'k2': …, 'ra': …, 'b': …} per joint
    [N·m/A, Ω, N·m·s/rad] or None for torque inputs ``tau_i``.
    """
    n = len(lengths)
    if n < 1 or len(masses) != n:
        raise ValueError(f"need one mass per link: {n} lengths, {len(masses)} masses")
    tips = [] if tip_masses is None else [float(t) for t in tip_masses]
    if len(tips) > max(n - 1, 0):
        raise ValueError(f"tip_masses: at most {n - 1} values (links 1 … n−1), got {len(tips)}")
    params: dict[str, float] = {}
    el: dict[str, dict] = {}
    bonds: list = []
    outputs: dict[str, str] = {}
    joints: list[dict] = []
    if gravity is not None:
        params["g"] = float(gravity)
    for i in range(1, n + 1):                  # states first: h1..hn, th1..thn
        el[f"h{i}"] = {"type": "I", "inertia": f"m{i}*l{i}**2/12"}
    for i in range(1, n + 1):
        el[f"th{i}"] = {"type": "C", "compliance": 1}
    for i in range(1, n + 1):
        params[f"l{i}"], params[f"m{i}"] = float(lengths[i - 1]), float(masses[i - 1])
        alpha = " + ".join(f"th{k}" for k in range(1, i + 1))
        w = f"w{i}"
        el[w] = {"type": "1"}
        bonds.append([w, f"h{i}"])
        if i == 1:
            vtr = w
        else:
            vtr, et = f"vtr{i}", f"et{i}"
            el[vtr], el[et] = {"type": "1"}, {"type": "0"}
            bonds += [[vtr, et], [f"w{i - 1}", et], [et, w]]
        bonds.append([vtr, f"th{i}", "active"])
        _actuator(i, vtr, el, bonds, params, motors, joints)
        for axis, trig, sign in (("x", "sin", "-"), ("y", "cos", "")):
            _velocity(el, bonds, params, i, axis, f"{sign}l{i}/2*{trig}({alpha})", "c",
                      f"m{i}", gravity)
            if i < n:
                _velocity(el, bonds, params, i, axis, f"{sign}l{i}*{trig}({alpha})", "t",
                          f"mt{i}" if len(tips) >= i else None, gravity)
        if len(tips) >= i:
            params[f"mt{i}"] = float(tips[i - 1])
        outputs[f"dth{i}"] = vtr
        outputs[f"th{i}"] = f"th{i}"
    return {"name": name or f"planar_{n}link", "parameters": params, "elements": el,
            "bonds": bonds, "outputs": outputs, "joints": joints}


def _velocity(el, bonds, params, i, axis, modulus, what, mass, gravity):
    """Velocity of link i's centre ('c') or tip ('t') along ``axis``: own part + previous tip."""
    tf, junction = f"t{what}{axis}{i}", f"v{what}{axis}{i}"
    el[tf] = {"type": "MTF", "modulus": modulus}
    el[junction] = {"type": "1"}
    bonds.append([f"w{i}", tf])
    prev_tip = f"vt{axis}{i - 1}"
    if i == 1:
        bonds.append([tf, junction])
    else:
        add = f"s{what}{axis}{i}"
        el[add] = {"type": "0"}
        bonds += [[tf, add], [prev_tip, add], [add, junction]]
    if mass is not None:
        el[f"m{what}{axis}{i}"] = {"type": "I", "inertia": mass}
        bonds.append([junction, f"m{what}{axis}{i}"])
        if gravity is not None and axis == "y":
            el[f"g{what}{i}"] = {"type": "Se", "effort": f"-{mass}*g"}
            bonds.append([f"g{what}{i}", junction])


def _actuator(i, vtr, el, bonds, params, motors, joints):
    if motors is None:
        el[f"tau{i}"] = {"type": "Se"}
        bonds.append([f"tau{i}", vtr])
        joints.append({"angle": f"th{i}", "velocity": vtr, "actuator": f"tau{i}"})
        return
    for key in ("k2", "ra", "b"):
        params[f"{key}_{i}"] = float(motors[key][i - 1])
    el[f"v{i}"], el[f"i{i}"] = {"type": "Se"}, {"type": "1"}
    el[f"ra{i}"] = {"type": "R", "resistance": f"ra_{i}"}
    el[f"k{i}"] = {"type": "GY", "modulus": f"k2_{i}"}
    el[f"rb{i}"] = {"type": "R", "resistance": f"b_{i}"}
    bonds += [[f"v{i}", f"i{i}"], [f"i{i}", f"ra{i}"], [f"i{i}", f"k{i}"], [f"k{i}", vtr],
              [vtr, f"rb{i}"]]
    joints.append({"angle": f"th{i}", "velocity": vtr, "actuator": f"k{i}",
                   "friction": [f"rb{i}"]})
