"""``dd2lm observer-gains``: design the observer gain T by pole placement (getgains.m)."""
from __future__ import annotations

import argparse
import json

from dd2lm.cli.common import (add_model_option, add_param_args, add_poles_arg, default_of, model_path,
                              params_from_args)

#: friction laws an observer form holds, and the one getgains.m designed T on (appendix E)
DESIGN_FRICTIONS = ("none", "viscous")
THESIS_DESIGN_FRICTION = "none"


def register(sub: argparse._SubParsersAction) -> None:
    from dd2lm_control.observer import DEFAULT_OUTPUTS, DEFAULT_POLES, FORMS, observer_form

    p = sub.add_parser("observer-gains", help="observer gain T by pole placement (eq 5.26, getgains.m)",
                       description="Place the poles of E⁻¹A − L·C for the observer linearised at a state, "
                                   "print T = E·L and the achieved poles.")
    add_model_option(p)
    add_poles_arg(p, DEFAULT_POLES, help="observer poles [1/s], comma-separated: one per state (four for "
                                         "the DD2lm), or one for all")
    p.set_defaults(poles=None)   # None: the DD2lm's four, or -10 per state of another arm
    outputs = ",".join(DEFAULT_OUTPUTS)
    p.add_argument("--outputs", default=None,
                   help="fed-back outputs thj, wj, waj of joints j = 1..n (default: " + outputs +
                        " for the DD2lm, §5.3.2; every joint angle th1..thn for another arm)")
    p.add_argument("--at", default=None, metavar="H1,H2,TH1,TH2",
                   help="state to linearise at, in the form's state order (the DD2lm: momenta "
                        "[N·m·s], angles [rad]; default: at rest, all 0)")
    p.add_argument("--form", choices=FORMS, default=default_of(observer_form, "form"),
                   help="observer model (default: %(default)s)")
    p.add_argument("--friction", choices=DESIGN_FRICTIONS, default=THESIS_DESIGN_FRICTION,
                   help="friction in the model T is designed on: none (the thesis's design "
                        "model: getgains.m linearises the frictionless otwolm.m, appendix E) or "
                        "viscous (the file's R:b) (default: %(default)s)")
    p.add_argument("--json", action="store_true", help="print JSON")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from dd2lm_control.observer import DEFAULT_POLES, design_gain, observer_form

    form = observer_form(params_from_args(args), args.form, args.friction, model_path(args))
    states = tuple(form.state_names)
    names = ",".join(states)
    x0 = np.zeros(len(states))
    if args.at is not None:
        try:
            x0 = np.array([float(v) for v in args.at.split(",")])
        except ValueError:
            raise ValueError(f"--at {args.at!r} must be {len(states)} numbers {names}") from None
        if x0.shape != (len(states),) or not np.all(np.isfinite(x0)):
            raise ValueError(f"--at {args.at!r} must be {len(states)} finite numbers {names}")
    poles = args.poles
    if poles is None:
        poles = DEFAULT_POLES if len(states) == 4 else DEFAULT_POLES[0]
    gain = design_gain(form, poles, args.outputs, x0)

    def cplx(z):
        return [float(v.real) if abs(v.imag) < 1e-9 * max(1.0, abs(v)) else [float(v.real), float(v.imag)]
                for v in z]

    report = {"form": args.form, "friction": args.friction, "model": str(model_path(args) or "dd2lm"),
              "states": list(form.state_names), "outputs": list(gain.outputs),
              "linearised_at": x0.tolist(), "T": gain.T.tolist(), "requested_poles": cplx(gain.requested),
              "achieved_poles": cplx(gain.achieved), "open_loop_poles": cplx(gain.open_loop)}
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"observer gain T (rows {', '.join(form.state_names)}; columns {', '.join(gain.outputs)}):")
    for name, row in zip(form.state_names, gain.T):
        print(f"  {name:>4} " + " ".join(f"{v:12.5g}" for v in row))
    print(f"achieved poles: {', '.join(f'{v:.6g}' for v in cplx(gain.achieved))}")
    print(f"open-loop poles of E⁻¹A: {', '.join(f'{v:.4g}' for v in cplx(gain.open_loop))}")
    return 0
