"""A planar serial-chain URDF as the links of :func:`planar_chain.planar_chain`.

The URDF's kinematic tree is read with the standard library's XML parser
and reduced, with every joint at zero, to the plane of motion: the moving
joints (revolute, continuous) must form one serial chain with parallel axes
(the normal n of the plane is joint 1's axis in the root link's frame).
Fixed joints merge their child links into the parent body (mass, centre of
mass and inertia combined); the links before joint 1 are the base. Offsets
along n and rotations about it are absorbed by measuring every point in the
root frame; each body keeps its mass, its centre of mass projected on the
plane and its inertia about n through that centre. Gravity acts along −z
of the root frame (ROS's convention, Pinocchio's default); its component in
the plane sets the plane's y axis (gravity along −y). Anything else is a
:class:`UrdfError` naming the joint or element and why.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dd2lm_sim.bondgraph.planar_chain import PlanarLink

#: URDF joint types that move the chain in its plane
MOVING = ("revolute", "continuous")
#: below this a cross product or a gravity component counts as zero (relative)
PARALLEL_TOL = 1e-9


class UrdfError(ValueError):
    """A URDF that is malformed or not a planar serial chain; names the element and why."""


@dataclass(frozen=True)
class PlanarUrdf:
    """The chain of a URDF in its plane: ``links`` (joint 1 first), ``gravity`` [m/s²] in the
    plane (None: horizontal arm), ``normal``, ``x_axis``, ``y_axis``: the plane's axes in the
    root link's frame, ``robot``: the robot's name."""
    robot: str
    links: tuple[PlanarLink, ...]
    gravity: float | None
    normal: np.ndarray
    x_axis: np.ndarray
    y_axis: np.ndarray


def _floats(text: str | None, count: int, where: str, default: str) -> np.ndarray:
    raw = default if text is None else text
    try:
        values = [float(s) for s in raw.split()]
    except ValueError:
        raise UrdfError(f"{where}: '{raw}' must be {count} numbers") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise UrdfError(f"{where}: '{raw}' must be {count} finite numbers")
    return np.array(values)


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(y)·Ry(p)·Rx(r)."""
    cr, sr, cp, sp_, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
                     [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
                     [-sp_, cp * sr, cp * cr]])


def _origin(el: ET.Element | None, where: str) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation of an ``<origin>`` (identity when absent)."""
    if el is None:
        return np.eye(3), np.zeros(3)
    xyz = _floats(el.get("xyz"), 3, f"{where} origin xyz", "0 0 0")
    rpy = _floats(el.get("rpy"), 3, f"{where} origin rpy", "0 0 0")
    return _rpy(*rpy), xyz


@dataclass(frozen=True)
class _Body:
    mass: float
    com: np.ndarray          # in the link's frame [m]
    inertia: np.ndarray      # about the centre of mass, in the link's frame [kg·m²]


def _inertial(link: ET.Element, name: str) -> _Body:
    el = link.find("inertial")
    if el is None:
        return _Body(0.0, np.zeros(3), np.zeros((3, 3)))
    where = f"link '{name}' inertial"
    R, xyz = _origin(el.find("origin"), where)
    mass_el = el.find("mass")
    if mass_el is None or mass_el.get("value") is None:
        raise UrdfError(f"{where}: needs <mass value=...> [kg]")
    mass = _floats(mass_el.get("value"), 1, f"{where} mass value", "")[0]
    if mass < 0:
        raise UrdfError(f"{where} mass = {mass:g} kg is out of range: must be >= 0 kg")
    i_el = el.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    if i_el is None:
        raise UrdfError(f"{where}: needs <inertia {' '.join(k + '=...' for k in keys)}> [kg*m^2]")
    v = {}
    for k in keys:
        v[k] = _floats(i_el.get(k), 1, f"{where} inertia {k}", "0")[0]
    local = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                      [v["ixz"], v["iyz"], v["izz"]]])
    if np.linalg.eigvalsh(local).min() < -1e-12 * max(1.0, abs(local).max()):
        raise UrdfError(f"{where}: the inertia tensor is not positive semi-definite")
    return _Body(float(mass), xyz, R @ local @ R.T)


@dataclass(frozen=True)
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    rotation: np.ndarray
    offset: np.ndarray
    axis: np.ndarray


def _joint(el: ET.Element, links: set[str]) -> _Joint:
    name = el.get("name")
    if not name:
        raise UrdfError("a <joint> has no name")
    where = f"joint '{name}'"
    kind = el.get("type")
    ends = {}
    for tag in ("parent", "child"):
        e = el.find(tag)
        ends[tag] = None if e is None else e.get("link")
        if not ends[tag]:
            raise UrdfError(f"{where}: needs <{tag} link=...>")
        if ends[tag] not in links:
            raise UrdfError(f"{where}: {tag} link '{ends[tag]}' is not a <link> of the file")
    R, xyz = _origin(el.find("origin"), where)
    axis_el = el.find("axis")
    axis = _floats(None if axis_el is None else axis_el.get("xyz"), 3, f"{where} axis xyz", "1 0 0")
    if kind in MOVING:
        norm = float(np.linalg.norm(axis))
        if norm == 0:
            raise UrdfError(f"{where}: axis xyz = 0 0 0 has no direction")
        axis = axis / norm
        if el.find("mimic") is not None:
            raise UrdfError(f"{where}: a mimic joint is not an independent joint; from-urdf takes "
                            "independent revolute/continuous joints only")
    return _Joint(name, str(kind), ends["parent"], ends["child"], R, xyz, axis)


def _refuse_kind(j: _Joint) -> None:
    why = {"prismatic": "a prismatic joint slides (from-urdf takes revolute and continuous joints "
                        "with parallel axes)",
           "floating": "a floating joint is a floating base (from-urdf takes an arm fixed to its base)",
           "planar": "a planar joint moves the base in a plane (from-urdf takes an arm fixed to its "
                     "base)"}
    if j.kind in why:
        raise UrdfError(f"joint '{j.name}': {why[j.kind]}")
    if j.kind not in MOVING + ("fixed",):
        raise UrdfError(f"joint '{j.name}': unknown joint type {j.kind!r}; allowed: "
                        f"{', '.join(MOVING)}, fixed")


def parse_robot(text: str, source: str = "URDF") -> tuple[str, dict[str, _Body], list[_Joint]]:
    """The robot's name, bodies by link name and joints (file order) of a URDF string."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise UrdfError(f"{source}: not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise UrdfError(f"{source}: the root element is <{root.tag}>, a URDF's is <robot>")
    bodies = {}
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise UrdfError(f"{source}: a <link> has no name")
        if name in bodies:
            raise UrdfError(f"{source}: link '{name}' is defined twice")
        bodies[name] = _inertial(link, name)
    if not bodies:
        raise UrdfError(f"{source}: no <link> elements")
    joints = [_joint(el, set(bodies)) for el in root.findall("joint")]
    seen = set()
    for j in joints:
        if j.name in seen:
            raise UrdfError(f"joint '{j.name}' is defined twice")
        seen.add(j.name)
        _refuse_kind(j)
    return root.get("name") or "robot", bodies, joints


def _chain(bodies: dict[str, _Body], joints: list[_Joint]) -> tuple[str, dict[str, list[_Joint]]]:
    """Root link and each link's child joints; refuses a link with two parents or no root."""
    parent_of = {}
    for j in joints:
        if j.child in parent_of:
            raise UrdfError(f"joint '{j.name}': link '{j.child}' already has parent joint "
                            f"'{parent_of[j.child].name}' (a link has one parent)")
        parent_of[j.child] = j
    roots = [name for name in bodies if name not in parent_of]
    if len(roots) != 1:
        raise UrdfError(f"the URDF needs one root link, has {len(roots)}"
                        f" ({', '.join(roots)})" if roots else
                        "the URDF has no root link: its joints form a loop")
    children: dict[str, list[_Joint]] = {name: [] for name in bodies}
    for j in joints:
        children[j.parent].append(j)
    return roots[0], children


def _frames(root: str, children: dict[str, list[_Joint]]):
    """Each link's rotation and origin in the root frame with every joint at zero."""
    out = {root: (np.eye(3), np.zeros(3))}
    todo = [root]
    while todo:
        name = todo.pop()
        R, p = out[name]
        for j in children[name]:
            if j.child in out:
                raise UrdfError(f"joint '{j.name}': closes a loop at link '{j.child}'")
            out[j.child] = (R @ j.rotation, p + R @ j.offset)
            todo.append(j.child)
    return out


def _moving_below(name: str, children) -> list[_Joint]:
    """The moving joints in the subtree of link ``name``."""
    found, todo = [], [name]
    while todo:
        for j in children[todo.pop()]:
            if j.kind in MOVING:
                found.append(j)
            todo.append(j.child)
    return found


def _serial(root: str, children) -> list[_Joint]:
    """The moving joints from the root outwards; refuses a branching tree."""
    chain, link = [], root
    while True:
        branches = [j for j in children[link] if _moving_below(j.child, children) or j.kind in MOVING]
        if len(branches) > 1:
            raise UrdfError(f"joint '{branches[1].name}': link '{link}' has moving joints on two "
                            f"branches ('{branches[0].name}' and '{branches[1].name}'): a branching "
                            "tree; from-urdf takes a serial chain")
        if not branches:
            return chain
        j = branches[0]
        if j.kind in MOVING:
            chain.append(j)
        link = j.child


def _fixed_group(link: str, children) -> list[str]:
    """``link`` and the links hanging from it by fixed joints only."""
    group, todo = [], [link]
    while todo:
        name = todo.pop()
        group.append(name)
        todo += [j.child for j in children[name] if j.kind == "fixed"]
    return group


def _merged(group: list[str], bodies, frames) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], centre of mass [m] and inertia about it [kg·m²] of ``group`` in the root frame."""
    parts = []
    for name in group:
        b = bodies[name]
        R, p = frames[name]
        if b.mass > 0 or np.any(b.inertia):
            parts.append((b.mass, p + R @ b.com, R @ b.inertia @ R.T))
    mass = sum(m for m, _, _ in parts)
    if mass == 0:
        return 0.0, np.zeros(3), sum((I for _, _, I in parts), np.zeros((3, 3)))
    com = sum(m * c for m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, I in parts:
        d = c - com
        inertia += I + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


def _plane(normal: np.ndarray, gravity: float) -> tuple[np.ndarray, np.ndarray, float | None]:
    """The plane's x, y axes (x × y = normal) and the in-plane gravity along −y (None: none)."""
    g = np.array([0.0, 0.0, -gravity])
    in_plane = g - (g @ normal) * normal
    g_plane = float(np.linalg.norm(in_plane))
    if gravity > 0 and g_plane > PARALLEL_TOL * gravity:
        y = -in_plane / g_plane
    else:
        g_plane = None
        ref = np.array([1.0, 0, 0]) if abs(normal[0]) < 0.9 else np.array([0, 1.0, 0])
        x = ref - (ref @ normal) * normal
        x /= np.linalg.norm(x)
        return x, np.cross(normal, x), None
    return np.cross(y, normal), y, g_plane


def planar_from_urdf(text: str, source: str = "URDF", gravity: float = 9.81) -> PlanarUrdf:
    """The planar chain of a URDF string; ``gravity`` [m/s²] along −z of the root frame."""
    if not (math.isfinite(gravity) and gravity >= 0):
        raise UrdfError(f"gravity = {gravity!r} m/s^2 is out of range: must be >= 0 m/s^2")
    robot, bodies, joints = parse_robot(text, source)
    root, children = _chain(bodies, joints)
    frames = _frames(root, children)
    chain = _serial(root, children)
    if not chain:
        raise UrdfError(f"{source}: no revolute or continuous joint: nothing moves")
    axes = {}
    for j in chain:
        axes[j.name] = frames[j.child][0] @ j.axis   # joint frame = child link's frame at zero
    normal = axes[chain[0].name]
    for j in chain[1:]:
        a = axes[j.name]
        if np.linalg.norm(np.cross(a, normal)) > PARALLEL_TOL:
            raise UrdfError(f"joint '{j.name}': axis {_vec(a)} (in the root frame, joints at zero) "
                            f"is not parallel to joint '{chain[0].name}''s axis {_vec(normal)}; "
                            "from-urdf takes parallel axes (a planar arm)")
    x, y, g_plane = _plane(normal, gravity)

    def flat(v):
        return (float(v @ x), float(v @ y))
    links = []
    for k, j in enumerate(chain):
        origin = frames[j.child][1]
        group = _fixed_group(j.child, children)
        mass, com, inertia = _merged(group, bodies, frames)
        about_axis = float(normal @ inertia @ normal)
        if about_axis <= 0:
            raise UrdfError(f"joint '{j.name}': link '{j.child}' (with its fixed links) has no "
                            "rotational inertia about the joint's axis through its centre of mass; "
                            "give it an <inertial> with a positive inertia about the axis")
        nxt = None
        if k + 1 < len(chain):
            nxt = flat(frames[chain[k + 1].child][1] - origin)
        links.append(PlanarLink(j.name, mass, about_axis, flat(com - origin) if mass > 0 else (0.0, 0.0),
                                nxt, 1 if axes[j.name] @ normal > 0 else -1))
    return PlanarUrdf(robot, tuple(links), g_plane, normal, x, y)


def _vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{c + 0.0:.6g}" for c in v) + ")"     # + 0.0: no '-0' 


def read_urdf(path: str | Path, gravity: float = 9.81) -> PlanarUrdf:
    """:func:`planar_from_urdf` of a file."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise UrdfError(f"cannot read URDF {path}: {exc.strerror}") from None
    return planar_from_urdf(text, str(path), gravity)


#: what each motor key means and its allowed range (name, unit, lower bound, bound included)
_MOTOR_RANGES = {"k2": ("torque constant", "N*m/A", 0.0, False),
                 "ra": ("armature resistance", "ohm", 0.0, False),
                 "b": ("viscous joint friction", "N*m*s/rad", 0.0, True),
                 "gain": ("amplifier voltage gain", "V/V", 0.0, False)}


def motors_from_data(data, joints: list[str], source: str = "motor file") -> list[dict]:
    """One motor block per joint of ``joints`` from ``{joint name: {k2, ra[, b][, gain]}}``.

    k2 [N·m/A] and ra [Ω] are required, b [N·m·s/rad] (viscous joint friction) and gain [V/V]
    (amplifier: model input volts to motor volts) optional; every joint needs a block.
    """
    if not isinstance(data, dict):
        raise UrdfError(f"{source}: must map each joint name to {{k2: .., ra: .., b: .., gain: ..}}")
    extra = [name for name in data if name not in joints]
    if extra:
        raise UrdfError(f"{source}: joint '{extra[0]}' is not a moving joint of the URDF "
                        f"(moving joints: {', '.join(joints)})")
    blocks = []
    for name in joints:
        spec = data.get(name)
        where = f"{source}: joint '{name}'"
        if not isinstance(spec, dict):
            raise UrdfError(f"{where}: needs a block {{k2: .., ra: ..}} (b, gain optional)")
        if "la" in spec:
            raise UrdfError(f"{where}: la (armature inductance) is not modelled: an inductance "
                            "makes the motor law dynamic (the DD2lm's file neglects it too); remove it")
        unknown = sorted(set(spec) - set(_MOTOR_RANGES))
        if unknown:
            raise UrdfError(f"{where}: unknown key '{unknown[0]}'; allowed: {', '.join(_MOTOR_RANGES)}")
        for key in ("k2", "ra"):
            if key not in spec:
                raise UrdfError(f"{where}: needs {key} ({_MOTOR_RANGES[key][0]} [{_MOTOR_RANGES[key][1]}])")
        block = {}
        for key, value in spec.items():
            what, unit, low, closed = _MOTOR_RANGES[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not (value >= low if closed else value > low):
                raise UrdfError(f"{where}: {key} ({what}) = {value!r} is out of range: must be "
                                f"{'>=' if closed else '>'} {low:g} {unit}")
            block[key] = float(value)
        blocks.append(block)
    return blocks


def read_motors(path: str | Path, joints: list[str]) -> list[dict]:
    """:func:`motors_from_data` of a YAML file."""
    import yaml
    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise UrdfError(f"cannot read motor file {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise UrdfError(f"{path}: invalid YAML: {exc}") from None
    return motors_from_data(data, joints, str(path))


def model_from_urdf(path: str | Path, motors: str | Path | None = None,
                    gravity: float = 9.81) -> dict:
    """Model data (the YAML schema) of a planar URDF: torque inputs, or d.c. motors from the
    motor file ``motors`` (:func:`read_motors`); ``gravity`` [m/s²] along −z of the root frame."""
    from dd2lm_sim.bondgraph.planar_chain import planar_chain

    arm = read_urdf(path, gravity)
    names = [link.joint for link in arm.links]
    blocks = None if motors is None else read_motors(motors, names)
    gravity_text = (f"gravity {arm.gravity:.6g} m/s^2 along -y" if arm.gravity
                    else "no gravity in the plane")
    description = (f"{arm.robot} from {Path(path).name}: plane normal {_vec(arm.normal)}, "
                   f"x {_vec(arm.x_axis)}, y {_vec(arm.y_axis)} (root frame); {gravity_text}"
                   + ("; d.c. motors" if blocks else "; joint torque inputs"))
    return planar_chain(arm.links, gravity=arm.gravity, motors=blocks, name=arm.robot,
                        description=description)
