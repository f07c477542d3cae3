"""Declaring a node's parameters with descriptors, and validating them.

Every parameter is a :class:`Spec` (type, default, description, unit, range
or choices). :func:`declare` declares them with a ``ParameterDescriptor``
carrying the description and range (so ``ros2 param describe`` shows them)
and validates the values from the parameter files; a bad value raises
:class:`ParameterFileError` naming the node, the parameter and what is
allowed, and the node exits with status 2 before it does anything.

Doubles deliberately accept integers (YAML ``kp: 10``): those parameters are
declared with dynamic typing and coerced to float here, the range still
checked. The arm's parameters (``arm.*``, ``motor.*``, …) are declared on
every node from the typed groups of :mod:`dd2lm_sim.params`.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import yaml

#: Parameters rclpy or ROS tooling handle themselves.
STANDARD = {"use_sim_time", "start_type_description_service"}


class ParameterFileError(ValueError):
    """A parameter value is missing, mistyped, out of range or unknown."""


@dataclass(frozen=True)
class Spec:
    """One declared parameter. ``default`` fixes the type (bool, int, float, str, list of float)."""
    name: str
    default: Any
    description: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = ()
    length: int | None = None
    read_only: bool = False

    @property
    def kind(self) -> str:
        d = self.default
        if isinstance(d, bool):
            return "bool"
        if isinstance(d, int):
            return "integer"
        if isinstance(d, float):
            return "double"
        if isinstance(d, str):
            return "string"
        return "double_array"

    def allowed(self) -> str:
        """Human-readable allowed values, e.g. 'a number in [0, 1000] V'."""
        if self.kind == "bool":
            return "true or false"
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.kind == "string":
            return "a string"
        rng = ""
        if self.lo is not None or self.hi is not None:
            lo = "-inf" if self.lo is None else f"{self.lo:g}"
            hi = "inf" if self.hi is None else f"{self.hi:g}"
            rng = f" in [{lo}, {hi}]" + (f" {self.unit}" if self.unit else "")
        if self.kind == "double_array":
            n = f"{self.length} " if self.length else ""
            return f"a list of {n}numbers{rng}"
        return ("an integer" if self.kind == "integer" else "a number") + rng

    def validate(self, value: Any, where: str) -> Any:
        """Return ``value`` coerced to this parameter's type, or raise naming it."""
        def bad(why: str = "") -> ParameterFileError:
            return ParameterFileError(
                f"{where}: parameter '{self.name}' = {value!r} is invalid{why}: must be "
                f"{self.allowed()} ({self.description})")

        kind = self.kind
        if kind == "bool":
            if not isinstance(value, bool):
                raise bad()
            return value
        if kind == "string":
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                raise bad()
            return value
        if kind == "double_array":
            if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) \
                    and not hasattr(value, "__len__"):
                raise bad()
            items = list(value)
            if self.length is not None and len(items) != self.length:
                raise bad(f" (length {len(items)})")
            return [self._number(x, bad, float) for x in items]
        return self._number(value, bad, int if kind == "integer" else float)

    def _number(self, x: Any, bad, kind: type):
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise bad()
        if not math.isfinite(x) or (kind is int and float(x) != int(x)):
            raise bad()
        x = kind(x)
        if (self.lo is not None and x < self.lo) \
                or (self.hi is not None and x > self.hi):
            raise bad(" (out of range)")
        return x


def descriptor(spec: Spec):
    """The ROS ParameterDescriptor of ``spec``: description, range, dynamic typing for doubles."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    text = spec.description + (f" [{spec.unit}]" if spec.unit else "")
    d = ParameterDescriptor(description=text, read_only=spec.read_only,
                            additional_constraints=f"must be {spec.allowed()}")
    if spec.kind in ("double", "double_array"):
        d.dynamic_typing = True  # accept YAML integers; validate() checks type and range
    if spec.kind == "double" and spec.lo is not None and spec.hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                     to_value=float(spec.hi), step=0.0)]
    if spec.kind == "integer" and spec.lo is not None and spec.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=0)]
    return d


def arm_specs() -> list[Spec]:
    """Specs for every arm parameter (``group.key``), defaults from config/dd2lm.yaml."""
    from dd2lm_sim import params as P

    defaults = P.load_params()
    specs = []
    for group, cls in P.GROUPS.items():
        for f in dataclasses.fields(cls):
            meta = f.metadata
            value = getattr(getattr(defaults, group), f.name)
            hi = meta.get("hi")
            lo = meta.get("lo")
            specs.append(Spec(f"{group}.{f.name}", value, meta.get("doc", f.name),
                              meta.get("unit", ""), lo, hi, read_only=True))
    return specs


def arm_params(values: dict[str, Any], where: str):
    """Build the typed :class:`dd2lm_sim.params.Params` from declared ``group.key`` values."""
    from dd2lm_sim import params as P

    data: dict[str, dict[str, Any]] = {}
    for name, value in values.items():
        group, dot, key = name.partition(".")
        if dot and group in P.GROUPS:
            data.setdefault(group, {})[key] = value
    try:
        return P.params_from_mapping(data, where)
    except P.ParamError as exc:
        raise ParameterFileError(str(exc)) from exc


def params_files(argv: Iterable[str]) -> list[Path]:
    """The ``--params-file F`` arguments after ``--ros-args``."""
    args = list(argv)
    return [Path(args[i + 1]) for i, a in enumerate(args[:-1]) if a == "--params-file"]


def _flatten(block: Any, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    if isinstance(block, dict):
        for k, v in block.items():
            name = f"{prefix}{k}"
            if isinstance(v, dict):
                out.update(_flatten(v, name + "."))
            else:
                out[name] = v
    return out


def unknown_in_files(files: Iterable[Path], fqn: str, known: set[str]) -> list[tuple[Path, str]]:
    """Keys addressed to node ``fqn`` (or to arm groups via ``/**``) that it does not declare."""
    from dd2lm_sim.params import GROUPS

    unknown = []
    for path in files:
        try:
            doc = yaml.safe_load(path.read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise ParameterFileError(f"cannot read parameter file {path}: {exc}") from exc
        if not isinstance(doc, dict):
            raise ParameterFileError(f"{path}: not a ROS parameter file")
        for node, block in doc.items():
            params = block.get("ros__parameters") if isinstance(block, dict) else None
            if not isinstance(params, dict):
                raise ParameterFileError(f"{path}: node entry '{node}' has no ros__parameters mapping")
            mine = str(node).lstrip("/") == fqn.lstrip("/")
            declares_arm = any(k.split(".")[0] in GROUPS for k in known if "." in k)
            for key in _flatten(params):
                if key in known or key in STANDARD or key.startswith("qos_overrides."):
                    continue
                if mine or (str(node) == "/**" and declares_arm and key.split(".")[0] in GROUPS):
                    unknown.append((path, key))
    return unknown


def declare(node, specs: Sequence[Spec], argv: Sequence[str]) -> dict[str, Any]:
    """Declare ``specs`` on ``node`` and return their validated values.

    Raises :class:`ParameterFileError` for a bad value or for a key in a
    parameter file that this node does not have.
    """
    from rclpy.exceptions import (
        InvalidParameterTypeException,
        InvalidParameterValueException,
        ParameterException,
    )

    where = node.get_fully_qualified_name()
    bad = unknown_in_files(params_files(argv), where, {s.name for s in specs})
    if bad:
        path, key = bad[0]
        raise ParameterFileError(f"{where}: unknown parameter '{key}' in {path}; this node has: "
                                 + ", ".join(s.name for s in specs if "." not in s.name))
    values = {}
    for spec in specs:
        try:
            value = node.declare_parameter(spec.name, spec.default, descriptor(spec)).value
        except (InvalidParameterTypeException, InvalidParameterValueException,
                ParameterException) as exc:
            override = node._parameter_overrides.get(spec.name)  # noqa: SLF001 (for the message)
            raise ParameterFileError(
                f"{where}: parameter '{spec.name}' = "
                f"{getattr(override, 'value', '?')!r} is invalid: must be {spec.allowed()} "
                f"({spec.description})") from exc
        values[spec.name] = spec.validate(value, where)
    return values


def on_set_validator(node, specs: Sequence[Spec], apply=None):
    """Validate run-time ``ros2 param set`` calls against ``specs``; ``apply(name, value)`` may veto."""
    from rcl_interfaces.msg import SetParametersResult

    by_name = {s.name: s for s in specs}
    where = node.get_fully_qualified_name()

    def callback(parameters):
        try:
            checked = [(p.name, by_name[p.name].validate(p.value, where))
                       for p in parameters if p.name in by_name]
            for name, value in checked:
                if apply is not None:
                    apply(name, value)
        except (ParameterFileError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)
