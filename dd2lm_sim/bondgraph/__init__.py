"""Bond-graph engine: model files → causality → equations → forms.

Names are imported on first use (PEP 562), so loading cached generated code
(:func:`dd2lm_sim.bondgraph.numeric.load_form`) does not import sympy.
"""
import importlib

_EXPORTS = {
    "Causality": "causality", "assign_causality": "causality",
    "Dae": "equations", "derive": "equations",
    "DEFAULT_MODEL_FILE": "model", "BondGraph": "model", "ModelError": "model",
    "bind_parameters": "model", "load_model": "model", "model_from_dict": "model",
    "Form": "forms", "dd2lm_forms": "forms", "model_form": "forms",
    "linearise": "linearise", "load_form": "numeric", "JointMap": "numeric",
    "BondGraphArm": "backend", "planar_arm": "nlink",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    globals()[name] = value
    return value
