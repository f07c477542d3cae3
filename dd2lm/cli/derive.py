"""``dd2lm derive``: a bond graph's forward, observer or inverse form as Python, LaTeX or JSON."""
from __future__ import annotations

import argparse
import sys

from dd2lm.cli.common import add_model_arg, add_model_option, add_param_args, model_path, params_from_args

EMITTERS = ("python", "latex", "json")


def register(sub: argparse._SubParsersAction) -> None:
    doc = ("Derive a model form from a bond-graph file and emit it: an importable Python module of "
           "scalar arithmetic (bind(params) -> E, rhs, y, ...), LaTeX laid out like appendix B, or JSON. "
           "Parameters stay symbolic; --params/--set give the values recorded with the output "
           "(Python DEFAULT_PARAMETERS, the LaTeX parameter table, JSON parameter_values).")
    p = sub.add_parser("derive", help="derive a model form and emit Python, LaTeX or JSON", description=doc)
    add_model_arg(p)
    add_model_option(p, positional=True)
    p.add_argument("--form", default="forward",
                   help="forward (volts in), observer (plus one input per state), inverse "
                        "(accelerations in, torques out); also torque, rigid_inverse, forward_frictionless, "
                        "observer_frictionless (default: %(default)s)")
    p.add_argument("--emit", default="python", choices=EMITTERS, help="output language (default: %(default)s)")
    p.add_argument("--out", metavar="F", default=None, help="output file (default: standard output)")
    p.add_argument("--no-simplify", dest="simplify", action="store_false",
                   help="emit the expressions as derived, without the exact trigonometric reduction")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dd2lm_sim.bondgraph import bind_parameters, load_model
    from dd2lm_sim.bondgraph.codegen_forms import derive_expression_set
    from dd2lm_sim.bondgraph.numeric import model_bytes

    path, _ = model_bytes(model_path(args))
    values = bind_parameters(load_model(path), params_from_args(args))
    exprs = derive_expression_set(args.form, path, simplify=args.simplify, xdot=args.emit != "latex")
    if args.emit == "python":
        from dd2lm_sim.bondgraph.codegen_python import generate_module
        text = generate_module(exprs, defaults=values)
    elif args.emit == "latex":
        from dd2lm_sim.bondgraph.codegen_latex import generate_latex
        text = generate_latex(exprs, values=values)
    else:
        from dd2lm_sim.bondgraph.codegen_json import generate_json
        text = generate_json(exprs, values)
    if args.out is None:
        sys.stdout.write(text)
        return 0
    try:
        Path(args.out).write_text(text)
    except OSError as exc:
        raise ValueError(f"--out {args.out}: cannot write: {exc.strerror}") from None
    print(f"wrote {args.form} form of {path.name} as {args.emit} to {args.out}", file=sys.stderr)
    return 0
