"""Typed loader for the arm's parameters (`config/dd2lm.yaml`).

Every module and node reads the arm through :func:`load_params`. The groups
are schemas (:mod:`dd2lm_sim.schema`): each value is checked for type and
physical range by the one validator, whose error names the source, the key,
the value, the allowed range and the unit. Overrides (``b1=0`` or
``friction.b1=0``) apply on top of the file.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import yaml

from dd2lm_sim import schema
from dd2lm_sim.schema import (JointAliases, ParamError, flag, group, integer, joint_integers,
                              joint_numbers, number, shared_number)
from dd2lm_sim.paths import config_dir

__all__ = ["DEFAULT_PARAMS_FILE", "GROUPS", "ParamError", "Params", "apply_overrides", "bind_values",
           "load_params", "params_from_mapping", "parse_overrides", "read_yaml", "resolve_key",
           "ros_parameters"]

DEFAULT_PARAMS_FILE = config_dir() / "dd2lm.yaml"


def _positive(unit: str, doc: str, hi: float | None = None) -> Any:
    return number(doc, unit, 0.0, hi, lo_open=True)


def _nonneg(unit: str, doc: str, hi: float | None = None) -> Any:
    return number(doc, unit, 0.0, hi)


@dataclass(frozen=True)
class ArmParams:
    """Geometry and mass of the links (uniform rods) and the second motor."""
    l1: float = _positive("m", "link 1 length", 10.0)
    l2: float = _positive("m", "link 2 length", 10.0)
    m1: float = _positive("kg", "link 1 mass", 1000.0)
    m2: float = _positive("kg", "link 2 mass", 1000.0)
    mm: float = _nonneg("kg", "second motor mass at the end of link 1", 1000.0)
    jr1: float = _nonneg("kg*m^2", "motor 1 rotor inertia", 10.0)
    jr2: float = _nonneg("kg*m^2", "motor 2 rotor inertia", 10.0)
    rotor_inertia: bool = flag("add the rotor inertias to the links")


def _per_joint(key: str, unit: str, template: str, hi: float, positive: bool = True,
               names: tuple[str, ...] | None = None) -> Any:
    """The per-joint list ``key``: each value in (0, hi] (``positive``) or [0, hi] [unit]; one
    joint's value is also named ``KEY_{j}`` (or ``names``: the DD2lm's names) or, in a per-joint
    block, ``joint{j}.KEY``."""
    names = names or (f"{key}_{{j}}",)
    return joint_numbers(template, unit, 0.0, hi, lo_open=positive,
                         aliases=(*names, f"joint{{j}}.{key}"))


@dataclass(frozen=True)
class MotorParams(JointAliases):
    """D.c. motor constants per joint; k2 is both torque and back-emf constant in SI."""
    k2: tuple[float, ...] = _per_joint("k2", "N*m/A", "motor {j} torque constant", 100.0)
    ra: tuple[float, ...] = _per_joint("ra", "ohm", "motor {j} armature resistance", 1e4)
    la: tuple[float, ...] = _per_joint("la", "H", "motor {j} armature inductance", 10.0)
    inductance: bool = flag("model armature inductance as a state")


@dataclass(frozen=True)
class FrictionParams(JointAliases):
    """Joint friction per joint: linear viscous b, and the stiction model of eq 4.3."""
    b: tuple[float, ...] = _per_joint("b", "N*m*s/rad", "joint {j} viscous friction (linear model)",
                                      100.0, positive=False, names=("b{j}", "b_{j}"))
    B: tuple[float, ...] = _per_joint("B", "N*m*s/rad", "joint {j} viscous slope (stiction model)",
                                      100.0, positive=False)
    f1: tuple[float, ...] = _per_joint("f1", "N*m", "joint {j} Coulomb level for w > 0", 100.0,
                                       positive=False)
    f2: tuple[float, ...] = _per_joint("f2", "N*m", "joint {j} Coulomb level for w < 0", 100.0,
                                       positive=False)


@dataclass(frozen=True)
class AmplifierParams:
    """Servo amplifiers (the DD2lm's EM100B) in constant-voltage-gain mode: each value one
    number for every joint's amplifier or a list, one per joint (read it per joint with
    ``np.broadcast_to(value, (n,))``)."""
    v_max: float | tuple[float, ...] = shared_number("output voltage limit (symmetric)", "V", 0.0,
                                                     1000.0, lo_open=True)
    i_cont: float | tuple[float, ...] = shared_number("continuous current limit", "A", 0.0, 1000.0,
                                                      lo_open=True)
    i_peak: float | tuple[float, ...] = shared_number("peak current limit", "A", 0.0, 1000.0,
                                                      lo_open=True)
    t_peak: float | tuple[float, ...] = shared_number("time the peak current may be held", "s", 0.0,
                                                      1000.0)
    gain: float | tuple[float, ...] = shared_number("motor volts per DAC volt", "V/V", 0.0, 1000.0,
                                                    lo_open=True)


@dataclass(frozen=True)
class SensorParams(JointAliases):
    """Potentiometer and tachometer calibration (table 3.1) and ripple (appendix A), per joint."""
    pot_gain: tuple[float, ...] = _per_joint("pot_gain", "rad/V", "potentiometer {j} gain", 1e3)
    tach_gain: tuple[float, ...] = _per_joint("tach_gain", "V/(rad/s)", "tachometer {j} gain", 1e3)
    tach_ripple: tuple[float, ...] = _per_joint(
        "tach_ripple", "", "tachometer {j} ripple (pk-pk fraction at 500 rpm)", 1.0, positive=False)
    tach_segments: tuple[int, ...] = joint_integers(
        "tachometer {j} commutator segments (ripple cycles per rev)", "", 1, 1000,
        aliases=("tach_segments_{j}", "joint{j}.tach_segments"))
    tach_noise: tuple[float, ...] = _per_joint(
        "tach_noise", "V", "tachometer {j} white noise std per sample", 10.0, positive=False)
    pot_noise: tuple[float, ...] = _per_joint(
        "pot_noise", "V", "potentiometer {j} white noise std per sample", 10.0, positive=False)
    vmon_divider: tuple[float, ...] = _per_joint(
        "vmon_divider", "V/V", "motor {j} voltage monitor: ADC volts per motor volt", 1.0)


@dataclass(frozen=True)
class DaqParams(JointAliases):
    """Data-acquisition board ranges and resolutions (table 3.1)."""
    adc_range: tuple[float, ...] = _per_joint("adc_range", "V", "motor {j} ADC input range (symmetric)",
                                              100.0)
    adc_bits: int = integer("ADC resolution", "bit", 1, 32)
    dac_range: float = _positive("V", "DAC output range (symmetric)", 100.0)
    dac_bits: int = integer("DAC resolution", "bit", 1, 32)
    aa_filter: bool = flag("apply the analogue anti-aliasing filter to pot and tach channels")
    aa_order: int = integer("anti-aliasing elliptic filter order (poles)", "", 1, 16)
    aa_cutoff: float = _positive("Hz", "anti-aliasing filter pass-band edge", 1e5)
    aa_ripple: float = _positive("dB", "anti-aliasing filter pass-band ripple", 10.0)
    aa_attenuation: float = _positive("dB", "anti-aliasing filter stop-band attenuation", 200.0)


@dataclass(frozen=True)
class Params:
    """All of the arm's parameters, grouped as in `config/dd2lm.yaml`."""
    arm: ArmParams = group(ArmParams)
    motor: MotorParams = group(MotorParams)
    friction: FrictionParams = group(FrictionParams)
    amplifier: AmplifierParams = group(AmplifierParams)
    sensors: SensorParams = group(SensorParams)
    daq: DaqParams = group(DaqParams)

    @property
    def n_joints(self) -> int:
        """Number of joints (the length of every per-joint list)."""
        return len(self.motor.k2)

    def replace(self, **overrides: Any) -> "Params":
        """Return a copy with overrides applied (keys as in :func:`apply_overrides`)."""
        return apply_overrides(self, overrides)

    def as_dict(self) -> dict[str, dict[str, Any]]:
        return dataclasses.asdict(self)


#: The groups of :class:`Params` by name (``arm``, ``motor``, ...).
GROUPS: dict[str, type] = schema.groups(Params)


def params_from_mapping(data: Mapping[str, Any], source: str = "parameters") -> Params:
    """Build :class:`Params` from ``{group: {key: value}}``; every key is required. A per-joint
    key is a list (``k2: [0.23, 0.044, 0.02]``), or given joint by joint (``k2_1: 0.23``, the
    DD2lm's names, or per-joint blocks ``joint1: {k2: 0.23, ra: 3.4}``)."""
    flat = {}
    for name in GROUPS:
        raw = data.get(name)
        if not isinstance(raw, Mapping):
            raise ParamError(f"{source}: missing parameter group '{name}'")
        flat.update(_flat(raw, f"{name}."))
    return schema.build(Params, flat, source)


def _flat(block: Mapping[str, Any], prefix: str) -> dict[str, Any]:
    """``{a: {b: 1}}`` as ``{prefix + "a.b": 1}`` (per-joint blocks to dotted names)."""
    out: dict[str, Any] = {}
    for key, value in block.items():
        if isinstance(value, Mapping):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _drop_shadowed(into: dict[str, Any], new: Mapping[str, Any]) -> None:
    """Before ``new`` is merged into ``into``: a per-joint list that ``new`` gives whole
    replaces the joint-by-joint values ``into`` has of it."""
    for name, cls in GROUPS.items():
        old, given = into.get(name), new.get(name)
        if not isinstance(old, dict) or not isinstance(given, Mapping):
            continue
        whole = {key for key in given if schema.alias(cls, key) is None}
        for flat_key in list(_flat(old, "")):
            hit = schema.alias(cls, flat_key)
            if hit is not None and hit[0].name in whole:
                parts = flat_key.split(".")
                block = old
                for part in parts[:-1]:
                    block = block[part]
                del block[parts[-1]]


def ros_parameters(document: Any, source: str) -> dict[str, Any]:
    """Merge the ``ros__parameters`` blocks of a ROS parameter file.

    The wildcard block ``/**`` comes first, then node-specific blocks, so a
    file may refine the arm for one node.
    """
    if not isinstance(document, Mapping):
        raise ParamError(f"{source}: not a ROS parameter file (expected a mapping "
                         "like '/**: {{ros__parameters: ...}}')")
    merged: dict[str, Any] = {}
    for node in sorted(document, key=lambda k: k != "/**"):
        block = document[node]
        if not isinstance(block, Mapping) or "ros__parameters" not in block:
            raise ParamError(f"{source}: node entry '{node}' has no ros__parameters")
        params = block["ros__parameters"]
        if not isinstance(params, Mapping):
            raise ParamError(f"{source}: {node}.ros__parameters must be a mapping")
        _drop_shadowed(merged, params)
        _deep_merge(merged, params)
    return merged


def _deep_merge(into: dict[str, Any], new: Mapping[str, Any]) -> None:
    for key, value in new.items():
        if isinstance(value, Mapping) and isinstance(into.get(key), dict):
            _deep_merge(into[key], value)
        elif isinstance(value, Mapping):
            into[key] = {}
            _deep_merge(into[key], value)
        else:
            into[key] = value


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file; syntax errors name the file and line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ParamError(f"cannot read parameter file {path}: {exc.strerror}") from exc
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParamError(f"{path}: invalid YAML: {exc}") from exc


def load_params(path: str | Path | Sequence[str | Path] | None = None,
                overrides: Mapping[str, Any] | Iterable[str] | None = None) -> Params:
    """Load and validate the arm's parameters from a ROS parameter file.

    ``path`` is one file (None: config/dd2lm.yaml) or a sequence: a base file
    then overlays, merged in order (an overlay holds only the keys it
    changes, in the same format, e.g. what ``dd2lm identify --write-params``
    writes). ``overrides`` is a mapping or ``KEY=VALUE`` strings (see
    :func:`parse_overrides`); they are validated like the file.
    """
    paths = [path] if path is None or isinstance(path, (str, Path)) else list(path)
    paths = [Path(p) if p is not None else DEFAULT_PARAMS_FILE for p in paths] or [DEFAULT_PARAMS_FILE]
    merged: dict[str, Any] = {}
    for p in paths:
        layer = ros_parameters(read_yaml(p), str(p))
        _drop_shadowed(merged, layer)
        _deep_merge(merged, layer)
    source = str(paths[0]) if len(paths) == 1 else " + ".join(str(p) for p in paths)
    params = params_from_mapping(merged, source)
    if overrides:
        if not isinstance(overrides, Mapping):
            overrides = parse_overrides(overrides)
        params = apply_overrides(params, overrides)
    return params


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """Parse ``KEY=VALUE`` strings; VALUE is read as YAML (``0``, ``1e-3``, ``true``)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ParamError(f"override '{item}' must look like KEY=VALUE, e.g. b1=0")
        try:
            out[key.strip()] = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ParamError(f"override '{item}': cannot read value: {exc}") from exc
    return out


def resolve_key(key: str) -> tuple[str, str]:
    """Map ``b1`` or ``friction.b1`` to ``('friction', 'b1')`` (a per-joint list's name, ``b``,
    or one joint's, ``b1``, ``b_1``, ``joint1.b``)."""
    names = [spec.name for spec in schema.leaves(Params)]
    if "." in key:
        group_name, _, leaf = key.partition(".")
        if group_name not in GROUPS:
            raise ParamError(f"unknown parameter group '{group_name}' in '{key}'; "
                             f"known: {', '.join(GROUPS)}")
        if key not in names and schema.alias(Params, key) is None:
            raise ParamError(f"unknown parameter '{key}'; known: "
                             f"{', '.join(n for n in names if n.startswith(group_name + '.'))}")
        return group_name, leaf
    hits = [n.partition(".")[0] for n in names if n.partition(".")[2] == key]
    hits += [g for g in GROUPS if schema.alias(Params, f"{g}.{key}") is not None]
    if not hits:
        raise ParamError(f"unknown parameter '{key}'")
    return hits[0], key


def apply_overrides(params: Params, overrides: Mapping[str, Any]) -> Params:
    """Return ``params`` with each override validated (source ``override``) and applied."""
    changes = {".".join(resolve_key(key)): value for key, value in overrides.items()}
    return schema.replace(params, changes, "override")


def bind_values(bindings: Mapping[str, Any], params: Params | None = None,
                overrides: Mapping[str, float] | None = None) -> dict[str, float]:
    """Numbers for named model parameters.

    A binding ``'group.key'`` reads that field of ``params`` (default:
    :func:`load_params`); a number is used as is; ``None`` leaves the name
    unbound. ``overrides`` (name -> value) apply last.
    """
    values = {}
    for name, binding in bindings.items():
        if isinstance(binding, str):
            if params is None:
                params = load_params()
            group, _, key = binding.partition(".")
            try:
                values[name] = float(getattr(getattr(params, group), key))
            except AttributeError:
                raise ParamError(f"parameter '{name}' is bound to unknown field '{binding}'") from None
        elif binding is not None:
            values[name] = float(binding)
    for name, value in (overrides or {}).items():
        if name not in bindings:
            raise ParamError(f"unknown model parameter '{name}'; known: {', '.join(sorted(bindings))}")
        values[name] = float(value)
    return values
