"""A node's parameter schema on ROS: declared with descriptors, validated, watched.

Each node's parameters are one schema (:mod:`dd2lm_sim.schema`), a frozen
dataclass composed of the shared blocks below, :class:`dd2lm.ros.scheduling.Scheduling`,
the arm (:func:`arm_group`) and its own fields. :func:`declare` declares
every parameter with a ``ParameterDescriptor`` carrying the description,
unit and range (so ``ros2 param describe`` shows them), validates the values
from the parameter files and ``-p`` with the schema's validator and returns
the typed object; a bad value, or a name the node does not have — a key in a
file addressed to the node, or a ``-p name:=value`` — raises
:class:`dd2lm_sim.schema.ParamError` naming the node and parameter, and the
node exits with status 2 before it does anything. :func:`usage` is a node's
``--help`` text, from the same schema.
:func:`on_set` runs ``ros2 param set`` through the same validator. (A value
rcl refuses although the validator takes it — an integer parameter given
``3.0`` — is reported as ``refused by ROS``.)

Doubles deliberately accept integers (YAML ``kp: 10``): those parameters are
declared with dynamic typing, coerced to float by the validator, the range
still checked.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable

import yaml

from dd2lm_sim import schema
from dd2lm_sim.schema import ParamError, Spec, flag, group, integer, number, text

#: Parameters rclpy or ROS tooling handle themselves.
STANDARD = {"use_sim_time", "start_type_description_service"}


class ParameterFileError(ParamError):
    """A parameter file cannot be read, is not one, or gives a node a key it does not have."""


# --- shared blocks ---------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Lockstep:
    lockstep: bool = flag("lockstep run: the hardware node steps the simulated arm only when the "
                          "command for the last state has come and publishes /clock; every "
                          "control-path subscription is reliable", default=False)


@dataclass(frozen=True, kw_only=True)
class WaitForReaders:
    wait_for_subscribers: int = integer("publish the node's output only once its topic has this many "
                                        "matched subscriptions (the launcher: every reader, the "
                                        "recorder's included, so that the bag has the run's start); "
                                        "0 publishes at once", "", 0, 100, default=0)


@dataclass(frozen=True, kw_only=True)
class SampleRate:
    rate_hz: float = number("sample rate of the hardware node's clock", "Hz", 1.0, 10000.0,
                            default=1000.0)


@dataclass(frozen=True, kw_only=True)
class InputTimeout:
    input_timeout: float = number("report an input stale on /diagnostics after this long without "
                                  "a message", "s", 0.001, 60.0, default=0.1)


@dataclass(frozen=True, kw_only=True)
class ModelFile:
    model_file: str = text("the arm's bond-graph model file; its joints size the node's messages "
                           "(names in JointState.name); empty: the DD2lm's, config/models/dd2lm.yaml",
                           default="")

    @property
    def model_path(self) -> str | None:
        """``model_file``, None for the DD2lm's."""
        return self.model_file or None

    def joint_names(self) -> tuple[str, ...]:
        """The model file's joint names, read without building the model (a ValueError for a
        file that cannot be read)."""
        from dd2lm_sim.bondgraph.numeric import joint_names, model_bytes
        return joint_names(model_bytes(self.model_path)[1])


def arm_group() -> Any:
    """The arm's groups (``arm.*``, ``motor.*``, … of :mod:`dd2lm_sim.params`) as a node's
    field; defaults from ``config/dd2lm.yaml``."""
    from dd2lm_sim.params import Params, load_params
    return group(Params, flatten=True, defaults=load_params)


# --- declaring ---------------------------------------------------------------------------------
def descriptor(spec: Spec):
    """The ROS ParameterDescriptor of ``spec``: description, range, dynamic typing for doubles."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    text = spec.description + (f" [{spec.unit}]" if spec.unit else "")
    d = ParameterDescriptor(description=text, read_only=spec.read_only,
                            additional_constraints=f"must be {spec.allowed()}")
    if spec.kind in ("double", "double_array", "integer_array"):
        d.dynamic_typing = True  # accept YAML integers; the validator checks type and range
    if spec.kind == "double" and spec.lo is not None and spec.hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                     to_value=float(spec.hi), step=0.0)]
    if spec.kind == "integer" and spec.lo is not None and spec.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=0)]
    return d


def params_files(argv: Iterable[str]) -> list[Path]:
    """The ``--params-file F`` arguments after ``--ros-args``."""
    args = list(argv)
    return [Path(args[i + 1]) for i, a in enumerate(args[:-1]) if a == "--params-file"]


def ros_arguments(argv: Iterable[str]) -> list[str]:
    """The arguments inside ``--ros-args`` … (``--`` or the end), every such section."""
    out, inside = [], False
    for a in argv:
        if a == "--ros-args":
            inside = True
        elif a == "--" and inside:
            inside = False
        elif inside:
            out.append(a)
    return out


def command_line_parameters(argv: Iterable[str], node_name: str, fqn: str) -> list[str]:
    """Names given with ``-p [node:]name:=value`` (or ``--param``) that apply to this node:
    without a node prefix, or with its name, full name or ``**``."""
    args = ros_arguments(argv)
    names = []
    for flag_, rule in zip(args, args[1:]):
        if flag_ not in ("-p", "--param") or ":=" not in rule:
            continue
        target, _, name = rule.split(":=", 1)[0].rpartition(":")
        if not target or target.lstrip("/") in (node_name, fqn.lstrip("/"), "**"):
            names.append(name)
    return names


def wants_help(argv: Iterable[str]) -> bool:
    """``-h`` or ``--help`` among the program's own arguments (before ``--ros-args``)."""
    args = list(argv)[1:]
    own = args[:args.index("--ros-args")] if "--ros-args" in args else args
    return "-h" in own or "--help" in own


def usage(executable: str, parameters: type, description: str = "") -> str:
    """The ``--help`` text of a node: how to start it, and every parameter of its schema
    with what it must be, its default and whether it may be set while running."""
    from dd2lm_sim.params import GROUPS

    own, arm = [], []
    for spec in schema.specs(parameters):
        (arm if spec.name.split(".")[0] in GROUPS and "." in spec.name else own).append(spec)
    lines = [f"usage: {executable} [-h] [--ros-args [--params-file FILE]... [-p NAME:=VALUE]...]",
             "", description.strip(), "",
             "Parameters (a later --params-file and -p win over earlier ones; a name the node",
             "does not have is an error; 'settable' ones may be changed while running):"]
    lines += [_describe(spec) for spec in own]
    if arm:
        lines += ["", "The arm's parameters (defaults from config/dd2lm.yaml; files may address",
                  "them to /**):"]
        lines += [_describe(spec) for spec in arm]
    return "\n".join(lines) + "\n"


def _describe(spec: Spec) -> str:
    default = spec.default
    if isinstance(default, bool):
        default = str(default).lower()
    elif isinstance(default, tuple):
        default = "[" + ", ".join(f"{x:g}" for x in default) + "]"
    elif isinstance(default, float):
        default = f"{default:g}"
    elif default == "":
        default = "''"
    settable = "" if spec.read_only else ", settable"
    return (f"  {spec.name}: {spec.allowed()}; default {default}{settable}\n"
            f"      {spec.description}")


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


class Names:
    """The parameter names of a schema, for ``in``: its declared names, its per-joint lists'
    names (``motor.k2``) and their per-joint aliases (``motor.k2_3``, ``motor.joint3.k2``)."""

    def __init__(self, parameters: type):
        self.parameters = parameters
        self.names = {s.name for s in schema.specs(parameters)} | {s.name for s in schema.leaves(parameters)}

    def __contains__(self, name: object) -> bool:
        return name in self.names or schema.alias(self.parameters, str(name)) is not None

    def __iter__(self):
        return iter(self.names)


def _declared(parameters: type, given: dict) -> list[Spec]:
    """The specs to declare, for the names ``given`` (the node's overrides): a per-joint list is
    declared whole (``motor.k2``) when given so, else joint by joint (``motor.k2_1``, ... as
    :func:`dd2lm_sim.schema.specs` lists them, and any other joint given, ``motor.k2_3``)."""
    whole = {s.name for s in schema.leaves(parameters) if s.joints == "list" and s.name in given}
    out, names = [], set()
    for spec in schema.specs(parameters):
        hit = schema.alias(parameters, spec.name)
        if hit is not None and hit[0].name in whole:
            if hit[0].name not in names:
                out.append(hit[0])
                names.add(hit[0].name)
            continue
        out.append(spec)
        names.add(spec.name)
    for name, value in given.items():
        hit = schema.alias(parameters, name)
        if hit is not None and name not in names:
            out.append(dataclasses.replace(hit[0].element(hit[1]), name=name,
                                           default=getattr(value, "value", 0.0)))
            names.add(name)
    return out


def not_given(node, names: Iterable[str]) -> frozenset[str]:
    """Those of ``names`` that no parameter file or ``-p`` gave ``node``."""
    return frozenset(n for n in names if n not in node._parameter_overrides)  # noqa: SLF001


def declare(node, parameters: type, argv: Iterable[str], later: Iterable[str] = ()) -> Any:
    """Declare the schema ``parameters`` on ``node``; return its validated object.

    ``later``: names not declared now; they hold the schema's default in the object
    until :func:`declare_in_force` declares them with the values the node chose (the
    arm's defaults of an arm-sized parameter that was not given: :func:`not_given`).
    Raises :class:`ParamError` for a bad value, :class:`ParameterFileError` for
    a key in a parameter file that this node does not have.
    """
    from rclpy.exceptions import (
        InvalidParameterTypeException,
        InvalidParameterValueException,
        ParameterException,
    )

    where = node.get_fully_qualified_name()
    known = Names(parameters)
    specs = _declared(parameters, node._parameter_overrides)  # noqa: SLF001 (the given names)
    has = "; this node has: " + ", ".join(s.name for s in schema.specs(parameters) if "." not in s.name)
    bad = unknown_in_files(params_files(argv), where, known)
    if bad:
        path, key = bad[0]
        raise ParameterFileError(f"{where}: unknown parameter '{key}' in {path}{has}")
    for key in command_line_parameters(argv, node.get_name(), where):
        if key not in known and key not in STANDARD and not key.startswith("qos_overrides."):
            raise ParameterFileError(f"{where}: unknown parameter '{key}' (given with -p){has}")
    given = {}
    later = set(later)
    node.undeclared = frozenset(later)
    for spec in specs:
        if spec.name in later:
            continue
        default = list(spec.default) if isinstance(spec.default, tuple) else spec.default
        try:
            given[spec.name] = node.declare_parameter(spec.name, default, descriptor(spec)).value
        except (InvalidParameterTypeException, InvalidParameterValueException,
                ParameterException) as exc:
            override = node._parameter_overrides.get(spec.name)  # noqa: SLF001 (for the message)
            value = getattr(override, "value", "?")
            spec.validate(value, where)  # raises, naming why
            raise spec.error(value, where, "refused by ROS") from exc
    return schema.build(parameters, given, where)


def declare_in_force(node, values: dict[str, Any]) -> Any:
    """Declare the parameters :func:`declare` left for later with the ``values`` in force
    (names of its ``later`` the node has no value for stay undeclared, and out of its
    ``config``); returns ``node.params`` with those values."""
    where = node.get_fully_qualified_name()
    specs = {s.name: s for s in schema.specs(type(node.params))}
    for name, value in values.items():
        spec = specs[name]
        default = list(value) if isinstance(value, tuple) else value
        node.declare_parameter(name, default, descriptor(spec))
    node.undeclared = frozenset(node.undeclared) - set(values)
    return schema.replace(node.params, values, where)


def on_set(node, apply: Callable[[Any, set[str]], None] | None = None) -> None:
    """Run ``ros2 param set`` on ``node`` through the schema of ``node.params``.

    A valid change gives ``node.params`` the new object and republishes the
    node's configuration; ``apply(new_params, changed_names)`` acts on it first
    and may refuse it by raising ValueError (its message is the reason)."""
    from rcl_interfaces.msg import SetParametersResult

    where = node.get_fully_qualified_name()
    known = Names(type(node.params))

    def callback(parameters):
        changes = {p.name: p.value for p in parameters if p.name in known}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            new = schema.replace(node.params, changes, where)
            if apply is not None:
                apply(new, set(changes))
        except ValueError as exc:  # ParamError included
            return SetParametersResult(successful=False, reason=str(exc))
        node.params = new
        node.publish_config()
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)
