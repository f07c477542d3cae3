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
from dd2lm_sim.schema import ParamError, flag, group, integer, number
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


@dataclass(frozen=True)
class MotorParams:
    """D.c. motor constants; k2 is both torque and back-emf constant in SI."""
    k2_1: float = _positive("N*m/A", "motor 1 torque constant", 100.0)
    k2_2: float = _positive("N*m/A", "motor 2 torque constant", 100.0)
    ra_1: float = _positive("ohm", "motor 1 armature resistance", 1e4)
    ra_2: float = _positive("ohm", "motor 2 armature resistance", 1e4)
    la_1: float = _positive("H", "motor 1 armature inductance", 10.0)
    la_2: float = _positive("H", "motor 2 armature inductance", 10.0)
    inductance: bool = flag("model armature inductance as a state")

    @property
    def k2(self) -> tuple[float, float]:
        return (self.k2_1, self.k2_2)

    @property
    def ra(self) -> tuple[float, float]:
        return (self.ra_1, self.ra_2)

    @property
    def la(self) -> tuple[float, float]:
        return (self.la_1, self.la_2)


@dataclass(frozen=True)
class FrictionParams:
    """Joint friction: linear viscous b, and the stiction model of eq 4.3."""
    b1: float = _nonneg("N*m*s/rad", "joint 1 viscous friction (linear model)", 100.0)
    b2: float = _nonneg("N*m*s/rad", "joint 2 viscous friction (linear model)", 100.0)
    B_1: float = _nonneg("N*m*s/rad", "joint 1 viscous slope (stiction model)", 100.0)
    f1_1: float = _nonneg("N*m", "joint 1 Coulomb level for w > 0", 100.0)
    f2_1: float = _nonneg("N*m", "joint 1 Coulomb level for w < 0", 100.0)
    B_2: float = _nonneg("N*m*s/rad", "joint 2 viscous slope (stiction model)", 100.0)
    f1_2: float = _nonneg("N*m", "joint 2 Coulomb level for w > 0", 100.0)
    f2_2: float = _nonneg("N*m", "joint 2 Coulomb level for w < 0", 100.0)

    @property
    def b(self) -> tuple[float, float]:
        return (self.b1, self.b2)

    @property
    def B(self) -> tuple[float, float]:
        return (self.B_1, self.B_2)

    @property
    def f1(self) -> tuple[float, float]:
        return (self.f1_1, self.f1_2)

    @property
    def f2(self) -> tuple[float, float]:
        return (self.f2_1, self.f2_2)


@dataclass(frozen=True)
class AmplifierParams:
    """EM100B servo amplifier in constant-voltage-gain mode."""
    v_max: float = _positive("V", "output voltage limit (symmetric)", 1000.0)
    i_cont: float = _positive("A", "continuous current limit", 1000.0)
    i_peak: float = _positive("A", "peak current limit", 1000.0)
    t_peak: float = _nonneg("s", "time the peak current may be held", 1000.0)
    gain: float = _positive("V/V", "motor volts per DAC volt", 1000.0)


@dataclass(frozen=True)
class SensorParams:
    """Potentiometer and tachometer calibration (table 3.1) and ripple (appendix A)."""
    pot_gain_1: float = _positive("rad/V", "potentiometer 1 gain", 1e3)
    pot_gain_2: float = _positive("rad/V", "potentiometer 2 gain", 1e3)
    tach_gain_1: float = _positive("V/(rad/s)", "tachometer 1 gain", 1e3)
    tach_gain_2: float = _positive("V/(rad/s)", "tachometer 2 gain", 1e3)
    tach_ripple_1: float = _nonneg("", "tachometer 1 ripple (pk-pk fraction at 500 rpm)", 1.0)
    tach_ripple_2: float = _nonneg("", "tachometer 2 ripple (pk-pk fraction at 500 rpm)", 1.0)
    tach_segments_1: int = integer("tachometer 1 commutator segments (ripple cycles per rev)",
                                   "", 1, 1000)
    tach_segments_2: int = integer("tachometer 2 commutator segments (ripple cycles per rev)",
                                   "", 1, 1000)
    tach_noise_1: float = _nonneg("V", "tachometer 1 white noise std per sample", 10.0)
    tach_noise_2: float = _nonneg("V", "tachometer 2 white noise std per sample", 10.0)
    pot_noise_1: float = _nonneg("V", "potentiometer 1 white noise std per sample", 10.0)
    pot_noise_2: float = _nonneg("V", "potentiometer 2 white noise std per sample", 10.0)
    vmon_divider_1: float = _positive("V/V", "motor 1 voltage monitor: ADC volts per motor volt",
                                        1.0)
    vmon_divider_2: float = _positive("V/V", "motor 2 voltage monitor: ADC volts per motor volt",
                                        1.0)

    @property
    def pot_gain(self) -> tuple[float, float]:
        return (self.pot_gain_1, self.pot_gain_2)

    @property
    def tach_gain(self) -> tuple[float, float]:
        return (self.tach_gain_1, self.tach_gain_2)

    @property
    def tach_ripple(self) -> tuple[float, float]:
        return (self.tach_ripple_1, self.tach_ripple_2)

    @property
    def tach_segments(self) -> tuple[int, int]:
        return (self.tach_segments_1, self.tach_segments_2)

    @property
    def tach_noise(self) -> tuple[float, float]:
        return (self.tach_noise_1, self.tach_noise_2)

    @property
    def pot_noise(self) -> tuple[float, float]:
        return (self.pot_noise_1, self.pot_noise_2)

    @property
    def vmon_divider(self) -> tuple[float, float]:
        return (self.vmon_divider_1, self.vmon_divider_2)


@dataclass(frozen=True)
class DaqParams:
    """Data-acquisition board ranges and resolutions (table 3.1)."""
    adc_range_1: float = _positive("V", "motor 1 ADC input range (symmetric)", 100.0)
    adc_range_2: float = _positive("V", "motor 2 ADC input range (symmetric)", 100.0)
    adc_bits: int = integer("ADC resolution", "bit", 1, 32)
    dac_range: float = _positive("V", "DAC output range (symmetric)", 100.0)
    dac_bits: int = integer("DAC resolution", "bit", 1, 32)
    aa_filter: bool = flag("apply the analogue anti-aliasing filter to pot and tach channels")
    aa_order: int = integer("anti-aliasing elliptic filter order (poles)", "", 1, 16)
    aa_cutoff: float = _positive("Hz", "anti-aliasing filter pass-band edge", 1e5)
    aa_ripple: float = _positive("dB", "anti-aliasing filter pass-band ripple", 10.0)
    aa_attenuation: float = _positive("dB", "anti-aliasing filter stop-band attenuation", 200.0)

    @property
    def adc_range(self) -> tuple[float, float]:
        return (self.adc_range_1, self.adc_range_2)


@dataclass(frozen=True)
class Params:
    """All of the arm's parameters, grouped as in `config/dd2lm.yaml`."""
    arm: ArmParams = group(ArmParams)
    motor: MotorParams = group(MotorParams)
    friction: FrictionParams = group(FrictionParams)
    amplifier: AmplifierParams = group(AmplifierParams)
    sensors: SensorParams = group(SensorParams)
    daq: DaqParams = group(DaqParams)

    def replace(self, **overrides: Any) -> "Params":
        """Return a copy with overrides applied (keys as in :func:`apply_overrides`)."""
        return apply_overrides(self, overrides)

    def as_dict(self) -> dict[str, dict[str, Any]]:
        return dataclasses.asdict(self)


#: The groups of :class:`Params` by name (``arm``, ``motor``, ...).
GROUPS: dict[str, type] = schema.groups(Params)


def params_from_mapping(data: Mapping[str, Any], source: str = "parameters") -> Params:
    """Build :class:`Params` from ``{group: {key: value}}``; every key is required."""
    flat = {}
    for name in GROUPS:
        raw = data.get(name)
        if not isinstance(raw, Mapping):
            raise ParamError(f"{source}: missing parameter group '{name}'")
        flat.update({f"{name}.{key}": value for key, value in raw.items()})
    return schema.build(Params, flat, source)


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
        _deep_merge(merged, ros_parameters(read_yaml(p), str(p)))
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
    """Map ``b1`` or ``friction.b1`` to ``('friction', 'b1')``."""
    names = [spec.name for spec in schema.specs(Params)]
    if "." in key:
        group_name, _, leaf = key.partition(".")
        if group_name not in GROUPS:
            raise ParamError(f"unknown parameter group '{group_name}' in '{key}'; "
                             f"known: {', '.join(GROUPS)}")
        if key not in names:
            raise ParamError(f"unknown parameter '{key}'; known: "
                             f"{', '.join(n for n in names if n.startswith(group_name + '.'))}")
        return group_name, leaf
    hits = [n.partition(".")[0] for n in names if n.partition(".")[2] == key]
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
