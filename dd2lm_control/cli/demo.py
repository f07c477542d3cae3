"""``dd2lm demo``: the main job (`make demo`).

Until the ROS 2 stack lands this runs the best end-to-end job that exists:
the inverse model turns a smooth joint trajectory into motor voltages, and
the forward model (integrated by scipy) drives the arm open loop with them.
"""
from __future__ import annotations

import argparse
import json

from .common import add_param_args, params_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the main job (make demo)",
                       description=__doc__.splitlines()[2].strip() if __doc__ else None)
    p.add_argument("--duration", type=float, default=4.0, help="seconds of motion (default 4)")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np
    from scipy.integrate import solve_ivp

    from dd2lm_sim.arm_model import ArmModel

    print("dd2lm demo: the ROS 2 stack is not built yet; running the open-loop "
          "inverse/forward model job instead.")
    params = params_from_args(args)
    model = ArmModel(params, "bondgraph", "viscous")
    w = 2 * np.pi / args.duration
    amp = np.array([1.0, -1.0])

    def reference(t):
        return (amp * (1 - np.cos(w * t)) / 2, amp * w * np.sin(w * t) / 2,
                amp * w * w * np.cos(w * t) / 2)

    def rhs(t, x):
        qd, vd, ad = reference(t)
        u = model.inverse_voltage(qd, vd, ad)
        return np.concatenate([x[2:], model.forward_from_voltage(x[:2], x[2:], u)])

    t = np.linspace(0.0, args.duration, 401)
    sol = solve_ivp(rhs, (0.0, args.duration), np.zeros(4), t_eval=t, rtol=1e-9, atol=1e-11)
    qd = np.array([reference(ti)[0] for ti in t])
    volts = np.array([model.inverse_voltage(*reference(ti)) for ti in t])
    err = sol.y[:2].T - qd
    summary = {
        "job": "open-loop feed-forward through the inverse model",
        "duration_s": args.duration,
        "max_position_error_rad": np.abs(err).max(axis=0).tolist(),
        "peak_voltage_V": np.abs(volts).max(axis=0).tolist(),
        "voltage_limit_V": params.amplifier.v_max,
    }
    print(json.dumps(summary, indent=2))
    return 0 if sol.success else 1
