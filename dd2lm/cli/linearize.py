"""``dd2lm linearize``: the bond-graph model linearised at an operating point (eq 5.16-5.20)."""
from __future__ import annotations

import argparse
import json

from dd2lm.cli.common import add_model_arg, add_model_option, add_param_args, model_path


def register(sub: argparse._SubParsersAction) -> None:
    doc = ("Linearise a bond-graph model (default: config/models/dd2lm.yaml) at joint angles "
           "q [rad] and velocities v [rad/s]; prints A, B, C, D, E and the eigenvalues of E^-1 A.")
    p = sub.add_parser("linearize", help="linearised bond-graph model at an operating point",
                       description=doc)
    add_model_arg(p)
    add_model_option(p, positional=True)
    p.add_argument("--at", required=True, metavar="q1=..,q2=..,v1=..,v2=..",
                   help="operating point: joint angles [rad] and velocities [rad/s], "
                        "one q and v per joint of the model")
    p.add_argument("--inputs", default="", metavar="v1=..,v2=..",
                   help="inputs at the operating point (default 0; motor volts for the DD2lm)")
    p.add_argument("--exact", action="store_true",
                   help="include the variation of E(x) along the motion (for points not at rest); "
                        "default: A = d(rhs)/dx as MTT and the thesis (eq 5.16)")
    p.add_argument("--json", action="store_true", help="print JSON (default: readable text)")
    add_param_args(p)
    p.set_defaults(func=run)


def _point(text: str, keys, what: str) -> dict[str, float]:
    out = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        key, sep, val = item.partition("=")
        key = key.strip()
        if not sep or key not in keys:
            raise ValueError(f"{what}: '{item}' must be one of {', '.join(keys)} = number")
        try:
            out[key] = float(val)
        except ValueError:
            raise ValueError(f"{what}: {key} = {val!r} is not a number") from None
    return out


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from dd2lm_sim.bondgraph.forms import model_form
    from dd2lm_sim.bondgraph.linearise import eigenvalues, linearise
    from dd2lm_sim.bondgraph.model import bind_parameters, load_model
    from dd2lm_sim.bondgraph.numeric import JointMap, load_form
    from dd2lm_sim.params import load_params, parse_overrides

    args.model = model_path(args)
    model = load_model(args.model)
    # --set of a parameter the model file fixes as a number overrides it in the model;
    # everything else is an arm parameter (config/dd2lm.yaml)
    overrides = parse_overrides(args.overrides)
    local = {k: v for k, v in overrides.items() if not isinstance(model.parameters.get(k), str)
             and k in model.parameters}
    params = load_params(args.params, {k: v for k, v in overrides.items() if k not in local})
    form = model_form("forward", args.model)
    nj = len(model.joints)
    if nj == 0:
        raise ValueError(f"{model.source}: the model has no 'joints' to set the operating point")
    keys = [f"q{i}" for i in range(1, nj + 1)] + [f"v{i}" for i in range(1, nj + 1)]
    point = _point(args.at, keys, "--at")
    missing = [k for k in keys if k not in point]
    if missing:
        raise ValueError(f"--at: missing {', '.join(missing)} (joint angles q [rad] and "
                         "velocities v [rad/s])")
    names = [s.name for s in form.inputs]
    given = _point(args.inputs, names, "--inputs")
    u0 = np.array([given.get(n, 0.0) for n in names])
    values = bind_parameters(model, params, local)
    p = [values[s.name] for s in form.parameters]
    x0 = JointMap(load_form("forward", params, args.model, local)).state(
        [point[k] for k in keys[:nj]], [point[k] for k in keys[nj:]])
    lin = linearise(form, x0, u0, p, exact=args.exact)
    ev = eigenvalues(lin)
    out = {k: lin[k].tolist() for k in "ABCDE"}
    out["eigenvalues"] = [[float(e.real), float(e.imag)] for e in ev]
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"states {', '.join(s.name for s in form.states)}; inputs {', '.join(names)}; "
          f"outputs {', '.join(form.outputs)}")
    for k in "ABCDE":
        print(f"{k} =\n{np.array2string(lin[k], precision=6, suppress_small=True)}")
    print("eigenvalues of E^-1 A:", ", ".join(f"{e.real:.6g}{e.imag:+.6g}j" for e in ev))
    return 0
