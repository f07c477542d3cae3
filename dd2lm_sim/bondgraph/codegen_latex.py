"""LaTeX for an :class:`ExpressionSet`, laid out like appendix B of the thesis.

The vectors first (B.1), then one numbered equation per entry of each
function: vector entries as ``label = …``, matrix entries as ``E(i, j) = …``
with zero entries left out (as B.28). Each entry is put over a common
denominator (``sympy.together``) when that is cheap, so it reads as
``\\frac{numerator}{denominator}``.
"""
from __future__ import annotations

import re
from typing import Mapping

import sympy as sp

from dd2lm_sim.bondgraph.exprset import ExpressionSet, Function

#: entries with more operations than this are printed as derived, not brought over a common denominator
TOGETHER_MAX_OPS = 600

_GREEK_PREFIXES = (("dth", r"\dot{\theta}"), ("th", r"\theta"), ("wa", r"\omega_{a"), ("w", r"\omega"),
                   ("tau", r"\tau"))


def latex_name(name: str, overrides=None) -> str:
    """LaTeX of a symbol name.

    ``th1`` → ``\\theta_{1}``, ``wa2`` → ``\\omega_{a2}``, ``ra_1`` → ``\\mathit{ra}_{1}``.
    """
    if overrides and name in overrides:
        return overrides[name]
    for prefix, tex in _GREEK_PREFIXES:
        match = re.fullmatch(prefix + r"(\d+)", name)
        if match:
            return f"{tex}{match.group(1)}}}" if tex.endswith("{a") else f"{tex}_{{{match.group(1)}}}"
    if name.startswith("l_") and len(name) > 2:
        return f"l_{{{latex_name(name[2:], overrides)}}}"
    head, sep, tail = name.partition("_")
    if sep and head and tail:
        return f"{_word(head, subscripted=True)}_{{{_word(tail)}}}"
    return _word(name)


def _word(text: str, subscripted: bool = False) -> str:
    """``h1`` → ``h_{1}``, ``theta`` → ``\\theta``, ``ra`` → ``\\mathit{ra}``."""
    if len(text) == 1 or text.isdigit():
        return text
    match = re.fullmatch(r"([A-Za-z])(\d+)", text)
    if match and not subscripted:
        return f"{match.group(1)}_{{{match.group(2)}}}"
    tex = sp.latex(sp.Symbol(text))
    if tex.startswith("\\") and tex[1:].isalpha():
        return tex
    return f"\\mathit{{{text}}}"


def generate_latex(exprs: ExpressionSet, standalone: bool = True, values: Mapping[str, float] | None = None) -> str:
    """LaTeX of every function of ``exprs``; ``standalone`` wraps it in a document.

    ``values`` (parameter name -> value) adds a table of the parameter values.
    """
    names = {s: latex_name(s.name, exprs.latex_names) for s in exprs.symbols}
    body = [f"\\section*{{{_escape(exprs.name)}}}"]
    if exprs.doc:
        body.append(_escape(exprs.doc))
    body += ["", "\\subsection*{Vectors}", "\\begin{equation}"]
    columns = [f"{v} = {_column([names[s] for s in syms])}" for v, syms in exprs.vectors.items()]
    columns += [f"{fn.latex or _tt(fn.name)} = {_column([latex_name(n, exprs.latex_names) for n in fn.labels])}"
                for fn in exprs.functions if fn.labels]
    body.append(";\\quad ".join(columns))
    body.append("\\end{equation}")
    if values:
        body += ["", "\\subsection*{Parameters}", "\\begin{tabular}{ll}"]
        body += [f"${names[s]}$ & {values[s.name]:.6g} \\\\" for s in exprs.parameters if s.name in values]
        body.append("\\end{tabular}")
    for fn in exprs.functions:
        body += ["", f"\\subsection*{{${fn.latex or _tt(fn.name)}$: {_escape(fn.doc or fn.name)}}}"]
        body += _equations(fn, names, exprs.latex_names)
    if not standalone:
        return "\n".join(body) + "\n"
    head = ["\\documentclass{article}", "\\usepackage{amsmath}", "\\allowdisplaybreaks",
            "\\begin{document}", ""]
    return "\n".join(head + body + ["", "\\end{document}"]) + "\n"


def _equations(fn: Function, names, overrides) -> list[str]:
    matrix = fn.matrix
    symbol = fn.latex or _tt(fn.name)
    rows = []
    for i in range(matrix.rows):
        for j in range(matrix.cols):
            entry = matrix[i, j]
            if fn.kind == "matrix":
                if entry == 0:
                    continue
                lhs = f"{symbol}({i + 1}, {j + 1})"
            elif fn.kind == "vector":
                k = i * matrix.cols + j
                lhs = latex_name(fn.labels[k], overrides) if fn.labels else f"{symbol}_{{{k + 1}}}"
            else:
                lhs = symbol
            rows.append(f"{lhs} &= {sp.latex(_readable(entry), symbol_names=names)}")
    if not rows:
        return [f"All entries of ${symbol}$ are zero."]
    return ["\\begin{align}", " \\\\\n".join(rows), "\\end{align}"]


def _readable(expr):
    if sp.count_ops(expr) > TOGETHER_MAX_OPS:
        return expr
    return sp.together(expr)


def _column(entries: list[str]) -> str:
    return "\\begin{pmatrix} " + " \\\\ ".join(entries) + " \\end{pmatrix}"


def _tt(name: str) -> str:
    if len(name) == 1:
        return name
    escaped = name.replace("_", r"\_")
    return f"\\mathrm{{{escaped}}}"


def _escape(text: str) -> str:
    return re.sub(r"([_&%#$])", r"\\\1", text).replace("^", r"\^{}")
