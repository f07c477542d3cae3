"""Arms that differ from a nominal arm in some parameter values (Monte-Carlo samples, §4.4).

A parameter of a simulated arm lives in the parameters (:class:`~dd2lm_sim.params.Params`),
in its bond-graph model file, or in both: the DD2lm's file binds its masses and lengths to
the parameters (``mm: arm.mm``), an imported file gives its links as numbers (``m2: 0.43``),
and a file's numeric motor constants and viscous friction (``k2_2``, ``ra_2``, ``b_2``) must
equal the parameters' (:func:`~dd2lm_sim.arm_model.check_parameters`). :func:`arm_keys`
names what a variant of an arm may set — the model file's parameters and the plant's
per-joint motor and friction values (``k2_j``, ``ra_j``, ``b_j``, ``B_j``, ``f1_j``,
``f2_j``) — and :func:`arm_variant` sets each value everywhere it lives, so a varied
motor constant stays consistent and a varied link mass reaches the equations.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Mapping

from dd2lm_sim.params import Params, resolve_key
from dd2lm_sim.schema import alias

#: the plant's per-joint parameters: motor constants, friction (viscous, stiction slope and levels)
PLANT_KEYS = ("k2", "ra", "b", "B", "f1", "f2")
#: a model file's numeric parameter that is one joint's motor or friction value too
_JOINT_VALUE = re.compile(r"^(k2|ra|b)_?([1-9][0-9]*)$")
_GROUP = {"k2": "motor", "ra": "motor", "b": "friction", "B": "friction", "f1": "friction", "f2": "friction"}


@dataclass(frozen=True)
class Target:
    """Where one key's value goes: a parameter (``group.key``), a model-file number, or both."""
    param: str | None = None
    model: str | None = None


@dataclass(frozen=True)
class ArmVariant:
    """A variant's parameters and its model file's numbers (name -> value; empty: the file's)."""
    params: Params
    model_values: dict[str, float] = field(default_factory=dict)


def _field(param: str) -> tuple[str, int]:
    """The parameter list a ``group.key`` name sets and the joint (0: a whole value)."""
    group, leaf = resolve_key(param)
    hit = alias(Params, f"{group}.{leaf}")
    return (hit[0].name, hit[1]) if hit is not None else (f"{group}.{leaf}", 0)


def arm_keys(model) -> dict[str, Target]:
    """Every key a variant of ``model`` (an :class:`~dd2lm_sim.arm_model.ArmModel`) may set,
    in order: the model file's parameters (the ``arm`` group's lengths and masses for a
    backend without a file), then the plant's per-joint values the file does not name."""
    sources = getattr(model.rigid, "parameter_sources", None)
    if sources is None:
        sources = {k: f"arm.{k}" for k in ("l1", "l2", "m1", "m2", "mm")}
    keys: dict[str, Target] = {}
    for name, binding in sources.items():
        if isinstance(binding, str):
            keys[name] = Target(param=binding)
            continue
        hit = _JOINT_VALUE.match(name)
        if hit is not None and int(hit.group(2)) <= model.n_joints:
            keys[name] = Target(f"{_GROUP[hit.group(1)]}.{hit.group(1)}_{hit.group(2)}", name)
        else:
            keys[name] = Target(model=name)
    named = {_field(t.param) for t in keys.values() if t.param is not None}
    for key in PLANT_KEYS:
        for j in range(1, model.n_joints + 1):
            param = f"{_GROUP[key]}.{key}_{j}"
            if _field(param) not in named:
                keys[f"{key}_{j}"] = Target(param=param)
    return keys


def nominal_values(model, keys) -> dict[str, float]:
    """The nominal value of each of ``keys`` (see :func:`arm_keys`) on ``model``."""
    table = arm_keys(model)
    _check(model, keys, table)
    out = {}
    for key in keys:
        target = table[key]
        if target.param is not None:
            group, leaf = resolve_key(target.param)
            out[key] = float(getattr(getattr(model.params, group), leaf))
        else:
            out[key] = float(model.rigid.parameter_sources[target.model])
    return out


def arm_variant(model, values: Mapping[str, float], strict: bool = True) -> ArmVariant:
    """``model``'s arm with ``values`` (key -> number, keys of :func:`arm_keys`): each set in
    the parameters, the model file's numbers, or both. ``strict`` False passes any other key
    to the parameters (a scenario's overrides, e.g. ``aa_filter``)."""
    table = arm_keys(model)
    if strict:
        _check(model, values, table)
    changes, numbers = {}, {}
    for key, value in values.items():
        target = table.get(key, Target(param=key))
        if target.param is not None:
            changes[target.param] = value
        if target.model is not None:
            numbers[target.model] = float(value)
    return ArmVariant(model.params.replace(**changes) if changes else model.params, numbers)


def variant_model(model, values: Mapping[str, float], strict: bool = True):
    """The :class:`~dd2lm_sim.arm_model.ArmModel` of :func:`arm_variant` (``model``'s backend
    and file), or ``model`` itself for no values."""
    if not values:
        return model
    from dd2lm_sim.arm_model import build_arm_model

    variant = arm_variant(model, values, strict)
    return build_arm_model(variant.params, model.backend, model.model_file, variant.model_values)


def _check(model, keys, table) -> None:
    """A ValueError naming the first of ``keys`` that is not one of the arm's, and the allowed."""
    for key in keys:
        if key not in table:
            source = model.model_file or ("config/models/dd2lm.yaml" if model.backend == "bondgraph"
                                          else f"the {model.backend} arm")
            raise ValueError(f"unknown parameter '{key}' for the arm of {source}; allowed: "
                             f"{', '.join(table)}")
