"""A parameter overlay of what ``dd2lm identify`` found: the identified keys only.

The overlay is a ROS parameter file in config/dd2lm.yaml's format (``/**:
ros__parameters: friction: {...}``) holding only the keys a fit identified,
each with its provenance (joint, method, bag) as a comment on its line; it
is loaded after the base file (``--params BASE OVERLAY``, a node's second
``--params-file``, ``dd2lm stack --params-overlay``). Keys per method:
``svf``/``svd`` give the stiction law's ``friction.B_j``, ``f1_j``, ``f2_j``
of joint j; ``linear`` the linear law's ``friction.bj``. The inertia I is
reported in a comment only: the arm's inertias come from masses and lengths,
no single key holds it. A viscous slope the fit gives below 0 (non-physical:
the data do not resolve it) is written as 0 with the estimate in its comment.
Writing into an existing overlay keeps its other keys and their comments,
so the two joints' runs build one file.
"""
from __future__ import annotations

import re
from pathlib import Path

import yaml

from dd2lm_control.identification.result import IdentificationResult

HEADER = ("# dd2lm parameter overlay: identified values only, load after config/dd2lm.yaml\n"
          "# (dd2lm ... --params config/dd2lm.yaml THIS; dd2lm stack --params-overlay THIS).\n"
          "# Written by `dd2lm identify --write-params`; each key's comment says where it came from.\n")
_INERTIA = re.compile(r"^# joint (\d): I = .*$")
_LINE = re.compile(r"^\s+(\w+):\s*([^#\s]+)\s*(?:#\s*(.*))?$")


def identified_values(result: IdentificationResult) -> dict[str, tuple[float, str]]:
    """``{"friction.<key>": (value, note)}`` of one fit (see the module's text)."""
    j = result.joint
    if result.method == "linear":
        return {f"friction.b{j}": (max(result.B, 0.0), _note_b(result.B))}
    return {f"friction.B_{j}": (max(result.B, 0.0), _note_b(result.B)),
            f"friction.f1_{j}": (result.f1, ""), f"friction.f2_{j}": (result.f2, "")}


def _note_b(b: float) -> str:
    return "" if b >= 0 else f"estimate {b:.3g} < 0 is non-physical (not resolved): written as 0"


def read_overlay(path: str | Path) -> dict[str, tuple[float, str]]:
    """The ``friction`` keys of an overlay this module wrote, with their comments."""
    text = Path(path).read_text()
    doc = yaml.safe_load(text) or {}
    values = ((doc.get("/**") or {}).get("ros__parameters") or {}).get("friction") or {}
    comments = {m.group(1): m.group(3) or "" for m in map(_LINE.match, text.splitlines()) if m}
    return {f"friction.{k}": (float(v), comments.get(k, "")) for k, v in values.items()}


def write_overlay(path: str | Path, result: IdentificationResult, bag: str, method_name: str) -> dict:
    """Write (or update) the overlay at ``path`` with ``result``'s keys; returns the keys written."""
    path = Path(path)
    entries = read_overlay(path) if path.exists() else {}
    inertias = {int(m.group(1)): m.group(0) for m in
                map(_INERTIA.match, path.read_text().splitlines() if path.exists() else ()) if m}
    source = f"joint {result.joint}, {result.method} ({method_name}), bag {bag}"
    new = {}
    for key, (value, note) in identified_values(result).items():
        new[key] = (float(value), source + (f"; {note}" if note else ""))
    entries.update(new)
    inertias[result.joint] = (f"# joint {result.joint}: I = {result.I:.6g} kg*m^2 identified ({result.method}, "
                              f"bag {bag}); not a parameter key (inertias come from masses and lengths)")
    lines = [HEADER.rstrip("\n"), *(inertias[j] for j in sorted(inertias)),
             "/**:", "  ros__parameters:", "    friction:"]
    for key in sorted(entries):
        value, comment = entries[key]
        lines.append(f"      {key.split('.', 1)[1]}: {value!r}" + (f"  # {comment}" if comment else ""))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return {k: v for k, (v, _) in new.items()}
