"""Emit an importable Python module of plain scalar arithmetic for an :class:`ExpressionSet`.

The generated module needs only :mod:`math`. Its ``bind(params)`` takes the
parameter values (a mapping by name, or a sequence in ``PARAMETERS`` order),
evaluates once every sub-expression that depends on parameters only, and
returns a named tuple of closures, one per function. A closure unpacks its
input vectors into local floats and evaluates the expressions with common
sub-expressions eliminated (:func:`sympy.cse`); it returns a float, a flat
tuple (vectors) or a tuple of rows (matrices). Tuples or lists of floats are
the fast inputs (unpacked as they are); numpy arrays are accepted and
converted with ``tolist()``, anything else with ``tuple()``.

With ``arrays=True`` the same expressions are emitted over numpy arrays (the
Monte-Carlo path: one call evaluates N arms): the module imports its
functions from numpy, ``bind`` takes each parameter as a number or an array
of N values, and a closure unpacks each input vector into its elements as
they are (arrays of N values, or an (n, N) array by rows), with no
conversion; a result element that is a constant stays a float (numpy
broadcasts it).
"""
from __future__ import annotations

import builtins
import keyword
import re
from typing import Mapping

import sympy as sp
from sympy.printing.precedence import PRECEDENCE, precedence
from sympy.printing.pycode import PythonCodePrinter

from dd2lm_sim.bondgraph.exprset import ExpressionSet

#: Bumped whenever the generated text changes for the same input (part of the cache key).
GENERATOR_VERSION = 2

#: names the generated module defines or imports (a symbol never takes one of them)
_MODULE_NAMES = {"bind", "Bound", "PARAMETERS", "VECTORS", "FUNCTIONS", "SHAPES", "FORM", "LABELS",
                 "PARAMETER_SOURCES", "DEFAULT_PARAMETERS", "GENERATOR_VERSION", "CACHE_KEY",
                 "namedtuple", "isfinite", "math", "_values", "asarray", "ARRAYS"}

#: math function -> its numpy counterpart, for the array modules
_NUMPY_NAMES = {"cos": "cos", "sin": "sin", "tan": "tan", "sqrt": "sqrt", "exp": "exp", "log": "log",
                "atan2": "arctan2", "atan": "arctan", "asin": "arcsin", "acos": "arccos",
                "tanh": "tanh", "sinh": "sinh", "cosh": "cosh", "copysign": "copysign",
                "isfinite": "isfinite", "floor": "floor", "ceil": "ceil"}


def generate_module(exprs: ExpressionSet, cache_key: str = "", defaults: Mapping[str, float] | None = None,
                    arrays: bool = False) -> str:
    """Return the source of a Python module that evaluates ``exprs``.

    ``cache_key`` is recorded as ``CACHE_KEY`` so a cache can tell a stale
    file from a current one. ``defaults`` (parameter name -> value) become
    ``DEFAULT_PARAMETERS``, used by ``bind()`` without arguments.
    ``arrays``: the numpy variant (module docstring); ``ARRAYS`` records which.
    """
    names = _python_names(exprs)
    constants, hot = _hoist_parameter_terms(exprs)
    printer = _ScalarPrinter(names)

    const_lines = []
    if constants:
        subs, reduced = sp.cse([e for _, e in constants], symbols=_NameRegistry("_c", names), order="none")
        const_lines += [f"{names[s]} = {printer.doprint(e)}" for s, e in subs]
        const_lines += [f"{k.name} = {printer.doprint(e)}" for (k, _), e in zip(constants, reduced)]

    function_blocks = [_function_block(exprs, fn, expr, names, printer, arrays)
                       for fn, expr in zip(exprs.functions, hot)]

    imports = sorted(printer.module_imports.get("math", set()) | {"isfinite"})
    if arrays:
        unknown = [n for n in imports if n not in _NUMPY_NAMES]
        if unknown:
            raise ValueError(f"{exprs.name}: no numpy counterpart known for {', '.join(unknown)}")
        imported = ", ".join(["asarray"] + [n if _NUMPY_NAMES[n] == n else f"{_NUMPY_NAMES[n]} as {n}"
                                            for n in imports])
        import_line = f"from numpy import {imported}"
    else:
        import_line = f"from math import {', '.join(imports)}"
    params = tuple(s.name for s in exprs.parameters)
    vectors = {v: tuple(s.name for s in syms) for v, syms in exprs.vectors.items()}
    fn_names = tuple(fn.name for fn in exprs.functions)
    out = [
        f'"""{_docstring(exprs)}"""',
        "from collections import namedtuple",
        import_line,
        "",
        f"GENERATOR_VERSION = {GENERATOR_VERSION}",
        f"ARRAYS = {bool(arrays)!r}",
        f"CACHE_KEY = {cache_key!r}",
        f"FORM = {exprs.name!r}",
        f"PARAMETERS = {params!r}",
        f"VECTORS = {vectors!r}",
        f"FUNCTIONS = {dict((fn.name, fn.args) for fn in exprs.functions)!r}",
        f"SHAPES = {dict((fn.name, fn.shape) for fn in exprs.functions)!r}",
        f"LABELS = {dict((fn.name, fn.labels) for fn in exprs.functions if fn.labels)!r}",
        f"PARAMETER_SOURCES = {dict(exprs.parameter_sources)!r}",
        f"DEFAULT_PARAMETERS = {_defaults(exprs, defaults)!r}",
        "",
        f"Bound = namedtuple('Bound', {fn_names!r})",
        "",
        "",
        "def bind(params=None):",
        '    """Bind parameter values (mapping by name, or sequence in PARAMETERS order;',
        '    default DEFAULT_PARAMETERS) -> Bound."""',
    ]
    if params:
        out.append(f"    {_unpack_target([names[s] for s in exprs.parameters])} = _values(params)")
    else:
        out.append("    _values(params)")
    out += _indent(const_lines, 1)
    for block in function_blocks:
        out += _indent(block, 1)
    out.append(f"    return Bound({', '.join(fn_names)})")
    out += ["", "", *(_ARRAY_VALUES_SOURCE if arrays else _VALUES_SOURCE).splitlines()]
    return "\n".join(out) + "\n"


# The generated modules' ``_values(params)``: the same checks of the parameters given, then
# each value as a float (scalar code) or as a float or an array of them (array code).
_VALUES_GIVEN = '''
    if params is None:
        params = DEFAULT_PARAMETERS
    if hasattr(params, "keys"):
        missing = [n for n in PARAMETERS if n not in params]
        if missing:
            raise ValueError(f"{FORM}: missing parameter(s) {', '.join(missing)}; needs {', '.join(PARAMETERS)}")
        values = [params[n] for n in PARAMETERS]
    else:
        values = list(params)
        if len(values) != len(PARAMETERS):
            raise ValueError(f"{FORM}: {len(values)} parameter values given, needs {len(PARAMETERS)}: "
                             f"{', '.join(PARAMETERS)}")
    out = []
    for name, value in zip(PARAMETERS, values):
        try:'''

_VALUES_SOURCE = '''def _values(params):
    """Parameter values as floats in PARAMETERS order; errors name the parameter."""''' + _VALUES_GIVEN + '''
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{FORM}: parameter {name} = {value!r} is not a number") from None
        if not isfinite(value):
            raise ValueError(f"{FORM}: parameter {name} = {value} is not finite")
        out.append(value)
    return out'''


_ARRAY_VALUES_SOURCE = '''def _values(params):
    """Parameter values in PARAMETERS order, each a float or a float array (one value per arm);
    errors name the parameter."""''' + _VALUES_GIVEN + '''
            value = asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{FORM}: parameter {name} = {value!r} is not a number or an array of numbers") from None
        if not isfinite(value).all():
            raise ValueError(f"{FORM}: parameter {name} = {value} is not finite")
        out.append(float(value) if value.ndim == 0 else value)
    return out'''


def _defaults(exprs: ExpressionSet, defaults) -> dict:
    if not defaults:
        return {}
    names = [s.name for s in exprs.parameters]
    missing = [n for n in names if n not in defaults]
    if missing:
        raise ValueError(f"{exprs.name}: no default value for parameter(s) {', '.join(missing)}")
    return {n: float(defaults[n]) for n in names}


def _docstring(exprs: ExpressionSet) -> str:
    lines = [f"{exprs.name}: generated by dd2lm_sim.bondgraph.codegen_python "
             f"(generator {GENERATOR_VERSION}); do not edit."]
    if exprs.doc:
        lines += ["", exprs.doc.strip()]
    lines += ["", "Input vectors:"]
    for vec, syms in exprs.vectors.items():
        lines.append(f"    {vec} = ({', '.join(s.name for s in syms)})")
    lines += ["", "Functions (after bind(params)):"]
    for fn in exprs.functions:
        shape = "float" if not fn.shape else "x".join(map(str, fn.shape))
        lines.append(f"    {fn.name}({', '.join(fn.args)}) -> {shape}" + (f": {fn.doc}" if fn.doc else ""))
        if fn.labels:
            lines.append(f"        ({', '.join(fn.labels)})")
    documented = [s.name for s in exprs.symbols if s.name in exprs.symbol_docs]
    if documented:
        lines += ["", "Symbols:"]
        lines += [f"    {n}: {exprs.symbol_docs[n]}" for n in documented]
    return "\n".join(lines).replace('"""', "'''").replace("\\", "\\\\")


def operation_counts(exprs: ExpressionSet) -> dict[str, int]:
    """Arithmetic operations (sympy's count_ops) each generated function evaluates per call,
    after common sub-expressions and parameter-only terms are taken out."""
    names = _python_names(exprs)
    _, hot = _hoist_parameter_terms(exprs)
    counts = {}
    for fn, h in zip(exprs.functions, hot):
        subs, reduced = _reduced(h, dict(names))
        counts[fn.name] = sum(sp.count_ops(e) for _, e in subs) + sp.count_ops(reduced)
    return counts


def _reduced(hot, names):
    """(assignments in evaluation order, returned matrix) of one function, CSE applied."""
    steps, matrix = hot
    if not steps:
        subs, (reduced,) = sp.cse([matrix], symbols=_NameRegistry("_t", names), order="none")
        return subs, reduced
    subs, reduced = sp.cse([e for _, e in steps] + [matrix], symbols=_NameRegistry("_t", names),
                           order="none")
    return _in_order(subs + [(s, e) for (s, _), e in zip(steps, reduced)]), reduced[-1]


def _function_block(exprs, fn, hot, names, printer, arrays: bool = False) -> list[str]:
    subs, reduced = _reduced(hot, names)
    used = set().union(*(e.free_symbols for _, e in subs), reduced.free_symbols)
    lines = [f"def {fn.name}({', '.join(fn.args)}):"]
    if fn.doc:
        lines.append(f"    {fn.doc.strip()!r}")
    for vec in fn.args:
        syms = exprs.vectors[vec]
        if not any(s in used for s in syms):
            continue
        target = _unpack_target([names[s] if s in used else "_" for s in syms])
        if arrays:
            lines.append(f"    {target} = {vec}")
            continue
        lines += [f"    if type({vec}) is not tuple and type({vec}) is not list:",
                  "        try:",
                  f"            {vec} = {vec}.tolist()",
                  "        except AttributeError:",
                  f"            {vec} = tuple({vec})",
                  f"    {target} = {vec}"]
    lines += [f"    {names.get(s, s.name)} = {printer.doprint(e)}" for s, e in subs]
    lines.append(f"    return {_literal(fn, reduced, printer)}")
    return lines


def _in_order(assignments: list) -> list:
    """Assignments ordered so each comes after those it uses (original order kept otherwise)."""
    by_symbol = {s: e for s, e in assignments}
    done, out = set(), []
    for root, _ in assignments:
        stack = [(root, False)]
        while stack:
            sym, expanded = stack.pop()
            if sym in done:
                continue
            if expanded:
                done.add(sym)
                out.append((sym, by_symbol[sym]))
                continue
            stack.append((sym, True))
            stack += [(d, False) for d in by_symbol[sym].free_symbols if d in by_symbol and d not in done]
    return out


def _literal(fn, matrix, printer) -> str:
    cells = [[printer.doprint(matrix[i, j]) for j in range(matrix.cols)] for i in range(matrix.rows)]
    if fn.kind == "scalar":
        return cells[0][0]
    if fn.kind == "vector":
        flat = [c for row in cells for c in row]
        return "(" + ", ".join(flat) + ("," if len(flat) == 1 else "") + ")"
    return "(" + ", ".join("(" + ", ".join(row) + ",)" for row in cells) + ",)"


def _unpack_target(names: list[str]) -> str:
    return ", ".join(names) + ("," if len(names) == 1 else "")


def _indent(lines, level):
    pad = "    " * level
    return [pad + line if line else line for line in lines]


# --- symbol names ---------------------------------------------------------------------------

_MATH_NAMES = set(dir(__import__("math")))


def _python_names(exprs: ExpressionSet) -> dict:
    """Map every symbol to a distinct, safe local name (no keyword, builtin or math clash)."""
    reserved = (_MODULE_NAMES | _MATH_NAMES | set(dir(builtins)) | set(exprs.vectors)
                | {fn.name for fn in exprs.functions})
    names, taken = {}, set()
    for s in exprs.symbols:
        base = re.sub(r"\W", "_", s.name).lstrip("_") or "s"
        if base[0].isdigit():
            base = "s" + base
        candidate = base
        while candidate in reserved or candidate in taken or keyword.iskeyword(candidate):
            candidate += "_"
        names[s] = candidate
        taken.add(candidate)
    return names


class _NameRegistry:
    """Numbered helper symbols (``_t0``, ``_k0``) whose printed name is their own name."""

    def __init__(self, prefix, names=None):
        self.prefix, self.names, self.count = prefix, {} if names is None else names, 0

    def __iter__(self):
        return self

    def __next__(self):
        s = sp.Symbol(f"{self.prefix}{self.count}")
        self.count += 1
        self.names[s] = s.name
        return s


# --- hoisting parameter-only terms ----------------------------------------------------------

def _hoist_parameter_terms(exprs: ExpressionSet):
    """Replace maximal parameter-only sub-terms by constants ``_k<i>``.

    Returns ``(constants, hot)``: the list of ``(symbol, expression over
    parameters)`` evaluated once in ``bind``, and each function's steps and
    matrix over inputs, earlier steps and those constants. Factors and summands of a product or sum are
    grouped, so ``3*l1*l2*cos(q)`` becomes ``_k0*cos(q)`` with ``_k0 = 3*l1*l2``, and
    ``l1*a + l2*a`` becomes ``_k1*a`` with ``_k1 = l1 + l2``.
    """
    params = set(exprs.parameters)
    inputs = [s for v in exprs.vectors.values() for s in v]
    over_steps = False                   # a causal function: its steps' symbols vary too

    def split(term):
        """(parameter-only factor, the rest) of a term."""
        if not over_steps:
            return term.as_independent(*inputs, as_Add=False)
        varying = sorted(term.free_symbols - params, key=str)
        return term.as_independent(*varying, as_Add=False) if varying else (term, sp.S.One)
    table: dict = {}
    registry = _NameRegistry("_k")

    def constant(e):
        if e.is_Atom or (e.is_Mul and len(e.args) == 2 and e.args[0] == -1 and e.args[1].is_Atom):
            return e
        if e not in table:
            table[e] = next(registry)
        return table[e]

    def param_only(e):
        free = e.free_symbols
        return not free or free <= params

    def visit(e):
        if e.is_Atom:
            return e
        if param_only(e):
            return e if e.is_Number else constant(e)
        if isinstance(e, sp.Add):
            groups: dict = {}
            for term in e.args:
                coeff, rest = split(term)
                groups.setdefault(rest, []).append(coeff)
            return sp.Add(*(constant(sp.Add(*cs)) * visit(rest) for rest, cs in groups.items()))
        if isinstance(e, sp.Mul):
            coeff, rest = split(e)
            return constant(coeff) * sp.Mul(*(visit(a) for a in sp.Mul.make_args(rest)))
        return e.func(*[visit(a) for a in e.args])

    hot = []
    for fn in exprs.functions:
        over_steps = bool(fn.steps)
        hot.append((tuple((s, visit(e)) for s, e in fn.steps), fn.matrix.applyfunc(visit)))
    constants = [(k, e) for e, k in table.items()]
    return constants, hot


# --- printing -------------------------------------------------------------------------------

class _ScalarPrinter(PythonCodePrinter):
    """Python printer for float arithmetic: float literals, small powers as products."""

    def __init__(self, names):
        super().__init__({"fully_qualified_modules": False, "standard": "python3"})
        self._names = names

    def _print_Symbol(self, expr):
        return self._names.get(expr) or self._names.setdefault(expr, expr.name)

    def _print_Integer(self, expr):
        return repr(float(expr))

    def _print_Rational(self, expr):
        return repr(float(expr))

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_NumberSymbol(self, expr):
        return repr(float(expr))

    _print_Pi = _print_E = _print_Exp1 = _print_GoldenRatio = _print_EulerGamma = _print_NumberSymbol

    # every variable is real: sympy's re/im/conjugate of real arguments (they appear when
    # it rewrites e.g. Abs(exp(a)) for symbols without assumptions) reduce to the argument or 0
    def _print_re(self, expr):
        return self._print(expr.args[0])

    def _print_im(self, expr):
        return "0.0"

    def _print_conjugate(self, expr):
        return self._print(expr.args[0])

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.base, expr.exp
        if exp.is_Integer and 2 <= abs(int(exp)) <= 4:
            b = self.parenthesize(base, PRECEDENCE["Mul"], strict=True)
            product = "*".join([b] * abs(int(exp)))
            return f"({product})" if exp > 0 else f"(1.0/({product}))"
        if exp == -1:
            return f"(1.0/{self.parenthesize(base, PRECEDENCE['Mul'], strict=True)})"
        if exp == sp.Rational(1, 2):
            self.module_imports["math"].add("sqrt")
            return f"sqrt({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            self.module_imports["math"].add("sqrt")
            return f"(1.0/sqrt({self._print(base)}))"
        return (f"{self.parenthesize(base, precedence(expr), strict=True)}"
                f"**{self.parenthesize(exp, precedence(expr), strict=True)}")
