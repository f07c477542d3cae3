"""Fuzzed parameter files and bond-graph model files, with hypothesis.

Each example takes a shipped file, breaks one field (deletes it, gives it a
value of another type, NaN, inf, a huge or negative number, an unknown key)
and loads it. A broken file either still holds a valid value (then it loads)
or fails with the loader's own error (a ValueError subclass, which the
command and the nodes print as one line) whose message names the field —
never another exception (a traceback), never silently accepted.
"""
import copy
import math
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[2]
ARM = yaml.safe_load((ROOT / "config" / "dd2lm.yaml").read_text())
MODEL = yaml.safe_load((ROOT / "config" / "models" / "dd2lm.yaml").read_text())
FUZZ = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

junk = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12), st.text(max_size=8),
    st.sampled_from([float("nan"), float("inf"), -float("inf"), -1.0, 0.0, 1e300, -1e300]),
    st.lists(st.integers(-3, 3), max_size=3), st.dictionaries(st.text(max_size=3), st.integers(),
                                                             max_size=2),
)


def _leaves(tree, path=()):
    """Every (path, value) of a nested mapping, and of lists inside it."""
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield path + (k,), v
            yield from _leaves(v, path + (k,))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield path + (i,), v
            yield from _leaves(v, path + (i,))


def _mutate(tree, path, how, value):
    out = copy.deepcopy(tree)
    parent = out
    for key in path[:-1]:
        parent = parent[key]
    if how == "delete":
        del parent[path[-1]]
    elif how == "replace":
        parent[path[-1]] = value
    else:  # add an unknown key next to the field
        if isinstance(parent, dict):
            parent["zz_unknown_key"] = value
        else:
            parent.append(value)
    return out


def _name_in(message: str, path) -> bool:
    """Does the error name the field, the entry holding it, or the key added next to it?"""
    names = [str(p) for p in path if not isinstance(p, int)] + ["zz_unknown_key"]
    return any(n and n in message for n in names)


# --- the arm's parameter file (dd2lm_sim.params) ---------------------------------------------
# /** -> ros__parameters -> group... (the file's node blocks, e.g. scheduling, are the nodes')
ARM_PATHS = [p for p, _ in _leaves(ARM) if len(p) >= 3 and p[0] == "/**"]


@FUZZ
@given(st.sampled_from(ARM_PATHS), st.sampled_from(["delete", "replace", "add"]), junk)
def test_broken_arm_parameter_file_names_the_field(tmp_path_factory, path, how, value):
    from dd2lm_sim.params import ParamError, load_params

    f = tmp_path_factory.mktemp("arm") / "arm.yaml"
    f.write_text(yaml.safe_dump(_mutate(ARM, path, how, value)))
    try:
        p = load_params(f)
    except ParamError as exc:
        assert _name_in(str(exc), path[2:]) and "\n" not in str(exc).strip(), str(exc)
        return
    # accepted: then the value must have been a valid one for that field
    group, key = path[2], path[3] if len(path) > 3 else None
    if how == "replace" and key is not None:
        got = getattr(getattr(p, group), key)
        assert got == value or (isinstance(got, float) and isinstance(value, (int, float))
                                and not isinstance(value, bool) and math.isclose(got, value))
    assert how != "delete" or len(path) > 4  # deleting a required key is never accepted


@FUZZ
@given(st.one_of(st.text(max_size=30), st.binary(max_size=30).map(lambda b: b.decode("latin-1"))))
def test_arm_parameter_file_of_garbage_text_is_refused_by_name(tmp_path_factory, text):
    from dd2lm_sim.params import ParamError, load_params

    f = tmp_path_factory.mktemp("arm") / "arm.yaml"
    f.write_text(text)
    with pytest.raises(ParamError) as err:
        load_params(f)
    assert str(f) in str(err.value) or "group" in str(err.value)


# --- node parameter files (dd2lm.ros.parameters) -----------------------------------
@FUZZ
@given(st.sampled_from(["hw", "controller", "observer", "trajectory", "recorder"]), junk)
def test_node_parameter_values_are_validated_by_name(node, value):
    from dd2lm_sim.schema import ParamError
    spec = _specs()[node]
    for s in spec:
        try:
            out = s.validate(value, f"/dd2lm/{node}")
        except ParamError as exc:
            assert f"'{s.name}'" in str(exc) and "must be" in str(exc)
            continue
        # accepted: of the declared type and inside the declared range
        if s.kind == "double":
            # a value shared by the joints (amplifier.*) may be one per joint
            values = out if s.joints == "shared" and isinstance(out, tuple) else (out,)
            assert values
            for x in values:
                assert isinstance(x, float) and math.isfinite(x)
                assert (s.lo is None or x > s.lo or (x == s.lo and not s.lo_open)) \
                    and (s.hi is None or x <= s.hi)
        elif s.kind == "string" and s.choices:
            assert out in s.choices


_SPECS = {}


def _specs():
    if not _SPECS:
        from dd2lm.nodes import (
            controller_node,
            hw_node,
            observer_node,
            recorder_node,
            trajectory_node,
        )
        from dd2lm_sim.schema import specs
        _SPECS.update(hw=specs(hw_node.HwParameters), controller=specs(controller_node.ControllerParameters),
                      observer=specs(observer_node.ObserverParameters),
                      trajectory=specs(trajectory_node.TrajectoryParameters),
                      recorder=specs(recorder_node.RecorderParameters))
    return _SPECS


@FUZZ
@given(st.one_of(junk, st.dictionaries(st.text(max_size=6), junk, max_size=3),
                 st.dictionaries(st.sampled_from(["/dd2lm/dd2lm_hw", "/**"]),
                                 st.one_of(junk, st.fixed_dictionaries(
                                     {"ros__parameters": st.one_of(junk, st.dictionaries(
                                         st.text(max_size=8), junk, max_size=3))})),
                                 max_size=2)))
def test_node_parameter_file_structure_errors_name_the_file(tmp_path_factory, doc):
    from dd2lm.ros.parameters import ParameterFileError, unknown_in_files

    f = tmp_path_factory.mktemp("node") / "node.yaml"
    f.write_text(yaml.safe_dump(doc))
    known = {s.name for s in _specs()["hw"]}
    try:
        unknown = unknown_in_files([f], "/dd2lm/dd2lm_hw", known)
    except ParameterFileError as exc:
        assert str(f) in str(exc)
        return
    for path, key in unknown:
        assert path == f and key not in known


# --- bond-graph model files (dd2lm_sim.bondgraph) -------------------------------------------
MODEL_PATHS = [p for p, _ in _leaves(MODEL) if p[0] in ("parameters", "elements", "bonds",
                                                         "outputs", "joints")]


@FUZZ
@given(st.sampled_from(MODEL_PATHS), st.sampled_from(["delete", "replace", "add"]),
       st.one_of(junk, st.sampled_from(["Q", "1", "0", "sin(", "nowhere", "h1", "th1*"])))
def test_broken_model_file_names_the_element_or_bond(path, how, value):
    from dd2lm_sim.bondgraph.model import ModelError, model_from_dict

    broken = _mutate(MODEL, path, how, value)
    try:
        model_from_dict(broken, "fuzz.yaml")
    except ModelError as exc:
        message = str(exc)
        assert "fuzz.yaml" in message and "\n" not in message.strip(), message
        named = _name_in(message, path) or any(
            str(v) in message for v in _entry(MODEL, path) if isinstance(v, str)) \
            or (path[0] == "bonds" and f"bond {_bond_index(path, how)}" in message) \
            or (path[0] == "parameters" and "undefined parameter" in message)
        assert named, (path, how, value, message)


def _bond_index(path, how) -> int:
    """Which bond a mutation of ``path`` hits: that bond, or (added next to a bond of the
    list) a new one after the last."""
    return len(MODEL["bonds"]) if how == "add" and len(path) == 2 else path[1]


def _entry(tree, path):
    """Strings of the entry the path points into (e.g. a bond's two ends)."""
    node = tree
    for key in path[:2]:
        node = node[key]
    return node if isinstance(node, list) else list(node.values()) if isinstance(node, dict) else [node]
