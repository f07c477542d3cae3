"""A named set of sympy functions over named input vectors and parameters.

This is what the code, LaTeX and JSON emitters consume: a derived form (for
example the forward form ``E(x)``, ``f(x, u)``) is described as functions,
each a sympy matrix over some of the input vectors and the parameters.
Vectors are ordered tuples of symbols (the state ``x``, the input ``u``...),
parameters are symbols whose values are given when the generated code is
bound (``l1``, ``m2``, ``ra_1``...).
"""
from __future__ import annotations

import keyword
from dataclasses import dataclass, field
from typing import Mapping

import sympy as sp


class ExpressionSetError(ValueError):
    """An expression set is inconsistent (unknown symbol, clashing names...)."""


@dataclass(frozen=True)
class Function:
    """One output of a form: ``name(*args) -> expr``.

    ``expr`` is a sympy expression (returns a float), a column or row vector
    (returns a flat tuple) or a matrix (returns a tuple of rows). ``labels``
    may name a vector's entries (e.g. the output names); ``latex`` is the
    function's symbol in LaTeX (default: its name).
    """
    name: str
    args: tuple[str, ...]
    expr: sp.Basic
    doc: str = ""
    labels: tuple[str, ...] = ()
    latex: str = ""
    #: causal-order steps ``(symbol, expression)`` evaluated first, in order; ``expr`` may use
    #: their symbols (:mod:`dd2lm_sim.bondgraph.causal`; the Python emitter only)
    steps: tuple[tuple[sp.Symbol, sp.Expr], ...] = ()

    @property
    def matrix(self) -> sp.Matrix:
        """The expression as a matrix (a scalar is 1×1)."""
        return self.expr if isinstance(self.expr, sp.MatrixBase) else sp.Matrix([[self.expr]])

    @property
    def kind(self) -> str:
        """``scalar``, ``vector`` or ``matrix``."""
        if not isinstance(self.expr, sp.MatrixBase):
            return "scalar"
        return "vector" if 1 in self.expr.shape else "matrix"

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the returned value: ``()``, ``(n,)`` or ``(n, m)``."""
        kind = self.kind
        if kind == "scalar":
            return ()
        rows, cols = self.expr.shape
        return (rows * cols,) if kind == "vector" else (rows, cols)


@dataclass(frozen=True)
class ExpressionSet:
    """Functions over input ``vectors`` (name -> ordered symbols) and ``parameters``.

    ``symbol_docs`` may give a meaning and unit per symbol name (used in the
    generated docstrings and the JSON); ``latex_names`` may override a
    symbol's LaTeX rendering (e.g. ``{'th1': r'\\theta_1'}``);
    ``parameter_sources`` records where each parameter's value comes from
    (``'arm.l1'`` names a field of :class:`dd2lm_sim.params.Params`, a number
    is a fixed value), so generated code can be bound without the model file.
    """
    name: str
    vectors: Mapping[str, tuple[sp.Symbol, ...]]
    parameters: tuple[sp.Symbol, ...]
    functions: tuple[Function, ...]
    doc: str = ""
    symbol_docs: Mapping[str, str] = field(default_factory=dict)
    latex_names: Mapping[str, str] = field(default_factory=dict)
    parameter_sources: Mapping[str, str | float] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "vectors", {k: tuple(v) for k, v in self.vectors.items()})
        object.__setattr__(self, "parameters", tuple(self.parameters))
        object.__setattr__(self, "functions", tuple(self.functions))
        self._validate()

    def _validate(self) -> None:
        owner: dict[str, str] = {}
        for vec, symbols in self.vectors.items():
            _check_identifier(vec, "vector")
            for s in symbols:
                _claim(owner, s, f"vector {vec!r}")
        for s in self.parameters:
            _claim(owner, s, "the parameters")
        seen = set()
        for fn in self.functions:
            _check_identifier(fn.name, "function")
            if fn.name in seen:
                raise ExpressionSetError(f"function {fn.name!r} is defined twice")
            seen.add(fn.name)
            if fn.labels and (fn.kind != "vector" or len(fn.labels) != fn.shape[0]):
                raise ExpressionSetError(f"function {fn.name!r}: {len(fn.labels)} labels for shape {fn.shape}")
            allowed = set(self.parameters)
            for arg in fn.args:
                if arg not in self.vectors:
                    raise ExpressionSetError(
                        f"function {fn.name!r} takes unknown vector {arg!r}; vectors are {sorted(self.vectors)}")
                allowed.update(self.vectors[arg])
            for sym, expr in fn.steps:
                stray = expr.free_symbols - allowed
                if stray:
                    raise ExpressionSetError(
                        f"function {fn.name!r}: step {sym} uses {', '.join(sorted(map(str, stray)))}, "
                        "which is neither an input, a parameter nor an earlier step")
                allowed.add(sym)
            stray = fn.matrix.free_symbols - allowed
            if stray:
                names = ", ".join(sorted(str(s) for s in stray))
                raise ExpressionSetError(
                    f"function {fn.name!r}({', '.join(fn.args)}) uses {names}, which is neither in its "
                    f"input vectors nor a parameter")

        unknown = set(self.parameter_sources) - {s.name for s in self.parameters}
        if unknown:
            raise ExpressionSetError(f"parameter_sources names unknown parameter(s) {', '.join(sorted(unknown))}")

    @property
    def symbols(self) -> tuple[sp.Symbol, ...]:
        """Every vector symbol, then every parameter."""
        return tuple(s for v in self.vectors.values() for s in v) + self.parameters


def _check_identifier(name: str, what: str) -> None:
    if not name.isidentifier() or keyword.iskeyword(name) or name.startswith("_"):
        raise ExpressionSetError(f"{what} name {name!r} is not a public Python identifier")


def _claim(owner: dict, symbol, where: str) -> None:
    if not isinstance(symbol, sp.Symbol):
        raise ExpressionSetError(f"{symbol!r} in {where} is not a sympy Symbol")
    if symbol.name in owner:
        raise ExpressionSetError(f"symbol {symbol} appears in {owner[symbol.name]} and in {where}")
    owner[symbol.name] = where
