"""Bond-graph model files: parse and validate a YAML/dict description.

A model is ``parameters`` (name → ``group.key`` binding into
:class:`dd2lm_sim.params.Params`, or a number), ``elements`` (name → type and
constitutive data), ``bonds`` (power direction ``from → to``; ``active``
bonds carry a flow signal without power; ``effort_from`` pins causality),
``outputs`` (name → expression), ``urdf`` (the URDF an imported arm was made from, for
``robot_description``; relative to the file) and ``joints`` (how the arm's joints map onto
the graph). Every error names the element or bond and what is wrong.
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import sympy as sp
import yaml
from sympy.parsing.sympy_parser import convert_xor, standard_transformations

from dd2lm_sim.params import ParamError, bind_values
from dd2lm_sim.paths import config_dir

DEFAULT_MODEL_FILE = config_dir() / "models" / "dd2lm.yaml"

ONE_PORTS = ("Se", "Sf", "SS", "C", "I", "R")
TWO_PORTS = ("TF", "MTF", "GY", "MGY")
JUNCTIONS = ("0", "1")
ELEMENT_TYPES = ONE_PORTS + TWO_PORTS + JUNCTIONS
STORAGE = ("C", "I")
#: keys each element type accepts besides ``type``
ELEMENT_KEYS = {
    "Se": {"effort", "input"}, "Sf": {"flow", "input"},
    "SS": {"imposes", "value", "input", "output"},
    "C": {"compliance", "law"}, "I": {"inertia", "law"},
    "R": {"resistance", "law"},
    "TF": {"modulus"}, "MTF": {"modulus"}, "GY": {"modulus"}, "MGY": {"modulus"},
    "0": set(), "1": set(),
}
#: sympy functions allowed in expressions
FUNCTIONS = {name: getattr(sp, name) for name in (
    "sin", "cos", "tan", "exp", "log", "sqrt", "sign", "Abs", "tanh", "atan2", "Piecewise",
    "Heaviside", "Min", "Max", "pi")}


#: what an expression may contain (sympy's parser evaluates Python: allow arithmetic only)
_EXPR_CHARS = re.compile(r"^[A-Za-z0-9_ .+\-*/()^,]*$")


class ModelError(ValueError):
    """A malformed bond-graph model file; the message names the element or bond."""


@dataclass(frozen=True)
class Element:
    """One bond-graph element; ``expr`` holds its constitutive data as sympy."""
    name: str
    kind: str
    expr: sp.Expr | None = None      # value (S), modulus (TF/GY), coefficient (C/I/R)
    law: sp.Eq | None = None          # explicit constitutive law (C, I, R)
    input: str | None = None          # input name of a source without a value
    output: str | None = None         # SS: output name of the variable it measures
    imposes: str | None = None        # SS: 'effort' or 'flow' it imposes (None: causality decides)


@dataclass(frozen=True)
class Bond:
    """A power bond ``tail → head`` (the half arrow points at ``head``)."""
    index: int
    tail: str
    head: str
    active: bool = False              # carries the tail junction's flow, no power
    effort_from: str | None = None    # pinned causality: the end that sets the effort

    def label(self) -> str:
        return f"bond {self.index} ({self.tail} -> {self.head})"

    def other(self, name: str) -> str:
        return self.head if name == self.tail else self.tail


@dataclass(frozen=True)
class Joint:
    """An arm joint: angle = state of C ``angle``, velocity = flow of junction ``velocity``."""
    angle: str
    velocity: str
    actuator: str | None = None       # element next to ``velocity`` that drives it
    friction: tuple[str, ...] = ()    # R elements removed in the friction-free variant
    name: str = ""                    # the joint's name (JointState.name; URDF joint name)


@dataclass(frozen=True)
class BondGraph:
    name: str
    parameters: dict[str, Any]        # name -> "group.key" or float
    elements: dict[str, Element]
    bonds: tuple[Bond, ...]
    outputs: dict[str, sp.Expr] = field(default_factory=dict)
    joints: tuple[Joint, ...] = ()
    source: str = "model"

    def bonds_of(self, name: str) -> list[Bond]:
        return [b for b in self.bonds if name in (b.tail, b.head)]

    def storage(self) -> list[str]:
        return [n for n, e in self.elements.items() if e.kind in STORAGE]

    def parameter_symbols(self) -> tuple[sp.Symbol, ...]:
        return tuple(sp.Symbol(n) for n in sorted(self.parameters))

    def replace(self, **changes: Any) -> "BondGraph":
        return dataclasses.replace(self, **changes)


def load_model(path: str | Path | None = None) -> BondGraph:
    """Read and validate a model file (default: the shipped DD2lm)."""
    path = Path(path) if path is not None else DEFAULT_MODEL_FILE
    try:
        text = path.read_text()
    except OSError as exc:
        raise ModelError(f"cannot read model file {path}: {exc.strerror}") from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ModelError(f"{path}: invalid YAML: {exc}") from exc
    return model_from_dict(data, str(path))


def _fail(source: str, msg: str) -> ModelError:
    return ModelError(f"{source}: {msg}")


def parse_expr(text: Any, names: Mapping[str, sp.Symbol], where: str, source: str) -> sp.Expr:
    """Parse ``text`` with only ``names`` and :data:`FUNCTIONS` defined."""
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise _fail(source, f"{where}: expected a number or an expression, got {text!r}")
    if isinstance(text, (int, float)):
        if not math.isfinite(text):
            raise _fail(source, f"{where}: {text!r} is not a finite number")
        return sp.nsimplify(text) if float(text).is_integer() else sp.Float(text)
    if not _EXPR_CHARS.match(str(text)) or "__" in str(text):
        raise _fail(source, f"{where}: {text!r} is not an arithmetic expression (use names, "
                            "numbers, + - * / ** ^ ( ) and functions like sin, cos, sign)")
    local = dict(FUNCTIONS)
    local.update(names)
    try:
        expr = sp.parse_expr(str(text), local_dict=local, evaluate=True,
                             transformations=standard_transformations + (convert_xor,))
    except Exception as exc:  # sympy raises many types on bad syntax
        raise _fail(source, f"{where}: cannot parse expression {text!r}: {exc}") from None
    if not isinstance(expr, sp.Expr):
        raise _fail(source, f"{where}: {text!r} is not an expression")
    unknown = sorted(s.name for s in expr.free_symbols if s.name not in names)
    if unknown:
        raise _fail(source, f"{where}: undefined parameter '{unknown[0]}' in {text!r}")
    return expr


def _kind(name: str, raw: Any, source: str) -> str:
    kind = str(raw) if isinstance(raw, (str, int)) and not isinstance(raw, bool) else None
    if kind not in ELEMENT_TYPES:
        raise _fail(source, f"element '{name}': unknown element type {raw!r}; "
                            f"allowed: {', '.join(ELEMENT_TYPES)}")
    return kind


def _bond(i: int, raw: Any, source: str) -> Bond:
    if isinstance(raw, (list, tuple)):
        if len(raw) not in (2, 3) or (len(raw) == 3 and raw[2] != "active"):
            raise _fail(source, f"bond {i}: write [tail, head] or [tail, head, active], got {raw!r}")
        return Bond(i, str(raw[0]), str(raw[1]), active=len(raw) == 3)
    if isinstance(raw, Mapping):
        extra = set(raw) - {"from", "to", "active", "effort_from"}
        if extra or "from" not in raw or "to" not in raw:
            raise _fail(source, f"bond {i}: needs 'from' and 'to' (optional 'active', "
                                f"'effort_from'), got {dict(raw)!r}")
        bond = Bond(i, str(raw["from"]), str(raw["to"]), bool(raw.get("active", False)),
                    None if raw.get("effort_from") is None else str(raw["effort_from"]))
        if bond.effort_from is not None and bond.effort_from not in (bond.tail, bond.head):
            raise _fail(source, f"{bond.label()}: effort_from '{bond.effort_from}' is not one "
                                "of its ends")
        return bond
    raise _fail(source, f"bond {i}: expected [tail, head] or a mapping, got {raw!r}")


def model_from_dict(data: Any, source: str = "model") -> BondGraph:
    """Validate a model given as plain data (what the YAML file holds)."""
    if not isinstance(data, Mapping):
        raise _fail(source, "a model file is a mapping with 'elements' and 'bonds'")
    unknown = set(data) - {"name", "description", "parameters", "elements", "bonds",
                           "outputs", "joints", "urdf"}
    if unknown:
        raise _fail(source, f"unknown top-level key '{sorted(unknown)[0]}'")
    if not isinstance(data.get("urdf", ""), str):
        raise _fail(source, f"'urdf' = {data['urdf']!r} must be the file name of the URDF the "
                            "model was made from (relative to the model file)")
    params = data.get("parameters") or {}
    if not isinstance(params, Mapping):
        raise _fail(source, "'parameters' must map names to 'group.key' or numbers")
    for pname, binding in params.items():
        if not (isinstance(binding, str) and "." in binding) and not (
                isinstance(binding, (int, float)) and not isinstance(binding, bool)):
            raise _fail(source, f"parameter '{pname}': bind it to a Params field like "
                                f"'arm.l1' or give a number, got {binding!r}")
    raw_elements = data.get("elements")
    if not isinstance(raw_elements, Mapping) or not raw_elements:
        raise _fail(source, "'elements' must be a non-empty mapping name -> {type: ...}")
    kinds = {}
    for name, spec in raw_elements.items():
        if not isinstance(spec, Mapping) or "type" not in spec:
            raise _fail(source, f"element '{name}': needs a 'type'")
        kinds[str(name)] = _kind(name, spec["type"], source)
    clash = set(kinds) & set(params)
    if clash:
        raise _fail(source, f"element '{sorted(clash)[0]}' has the name of a parameter")
    param_names = {n: sp.Symbol(n) for n in params}
    states = {n: sp.Symbol(n) for n, k in kinds.items() if k in STORAGE}
    elements = {}
    for name, spec in raw_elements.items():
        name = str(name)
        elements[name] = _element(name, kinds[name], spec, param_names, states, source)
    taken = dict.fromkeys(params, "a parameter")
    taken.update(dict.fromkeys(states, "a state"))
    for el in elements.values():
        if el.input is not None:
            if el.input in taken:
                raise _fail(source, f"element '{el.name}': input name '{el.input}' is already "
                                    f"{taken[el.input]}")
            taken[el.input] = f"the input of '{el.name}'"
    if not isinstance(data.get("bonds") or [], list):
        raise _fail(source, "'bonds' must be a list of [tail, head] pairs")
    bonds = tuple(_bond(i, raw, source) for i, raw in enumerate(data.get("bonds") or []))
    model = BondGraph(str(data.get("name", "model")), dict(params), elements, bonds,
                      source=source)
    _check_structure(model)
    outputs = _outputs(model, data.get("outputs") or {}, param_names, states)
    joints = _joints(model, data.get("joints") or [])
    return model.replace(outputs=outputs, joints=joints)


def _element(name, kind, spec, params, states, source) -> Element:
    where = f"element '{name}'"
    extra = set(spec) - {"type"} - ELEMENT_KEYS[kind]
    if extra:
        raise _fail(source, f"{where}: key '{sorted(extra)[0]}' is not allowed for {kind} "
                            f"(allowed: {', '.join(sorted(ELEMENT_KEYS[kind])) or 'none'})")
    if kind in ("Se", "Sf"):
        key = "effort" if kind == "Se" else "flow"
        if key in spec:
            return Element(name, kind, parse_expr(spec[key], params, f"{where} {key}", source))
        return Element(name, kind, input=str(spec.get("input", name)))
    if kind == "SS":
        imposes = spec.get("imposes")
        if imposes not in (None, "effort", "flow"):
            raise _fail(source, f"{where}: imposes must be 'effort' or 'flow', got {imposes!r}")
        value = (parse_expr(spec["value"], params, f"{where} value", source)
                 if "value" in spec else None)
        return Element(name, kind, value, input=None if value is not None else
                       str(spec.get("input", name)), output=str(spec.get("output", name)),
                       imposes=imposes)
    if kind in TWO_PORTS:
        if "modulus" not in spec:
            raise _fail(source, f"{where}: {kind} needs a 'modulus'")
        expr = parse_expr(spec["modulus"], dict(params, **states), f"{where} modulus", source)
        used = sorted(s.name for s in expr.free_symbols if s.name in states)
        if used and not kind.startswith("M"):
            raise _fail(source, f"{where}: a {kind} modulus must be constant but uses state "
                                f"'{used[0]}'; use M{kind} for a modulated {kind}")
        return Element(name, kind, expr)
    if kind in JUNCTIONS:
        return Element(name, kind)
    coeff = {"C": "compliance", "I": "inertia", "R": "resistance"}[kind]
    if ("law" in spec) == (coeff in spec):
        raise _fail(source, f"{where}: give exactly one of '{coeff}' and 'law'")
    if coeff in spec:
        return Element(name, kind, parse_expr(spec[coeff], params, f"{where} {coeff}", source))
    local = dict(params)
    var = {"C": "q", "I": "p", "R": None}[kind]
    text = str(spec["law"])
    lhs, sep, rhs = text.partition("=")
    allowed_lhs = {"C": ("e",), "I": ("f",), "R": ("e", "f")}[kind]
    if not sep or lhs.strip() not in allowed_lhs:
        raise _fail(source, f"{where}: law must read "
                            f"{' or '.join(a + ' = ...' for a in allowed_lhs)}, got {text!r}")
    arg = var or ("f" if lhs.strip() == "e" else "e")
    local[arg] = sp.Symbol(arg)
    body = parse_expr(rhs, local, f"{where} law", source)
    return Element(name, kind, law=sp.Eq(sp.Symbol(lhs.strip()), body))


def _check_structure(model: BondGraph) -> None:
    src = model.source
    for b in model.bonds:
        for end in (b.tail, b.head):
            if end not in model.elements:
                raise _fail(src, f"{b.label()} is dangling: unknown element '{end}'")
        if b.tail == b.head:
            raise _fail(src, f"{b.label()} joins an element to itself")
        if b.active and model.elements[b.tail].kind != "1":
            raise _fail(src, f"{b.label()}: an active bond must start at a 1 junction (it carries that flow)")
    for name, el in model.elements.items():
        bonds = model.bonds_of(name)
        if el.kind in ONE_PORTS and len(bonds) != 1:
            raise _fail(src, f"element '{name}' ({el.kind}) must have exactly one bond, "
                             f"has {len(bonds)}")
        if el.kind in TWO_PORTS:
            ins = [b for b in bonds if b.head == name]
            outs = [b for b in bonds if b.tail == name]
            if len(ins) != 1 or len(outs) != 1:
                raise _fail(src, f"element '{name}' ({el.kind}) needs one bond in and one "
                                 f"out, has {len(ins)} in and {len(outs)} out")
        if el.kind in JUNCTIONS and len(bonds) < 2:
            raise _fail(src, f"junction '{name}' has {len(bonds)} bond"
                             f"{'' if len(bonds) == 1 else 's'}; a junction needs at least two")
        if el.kind in ONE_PORTS and bonds[0].active and bonds[0].tail == name:
            raise _fail(src, f"{bonds[0].label()}: an active bond must start at a junction")


def _outputs(model, raw, params, states) -> dict[str, sp.Expr]:
    if not isinstance(raw, Mapping):
        raise _fail(model.source, "'outputs' must map output names to expressions")
    junctions = {n: sp.Symbol(n) for n, e in model.elements.items() if e.kind in JUNCTIONS}
    names = dict(params, **states, **junctions)
    names.update({e.input: sp.Symbol(e.input) for e in model.elements.values() if e.input})
    reserved = [k for k in raw if str(k).startswith("_")]
    if reserved:
        raise _fail(model.source, f"output '{reserved[0]}': names starting with '_' are reserved")
    outs = {str(k): parse_expr(v, names, f"output '{k}'", model.source) for k, v in raw.items()}
    for e in model.elements.values():
        if e.output is not None and e.output in outs:
            raise _fail(model.source, f"element '{e.name}': SS output '{e.output}' is also "
                                      "listed under outputs")
    return outs


def _joints(model, raw) -> tuple[Joint, ...]:
    if not isinstance(raw, list):
        raise _fail(model.source, "'joints' must be a list of {angle, velocity, actuator, "
                                  "friction} entries")
    joints = []
    for i, spec in enumerate(raw):
        where = f"joint {i + 1}"
        if not isinstance(spec, Mapping) or not {"angle", "velocity"} <= set(spec):
            raise _fail(model.source, f"{where}: needs 'angle' (a C element) and 'velocity' "
                                      "(a junction)")
        angle, vel = str(spec["angle"]), str(spec["velocity"])
        if model.elements.get(angle, Element("", "")).kind != "C":
            raise _fail(model.source, f"{where}: angle '{angle}' is not a C element")
        if model.elements.get(vel, Element("", "")).kind not in JUNCTIONS:
            raise _fail(model.source, f"{where}: velocity '{vel}' is not a junction")
        act = spec.get("actuator")
        if act is not None and not any(b.other(vel) == act for b in model.bonds_of(vel)):
            raise _fail(model.source, f"{where}: actuator '{act}' is not bonded to '{vel}'")
        raw_fric = spec.get("friction") or []
        if not isinstance(raw_fric, (list, str)):
            raise _fail(model.source, f"{where}: friction must be a list of R elements")
        fric = (raw_fric,) if isinstance(raw_fric, str) else tuple(str(x) for x in raw_fric)
        for r in fric:
            if model.elements.get(r, Element("", "")).kind != "R":
                raise _fail(model.source, f"{where}: friction '{r}' is not an R element")
        name = str(spec.get("name") or f"joint{i + 1}")
        if any(j.name == name for j in joints):
            raise _fail(model.source, f"{where}: name '{name}' is used by an earlier joint")
        joints.append(Joint(angle, vel, None if act is None else str(act), fric, name))
    return tuple(joints)


def bind_parameters(model: BondGraph, params=None, overrides: Mapping[str, float] | None = None
                    ) -> dict[str, float]:
    """Numeric value of each model parameter from ``params`` (a Params) and overrides."""
    try:
        return bind_values(model.parameters, params, overrides)
    except ParamError as exc:
        raise ModelError(f"{model.source}: {exc}") from None


def source_urdf(model_file: str | Path) -> str | None:
    """The text of the URDF model file ``model_file`` was made from (its ``urdf`` key, relative
    to the model file; ``dd2lm bondgraph from-urdf`` writes it), or None if it names none."""
    path = Path(model_file)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"cannot read model file {path}: {exc}") from None
    name = data.get("urdf") if isinstance(data, Mapping) else None
    if not name:
        return None
    urdf = path.parent / name
    try:
        return urdf.read_text()
    except OSError as exc:
        raise ValueError(f"{path}: urdf = {name!r}: cannot read {urdf}: {exc.strerror}") from None
