"""Parameter schemas: frozen dataclasses whose fields carry their specs, and the one validator.

A schema is a frozen dataclass declared with the field helpers below
(:func:`number`, :func:`integer`, :func:`flag`, :func:`text`, :func:`choice`,
:func:`numbers`, :func:`group`). Each field's :class:`Spec` — type, default,
description, unit, range (low bound open or closed), choices, list length,
read-only — sits in its metadata. A nested schema (:func:`group`) gives
dotted names (``motor.ra_1``), or its own names when flattened. The arm's
parameters (:mod:`dd2lm_sim.params`) and every node's (``dd2lm.nodes``) are
schemas; :func:`build` turns a flat ``{dotted name: value}`` mapping into one
validated object. Every error is a :class:`ParamError` of one style: where,
the parameter, the value as given, why, and what is allowed with the unit::

    /dd2lm/dd2lm_hw: parameter 'rate_hz' = -5.0 is invalid (out of range): must be a number in [1, 10000] Hz (sample rate of the hardware node's clock)

Why is one of ``wrong type``, ``not finite``, ``not an integer``,
``out of range``, ``length N`` or ``unknown name``. Doubles accept integers;
lists of numbers are stored as tuples of floats.

Per-joint parameters (:func:`joint_numbers`, :func:`joint_integers`) are a
list with one value per joint (``motor.ra: [3.4, 5.0, 8.0]``); each may also
be given joint by joint under its aliases, ``ra_3`` (the DD2lm's names) or a
per-joint block ``joint3.ra``, which replace that joint's value. Every
per-joint list of one object has the same length (the number of joints);
:func:`shared_number` is one number for every joint or such a list. An
element's error names the joint::

    p.yaml: parameter 'motor.ra' joint 3 = -8.0 is invalid (out of range): must be a number in (0, 10000] ohm (motor armature resistance, one per joint)

A group with a defaults object (a node's arm) declares its per-joint
parameters joint by joint (``motor.ra_1``, ``motor.ra_2``: :func:`specs`),
and :func:`values` gives them so.
"""
from __future__ import annotations

import dataclasses
import functools
import math
import re
from dataclasses import dataclass
from typing import Any, Callable, Mapping

KINDS = ("bool", "integer", "double", "string", "double_array", "integer_array")
_SPEC, _GROUP = "dd2lm_spec", "dd2lm_group"


class ParamError(ValueError):
    """A parameter is missing, mistyped, outside its range or unknown."""


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: The default of a parameter that every source must give (the arm's).
REQUIRED = _Required()


@dataclass(frozen=True)
class Spec:
    """One parameter: ``kind`` is one of :data:`KINDS`; ``lo_open`` makes the low bound open."""
    name: str
    kind: str
    description: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    choices: tuple[str, ...] = ()
    length: int | None = None
    default: Any = REQUIRED
    read_only: bool = True
    #: "" (one value), "list" (one value per joint) or "shared" (one for all joints or a list)
    joints: str = ""
    #: a per-joint list's names for one joint, relative to its group, "{j}" the joint (1, 2, ...)
    aliases: tuple[str, ...] = ()
    #: a per-joint list's description of joint "{j}"
    joint_description: str = ""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"parameter '{self.name}': kind {self.kind!r} is not one of {', '.join(KINDS)}")

    def allowed(self) -> str:
        """What is allowed, e.g. 'a number in (0, 10000] ohm' or 'one of sim, comedi'."""
        if self.kind == "bool":
            return "true or false"
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.kind == "string":
            return "a string"
        rng = ""
        if self.lo is not None or self.hi is not None:
            num = (lambda x: str(int(x))) if self.kind == "integer" else (lambda x: f"{x:g}")
            lo = "(-inf" if self.lo is None else f"{'(' if self.lo_open else '['}{num(self.lo)}"
            hi = "inf)" if self.hi is None else f"{num(self.hi)}]"
            rng = f" in {lo}, {hi}" + (f" {self.unit}" if self.unit else "")
        if self.kind == "integer_array":
            return f"a list of integers{rng}" + (", one per joint" if self.joints == "list" else "")
        if self.kind == "double_array":
            n = f"{self.length} " if self.length else ""
            return f"a list of {n}numbers{rng}" + (", one per joint" if self.joints == "list" else "")
        if self.joints == "shared":
            return f"a number{rng}, or a list of them, one per joint"
        return ("an integer" if self.kind == "integer" else "a number") + rng

    def error(self, value: Any, where: str, why: str) -> ParamError:
        return ParamError(f"{where}: parameter '{self.name}' = {value!r} is invalid ({why}): must be "
                          f"{self.allowed()} ({self.description})")

    def missing(self, where: str) -> ParamError:
        return ParamError(f"{where}: parameter '{self.name}' is missing: must be {self.allowed()} "
                          f"({self.description})")

    def validate(self, value: Any, where: str) -> Any:
        """``value`` coerced to this parameter's type, or a :class:`ParamError` naming it."""
        kind = self.kind
        if kind == "bool":
            if not isinstance(value, bool):
                raise self.error(value, where, "wrong type")
            return value
        if kind == "string":
            if not isinstance(value, str):
                raise self.error(value, where, "wrong type")
            if self.choices and value not in self.choices:
                raise self.error(value, where, "unknown name")
            return value
        if self.joints == "list" or (self.joints == "shared" and _is_list(value)):
            return self._validate_joints(value, where)
        if kind in ("double_array", "integer_array"):
            if not _is_list(value):
                raise self.error(value, where, "wrong type")
            items = list(value)
            if self.length is not None and len(items) != self.length:
                raise self.error(value, where, f"length {len(items)}")
            why = next((w for w in map(self.element()._problem, items) if w), "")
            if why:
                raise self.error(value, where, why)
            return tuple(int(x) if kind == "integer_array" else float(x) for x in items)
        why = self._problem(value)
        if why:
            raise self.error(value, where, why)
        return int(value) if kind == "integer" else float(value)

    def element(self, joint: int = 0) -> "Spec":
        """The scalar spec of one joint's value of a per-joint list (``joint`` from 1: named by
        its first alias, e.g. ``motor.ra_2``; 0: the list's name)."""
        kind = "integer" if self.kind in ("integer", "integer_array") else "double"
        name, description = self.name, self.description
        if joint:
            prefix = self.name.rpartition(".")[0]
            name = (prefix + "." if prefix else "") + self.aliases[0].format(j=joint)
            description = self.joint_description.format(j=joint)
        return dataclasses.replace(self, name=name, kind=kind, description=description, joints="",
                                   aliases=(), default=REQUIRED if not joint else self.default)

    def _validate_joints(self, value: Any, where: str) -> tuple:
        if not _is_list(value):
            raise self.error(value, where, "wrong type")
        items = list(value)
        if not items:
            raise self.error(value, where, "length 0")
        one = self.element()
        for j, x in enumerate(items, 1):
            why = one._problem(x)
            if why:
                raise ParamError(f"{where}: parameter '{self.name}' joint {j} = {x!r} is invalid "
                                 f"({why}): must be {one.allowed()} ({self.description})")
        return tuple(int(x) if one.kind == "integer" else float(x) for x in items)

    def _problem(self, x: Any) -> str:
        """Why the number ``x`` is refused, or ''."""
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            return "wrong type"
        try:
            f = float(x)
        except OverflowError:
            return "out of range"
        if not math.isfinite(f):
            return "not finite"
        if self.kind == "integer" and f != int(x):
            return "not an integer"
        lo, hi = self.lo, self.hi
        if (lo is not None and (f <= lo if self.lo_open else f < lo)) or (hi is not None and f > hi):
            return "out of range"
        return ""


# --- field helpers ---------------------------------------------------------------------------
def _field(kind: str, description: str, default: Any, read_only: bool, **spec: Any) -> Any:
    s = Spec("", kind, description, default=default, read_only=read_only, **spec)
    if default is REQUIRED:
        return dataclasses.field(metadata={_SPEC: s})
    return dataclasses.field(default=default, metadata={_SPEC: s})


def number(description: str, unit: str = "", lo: float | None = None, hi: float | None = None, *,
           default: Any = REQUIRED, lo_open: bool = False, read_only: bool = True) -> Any:
    """A double [unit] in [lo, hi] (``lo_open``: (lo, hi])."""
    return _field("double", description, default if default is REQUIRED else float(default),
                  read_only, unit=unit, lo=lo, hi=hi, lo_open=lo_open)


def integer(description: str, unit: str = "", lo: int | None = None, hi: int | None = None, *,
            default: Any = REQUIRED, read_only: bool = True) -> Any:
    return _field("integer", description, default, read_only, unit=unit, lo=lo, hi=hi)


def flag(description: str, *, default: Any = REQUIRED, read_only: bool = True) -> Any:
    return _field("bool", description, default, read_only)


def text(description: str, *, default: Any = REQUIRED, read_only: bool = True) -> Any:
    return _field("string", description, default, read_only)


def choice(description: str, choices, *, default: Any = REQUIRED, read_only: bool = True) -> Any:
    """One name of ``choices`` (a sequence, or a registry mapping whose keys are the names)."""
    return _field("string", description, default, read_only, choices=tuple(choices))


def numbers(description: str, unit: str = "", lo: float | None = None, hi: float | None = None, *,
            length: int | None = None, default: Any = REQUIRED, read_only: bool = True) -> Any:
    """A list of doubles (stored as a tuple), each in [lo, hi] [unit]."""
    if default is not REQUIRED:
        default = tuple(float(x) for x in default)
    return _field("double_array", description, default, read_only, unit=unit, lo=lo, hi=hi,
                  length=length)


def integers(description: str, unit: str = "", lo: int | None = None, hi: int | None = None, *,
             default: Any = REQUIRED, read_only: bool = True) -> Any:
    """A list of integers (stored as a tuple), each in [lo, hi] [unit]."""
    if default is not REQUIRED:
        default = tuple(int(x) for x in default)
    return _field("integer_array", description, default, read_only, unit=unit, lo=lo, hi=hi)


def joint_numbers(template: str, unit: str = "", lo: float | None = None, hi: float | None = None, *,
                  aliases: tuple[str, ...], lo_open: bool = False, read_only: bool = True) -> Any:
    """A per-joint list of doubles [unit] in [lo, hi]; ``template`` describes joint ``{j}``
    ("motor {j} armature resistance"), ``aliases`` its per-joint names ("ra_{j}")."""
    return _field("double_array", _list_description(template), REQUIRED, read_only, unit=unit, lo=lo,
                  hi=hi, lo_open=lo_open, joints="list", aliases=aliases, joint_description=template)


def joint_integers(template: str, unit: str = "", lo: int | None = None, hi: int | None = None, *,
                   aliases: tuple[str, ...], read_only: bool = True) -> Any:
    """A per-joint list of integers (see :func:`joint_numbers`)."""
    return _field("integer_array", _list_description(template), REQUIRED, read_only, unit=unit, lo=lo,
                  hi=hi, joints="list", aliases=aliases, joint_description=template)


def shared_number(description: str, unit: str = "", lo: float | None = None, hi: float | None = None,
                  *, lo_open: bool = False, read_only: bool = True) -> Any:
    """A double [unit] in [lo, hi] for every joint, or a list of them, one per joint."""
    return _field("double", description, REQUIRED, read_only, unit=unit, lo=lo, hi=hi,
                  lo_open=lo_open, joints="shared")


def _list_description(template: str) -> str:
    return template.replace(" {j}", "") + ", one per joint"


def _is_list(value: Any) -> bool:
    return not isinstance(value, (str, bytes, Mapping)) and hasattr(value, "__len__") \
        and hasattr(value, "__iter__")


def group(schema: type, *, flatten: bool = False, defaults: Callable[[], Any] | None = None) -> Any:
    """A nested schema: its names get the field's name as prefix (``motor.ra_1``) unless
    ``flatten``. ``defaults()`` gives a default object (e.g. the shipped file's arm);
    without it the group's own defaults apply."""
    meta = {_GROUP: (schema, flatten)}
    if defaults is not None:
        return dataclasses.field(default_factory=defaults, metadata=meta)
    if all(s.default is not REQUIRED for s in specs(schema)):
        return dataclasses.field(default_factory=schema, metadata=meta)
    return dataclasses.field(metadata=meta)


# --- reading schemas -------------------------------------------------------------------------
def groups(schema: type) -> dict[str, type]:
    """The nested schemas of ``schema`` by field name."""
    return {f.name: f.metadata[_GROUP][0] for f in dataclasses.fields(schema) if _GROUP in f.metadata}


@functools.cache
def leaves(schema: type) -> tuple[Spec, ...]:
    """Every parameter of ``schema`` with its full dotted name, in declaration order, a per-joint
    list as one list; a group with a ``defaults`` factory gives its parameters that object's
    values as defaults."""
    out: list[Spec] = []
    for f in dataclasses.fields(schema):
        if _GROUP in f.metadata:
            inner, flatten = f.metadata[_GROUP]
            prefix = "" if flatten else f.name + "."
            given = _leaf_values(f.default_factory()) if f.default_factory is not dataclasses.MISSING \
                and _has_required(inner) else {}
            out += [dataclasses.replace(s, name=prefix + s.name, default=given.get(s.name, s.default))
                    for s in leaves(inner)]
        elif _SPEC in f.metadata:
            out.append(dataclasses.replace(f.metadata[_SPEC], name=f.name))
    return tuple(out)


@functools.cache
def specs(schema: type) -> tuple[Spec, ...]:
    """The parameters of ``schema`` as declared (on ROS, in ``--help``): :func:`leaves`, with a
    per-joint list that has a default given joint by joint under its first alias
    (``motor.ra_1``, ``motor.ra_2``; a per-joint list without a default stays one list)."""
    out: list[Spec] = []
    for s in leaves(schema):
        if s.joints == "list" and s.default is not REQUIRED:
            out += [dataclasses.replace(s.element(j), default=v) for j, v in enumerate(s.default, 1)]
        else:
            out.append(s)
    return tuple(out)


def _has_required(schema: type) -> bool:
    return any(s.default is REQUIRED for s in leaves(schema))


def _leaf_values(obj: Any) -> dict[str, Any]:
    """The flat ``{dotted name: value}`` of a schema object, a per-joint list as one list."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if _GROUP in f.metadata:
            prefix = "" if f.metadata[_GROUP][1] else f.name + "."
            out.update({prefix + k: v for k, v in _leaf_values(value).items()})
        elif _SPEC in f.metadata:
            out[f.name] = value
    return out


def values(obj: Any) -> dict[str, Any]:
    """The flat ``{dotted name: value}`` of a schema object (the inverse of :func:`build`), a
    per-joint list joint by joint under its first alias (``motor.ra_1``, ...)."""
    lists = {s.name: s for s in leaves(type(obj)) if s.joints == "list"}
    out: dict[str, Any] = {}
    for name, value in _leaf_values(obj).items():
        spec = lists.get(name)
        if spec is None:
            out[name] = value
        else:
            out.update({spec.element(j).name: v for j, v in enumerate(value, 1)})
    return out


@functools.cache
def _alias_patterns(schema: type) -> tuple[tuple[re.Pattern, Spec], ...]:
    """(regex of a per-joint alias with the joint as its group, the list's spec)."""
    out = []
    for s in leaves(schema):
        prefix = s.name.rpartition(".")[0]
        for alias in s.aliases:
            text = re.escape((prefix + "." if prefix else "") + alias).replace(r"\{j\}", "([1-9][0-9]*)")
            out.append((re.compile(text + "$"), s))
    return tuple(out)


def alias(schema: type, name: str) -> tuple[Spec, int] | None:
    """(the per-joint list's spec, joint from 1) that the dotted ``name`` is an alias of, or None."""
    for pattern, spec in _alias_patterns(schema):
        hit = pattern.match(name)
        if hit:
            return spec, int(hit.group(1))
    return None


def known(schema: type, name: str) -> bool:
    """Whether ``name`` is a parameter of ``schema`` (a leaf, a declared name or an alias)."""
    return name in {s.name for s in leaves(schema)} or name in {s.name for s in specs(schema)} \
        or alias(schema, name) is not None


def build(schema: type, given: Mapping[str, Any], where: str) -> Any:
    """The ``schema`` object of the flat mapping ``given``, every value validated; absent ones
    take their default, and a REQUIRED or unknown one is an error naming it. A per-joint
    list's aliases (``motor.ra_2``, ``motor.joint2.ra``) set its joints' values."""
    known_leaves = {s.name: s for s in leaves(schema)}
    per_joint: dict[str, dict[int, Any]] = {}
    plain = {}
    for name, value in given.items():
        if name in known_leaves:
            plain[name] = value
            continue
        hit = alias(schema, str(name))
        if hit is None:
            name = str(name)
            prefix = name.rpartition(".")[0]
            near = [k for k in known_leaves if k.rpartition(".")[0] == prefix] or list(known_leaves)
            near = [f"{k} (or {known_leaves[k].element(1).name}, ...)" if known_leaves[k].aliases else k
                    for k in near]
            raise ParamError(f"{where}: unknown parameter '{name}'; known: {', '.join(near)}")
        spec, j = hit
        per_joint.setdefault(spec.name, {})[j] = spec.element(j).validate(value, where)
    checked = {}
    for name, spec in known_leaves.items():
        if name in plain:
            checked[name] = spec.validate(plain[name], where)
        elif name in per_joint and spec.joints == "list":
            checked[name] = _from_joints(spec, per_joint.pop(name), where)
            continue
        elif spec.default is REQUIRED:
            raise spec.missing(where)
        else:
            checked[name] = spec.default
        if name in per_joint:
            checked[name] = _set_joints(spec, checked[name], per_joint.pop(name), where)
    _same_joint_count(known_leaves, checked, where)
    return _assemble(schema, checked, "")


def _from_joints(spec: Spec, by_joint: dict[int, Any], where: str) -> tuple:
    """A per-joint list given joint by joint only: joints 1..n all present."""
    for j in range(1, max(by_joint) + 1):
        if j not in by_joint:
            raise spec.element(j).missing(where)
    return tuple(by_joint[j] for j in range(1, len(by_joint) + 1))


def _set_joints(spec: Spec, value: tuple, by_joint: dict[int, Any], where: str) -> tuple:
    """``value`` (the list) with the joints of ``by_joint`` replaced; joints 1..m all given,
    m beyond the list, are the whole list (a recorded n-joint arm over another file)."""
    out = list(value)
    last = max(by_joint)
    if last > len(out) and sorted(by_joint) == list(range(1, last + 1)):
        return tuple(by_joint[j] for j in range(1, last + 1))
    for j, x in sorted(by_joint.items()):
        if j > len(out):
            raise ParamError(f"{where}: parameter '{spec.element(j).name}' names joint {j}, but "
                             f"'{spec.name}' has {len(out)} values (one per joint)")
        out[j - 1] = x
    return tuple(out)


def _same_joint_count(leaves_: Mapping[str, Spec], checked: Mapping[str, Any], where: str) -> None:
    """Every per-joint list (and every shared value given as a list) has the same length."""
    first = None
    for name, spec in leaves_.items():
        value = checked[name]
        if not spec.joints or not isinstance(value, tuple):
            continue
        if first is None:
            first = (name, len(value))
        elif len(value) != first[1]:
            raise ParamError(f"{where}: parameter '{name}' has {len(value)} values but "
                             f"'{first[0]}' has {first[1]}: each per-joint parameter needs one "
                             f"value per joint")


def _assemble(schema: type, flat: Mapping[str, Any], prefix: str) -> Any:
    kwargs = {}
    for f in dataclasses.fields(schema):
        if _GROUP in f.metadata:
            inner, flatten = f.metadata[_GROUP]
            kwargs[f.name] = _assemble(inner, flat, prefix if flatten else f"{prefix}{f.name}.")
        elif _SPEC in f.metadata:
            kwargs[f.name] = flat[prefix + f.name]
    return schema(**kwargs)


def replace(obj: Any, changes: Mapping[str, Any], where: str) -> Any:
    """A copy of ``obj`` with ``changes`` (dotted names, per-joint aliases too) validated and
    applied."""
    return build(type(obj), {**_leaf_values(obj), **changes}, where)


class JointAliases:
    """A schema group whose per-joint lists may be read joint by joint under their aliases
    (``motor.ra_2`` is ``motor.ra[1]``)."""

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        hit = alias(type(self), name)
        if hit is None:
            raise AttributeError(f"'{type(self).__name__}' object has no attribute '{name}'")
        spec, j = hit
        value = object.__getattribute__(self, spec.name)
        if j > len(value):
            raise AttributeError(f"'{name}': joint {j}, but '{spec.name}' has {len(value)} values")
        return value[j - 1]
