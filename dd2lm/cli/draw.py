"""``dd2lm draw``: render a bond graph with its causal strokes (Graphviz)."""
from __future__ import annotations

import argparse
import sys

from dd2lm.cli.common import add_model_arg


def register(sub: argparse._SubParsersAction) -> None:
    doc = ("Render a bond-graph file with Graphviz: half arrows give the power direction, bars the "
           "causal strokes (at the end that receives the effort), blue boxes the states, orange boxes "
           "storage in derivative causality. The format follows --out's suffix: .svg, .png, .pdf, "
           "or .dot/.gv for the Graphviz source (needs no 'dot' program).")
    p = sub.add_parser("draw", help="render a bond graph with causal strokes (Graphviz)", description=doc)
    add_model_arg(p)
    p.add_argument("--out", metavar="F", required=True, help="output file: F.svg, F.png, F.pdf or F.dot")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dd2lm_sim.bondgraph import load_model
    from dd2lm_sim.bondgraph.draw import draw_model
    from dd2lm_sim.bondgraph.numeric import model_bytes

    path, _ = model_bytes(args.model)
    out = draw_model(load_model(path), args.out)
    print(f"wrote {out}", file=sys.stderr)
    return 0
