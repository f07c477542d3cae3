"""Generated, cached Python models of a bond-graph file: what nodes and controllers load.

``bind_generated('inverse', params)`` returns plain-float functions
(``E``, ``rhs``, ``y``, ``joint_angles``, ``joint_velocities``; see
:mod:`dd2lm_sim.bondgraph.codegen_forms`) of the model file's form with the
parameters bound. The first call for a model file derives the form and
writes its module to the cache (:mod:`dd2lm_sim.bondgraph.cache`); later
calls, in any process, only load that module: no sympy is imported.
"""
from __future__ import annotations

import types
from pathlib import Path
from typing import Mapping

from dd2lm_sim.bondgraph import cache
from dd2lm_sim.params import bind_values

#: same file as model.DEFAULT_MODEL_FILE (not imported from there: model.py needs sympy)
DEFAULT_MODEL_FILE = Path(__file__).resolve().parents[2] / "config" / "models" / "dd2lm.yaml"


def model_bytes(model: str | Path | None) -> tuple[Path, bytes]:
    """The model file's path and content; a missing file is a clear ValueError."""
    path = Path(model) if model is not None else DEFAULT_MODEL_FILE
    try:
        return path, path.read_bytes()
    except OSError as exc:
        raise ValueError(f"cannot read bond-graph model file {path}: {exc.strerror}") from None


def form_source(form: str, path: Path, cache_key: str = "") -> str:
    """Derive ``form`` of the model at ``path`` and emit its Python module (runs sympy)."""
    from dd2lm_sim.bondgraph.codegen_python import generate_module

    return generate_module(derive_expression_set(form, path), cache_key)


def derive_expression_set(form: str, path: Path | None = None, simplify: bool = True, xdot: bool = True):
    """The :class:`ExpressionSet` of ``form`` of a model file (runs sympy); see ``codegen_forms.expression_set``."""
    from dd2lm_sim.bondgraph.codegen_forms import expression_set
    from dd2lm_sim.bondgraph.forms import model_form
    from dd2lm_sim.bondgraph.model import load_model

    path = Path(path) if path is not None else DEFAULT_MODEL_FILE
    derived = model_form(form, path)
    model = load_model(path)
    return expression_set(derived, model.parameters, model.name, simplify=simplify, xdot=xdot)


def generated_module(form: str = "inverse", model: str | Path | None = None,
                     directory: Path | None = None) -> types.ModuleType:
    """The generated module of ``form`` (from the cache, or generated and stored)."""
    path, content = model_bytes(model)
    return cache.cached_module(content, form, lambda key: form_source(form, path, key),
                               directory=directory)


def parameter_values(module: types.ModuleType, params=None,
                     overrides: Mapping[str, float] | None = None) -> dict[str, float]:
    """Values of the module's PARAMETERS from a :class:`dd2lm_sim.params.Params` and overrides.

    A parameter bound to ``group.key`` reads that field of ``params``
    (default: ``load_params()``); a number in the model file is used as is;
    ``overrides`` (model parameter name -> value) apply last.
    """
    return bind_values({name: module.PARAMETER_SOURCES.get(name) for name in module.PARAMETERS},
                       params, overrides)


def bind_generated(form: str = "inverse", params=None, model: str | Path | None = None,
                   overrides: Mapping[str, float] | None = None, directory: Path | None = None):
    """The generated functions of ``form`` with the parameter values bound."""
    module = generated_module(form, model, directory)
    return module.bind(parameter_values(module, params, overrides))
