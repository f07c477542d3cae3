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
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

KINDS = ("bool", "integer", "double", "string", "double_array")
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
        if self.kind == "double_array":
            n = f"{self.length} " if self.length else ""
            return f"a list of {n}numbers{rng}"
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
        if kind == "double_array":
            if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__") \
                    or not hasattr(value, "__iter__"):
                raise self.error(value, where, "wrong type")
            items = list(value)
            if self.length is not None and len(items) != self.length:
                raise self.error(value, where, f"length {len(items)}")
            why = next((w for w in map(self._problem, items) if w), "")
            if why:
                raise self.error(value, where, why)
            return tuple(float(x) for x in items)
        why = self._problem(value)
        if why:
            raise self.error(value, where, why)
        return int(value) if kind == "integer" else float(value)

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
def specs(schema: type) -> tuple[Spec, ...]:
    """Every parameter of ``schema`` with its full dotted name, in declaration order; a group
    with a ``defaults`` factory gives its parameters that object's values as defaults."""
    out: list[Spec] = []
    for f in dataclasses.fields(schema):
        if _GROUP in f.metadata:
            inner, flatten = f.metadata[_GROUP]
            prefix = "" if flatten else f.name + "."
            given = values(f.default_factory()) if f.default_factory is not dataclasses.MISSING \
                and _has_required(inner) else {}
            out += [dataclasses.replace(s, name=prefix + s.name, default=given.get(s.name, s.default))
                    for s in specs(inner)]
        elif _SPEC in f.metadata:
            out.append(dataclasses.replace(f.metadata[_SPEC], name=f.name))
    return tuple(out)


def _has_required(schema: type) -> bool:
    return any(s.default is REQUIRED for s in specs(schema))


def values(obj: Any) -> dict[str, Any]:
    """The flat ``{dotted name: value}`` of a schema object (the inverse of :func:`build`)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if _GROUP in f.metadata:
            prefix = "" if f.metadata[_GROUP][1] else f.name + "."
            out.update({prefix + k: v for k, v in values(value).items()})
        elif _SPEC in f.metadata:
            out[f.name] = value
    return out


def build(schema: type, given: Mapping[str, Any], where: str) -> Any:
    """The ``schema`` object of the flat mapping ``given``, every value validated; absent ones
    take their default, and a REQUIRED or unknown one is an error naming it."""
    known = {s.name: s for s in specs(schema)}
    unknown = [name for name in given if name not in known]
    if unknown:
        name = str(unknown[0])
        prefix = name.rpartition(".")[0]
        near = [k for k in known if k.rpartition(".")[0] == prefix] or list(known)
        raise ParamError(f"{where}: unknown parameter '{name}'; known: {', '.join(near)}")
    checked = {}
    for name, spec in known.items():
        if name in given:
            checked[name] = spec.validate(given[name], where)
        elif spec.default is REQUIRED:
            raise spec.missing(where)
        else:
            checked[name] = spec.default
    return _assemble(schema, checked, "")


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
    """A copy of ``obj`` with ``changes`` (dotted names) validated and applied."""
    return build(type(obj), {**values(obj), **changes}, where)
