"""Machine-readable JSON of an :class:`ExpressionSet`.

Expressions are sympy strings (``sympy.sympify`` reads them back, with the
listed symbols); every function carries its argument vectors, shape, entry
labels and its expressions as a nested list (matrices row by row).
"""
from __future__ import annotations

import json
from typing import Mapping

from dd2lm_sim.bondgraph.codegen_python import GENERATOR_VERSION
from dd2lm_sim.bondgraph.exprset import ExpressionSet

SCHEMA = "dd2lm.expressions/1"


def expression_set_dict(exprs: ExpressionSet, values: Mapping[str, float] | None = None) -> dict:
    """The JSON-ready dictionary of ``exprs``; ``values`` are parameter values to record."""
    functions = {}
    for fn in exprs.functions:
        m = fn.matrix
        cells = [[str(m[i, j]) for j in range(m.cols)] for i in range(m.rows)]
        if fn.kind == "scalar":
            value = cells[0][0]
        elif fn.kind == "vector":
            value = [c for row in cells for c in row]
        else:
            value = cells
        functions[fn.name] = {"args": list(fn.args), "shape": list(fn.shape), "labels": list(fn.labels),
                              "doc": fn.doc, "expr": value}
    return {
        "schema": SCHEMA,
        "generator_version": GENERATOR_VERSION,
        "name": exprs.name,
        "doc": exprs.doc,
        "vectors": {v: [s.name for s in syms] for v, syms in exprs.vectors.items()},
        "parameters": [s.name for s in exprs.parameters],
        "parameter_sources": dict(exprs.parameter_sources),
        "parameter_values": {s.name: float(values[s.name]) for s in exprs.parameters if s.name in (values or {})},
        "symbol_docs": dict(exprs.symbol_docs),
        "functions": functions,
    }


def generate_json(exprs: ExpressionSet, values: Mapping[str, float] | None = None) -> str:
    """JSON text of ``exprs`` (indented, keys in a stable order)."""
    return json.dumps(expression_set_dict(exprs, values), indent=2) + "\n"
