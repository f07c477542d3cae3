"""Draw a bond graph with Graphviz: elements, power half-arrows and causal strokes.

Each bond is an edge from its tail to its head ending in a half arrow (the
power direction); an active bond (a signal, no power) ends in a full arrow
instead. The causal stroke is drawn, as a bar across the bond, at the end
whose element receives the effort (SCAP's choice, see
:mod:`dd2lm_sim.bondgraph.causality`); active bonds carry no stroke. States (storage in integral causality)
are filled blue, storage forced into derivative causality orange; modulated
elements show their modulus. If causality cannot be assigned the graph is
drawn without strokes and the error is its caption.
"""
from __future__ import annotations

import html
import warnings
from pathlib import Path

#: output file suffixes and the Graphviz format each is rendered in
FORMATS = {".svg": "svg", ".png": "png", ".pdf": "pdf", ".dot": None, ".gv": None}

_STATE_FILL, _DERIVATIVE_FILL = "#cfe3ff", "#ffd9b3"


class DrawError(ValueError):
    """The drawing cannot be made (unknown format, Graphviz missing)."""


def bond_graph_dot(model, causality=None, problem: str = ""):
    """A :class:`graphviz.Digraph` of ``model`` with the strokes of ``causality`` (may be None)."""
    import graphviz

    graph = graphviz.Digraph(model.name, graph_attr={"rankdir": "LR", "fontname": "Helvetica",
                                                     "label": _caption(model, causality, problem),
                                                     "labelloc": "b", "fontsize": "11"},
                             node_attr={"shape": "plaintext", "fontname": "Helvetica", "fontsize": "12",
                                        "margin": "0.02"},
                             edge_attr={"arrowsize": "0.9"})
    integral = set(causality.integral) if causality else set()
    derivative = set(causality.derivative) if causality else set()
    for name, element in model.elements.items():
        attrs = {"label": _label(name, element), "tooltip": _tooltip(name, element)}
        fill = _STATE_FILL if name in integral else _DERIVATIVE_FILL if name in derivative else None
        if fill:
            attrs.update(style="filled,rounded", shape="box", fillcolor=fill, color=fill)
        graph.node(name, **attrs)
    for bond in model.bonds:
        head_end, tail_end = ("normal" if bond.active else "lvee"), "none"
        if causality is not None and not bond.active:
            if bond.other(causality.effort_from[bond.index]) == bond.head:
                head_end = "teelvee"
            else:
                tail_end = "tee"
        graph.edge(bond.tail, bond.head, dir="both", arrowhead=head_end, arrowtail=tail_end,
                   label=str(bond.index), fontsize="8", fontcolor="#777777",
                   style="dashed" if bond.active else "solid",
                   tooltip=f"bond {bond.index}: {bond.tail} -> {bond.head}")
    return graph


def draw_model(model, out: str | Path) -> Path:
    """Render ``model`` to ``out`` (.svg, .png, .pdf, or .dot/.gv for the Graphviz source)."""
    from dd2lm_sim.bondgraph.causality import assign_causality
    from dd2lm_sim.bondgraph.model import ModelError

    out = Path(out)
    if out.suffix.lower() not in FORMATS:
        raise DrawError(f"--out {out}: unknown format {out.suffix or '(none)'}; use one of "
                        f"{', '.join(FORMATS)}")
    try:
        causality, problem = assign_causality(model), ""
    except ModelError as exc:
        causality, problem = None, f"causality not assigned: {exc}"
        warnings.warn(f"drawing {model.name} without causal strokes: {exc}", stacklevel=2)
    graph = bond_graph_dot(model, causality, problem)
    fmt = FORMATS[out.suffix.lower()]
    if fmt is None:
        data = graph.source.encode()
    else:
        import graphviz
        try:
            data = graph.pipe(format=fmt)
        except graphviz.ExecutableNotFound:
            raise DrawError("Graphviz's 'dot' program is not installed (apt-get install graphviz); "
                            f"--out {out.with_suffix('.dot').name} writes the Graphviz source without it") from None
    try:
        out.write_bytes(data)
    except OSError as exc:
        raise DrawError(f"cannot write {out}: {exc.strerror}") from None
    return out


def _label(name: str, element) -> str:
    kind = element.kind
    if kind in ("0", "1"):
        return f'<<b>{kind}</b><sub><font point-size="9">{html.escape(name)}</font></sub>>'
    text = f"{kind}:{html.escape(name)}"
    if kind in ("MTF", "MGY") and element.expr is not None:
        text += f'<br/><font point-size="8">{html.escape(str(element.expr))}</font>'
    return f"<{text}>"


def _tooltip(name: str, element) -> str:
    if element.law is not None:
        return f"{element.kind}:{name}: {element.law}"
    if element.expr is not None:
        return f"{element.kind}:{name}: {element.expr}"
    return f"{element.kind}:{name}"


def _caption(model, causality, problem: str) -> str:
    if problem:
        return problem
    if causality is None:
        return model.name
    parts = [f"{model.name}: states {', '.join(causality.integral) or 'none'}"]
    if causality.derivative:
        parts.append(f"derivative causality {', '.join(causality.derivative)}")
    if causality.arbitrary:
        parts.append(f"algebraic loops at {', '.join(causality.arbitrary)}")
    return "; ".join(parts)
