"""``dd2lm plant``: drive the simulated arm open loop with a CSV of motor voltages.

The thesis's open-loop simulations (§4.3, fig 4.24) feed the measured motor
voltages to each model; this does the same for the simulated arm. Row k's
demand u1, u2 [V] is held from t_k to t_{k+1}; the output has the state at
every t_k (the first row is the initial state; i and ua are those at t_k
under the demand held before it, zero at the first row). With ``--sensors`` the run
goes through the simulated DAQ (12-bit DAC on the demand) and the output adds
the six input-channel voltages sampled at each t_k.
"""
from __future__ import annotations

import argparse
import sys

IN_COLUMNS = ("t", "u1", "u2")
STATE_COLUMNS = ("t", "q1", "q2", "v1", "v2", "i1", "i2", "ua1", "ua2", "stuck1", "stuck2")


def _pair(text: str, name: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        a, b = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name} must be two numbers 'a,b', got '{text}'") from None
    return a, b


def _friction(text: str):
    parts = text.split(",")
    return parts[0] if len(parts) == 1 else tuple(parts)


def register(sub) -> None:
    from dd2lm.cli.common import add_param_args, default_of
    from dd2lm_sim.arm_model import BACKENDS, build_arm_model
    from dd2lm_sim.integrators import INTEGRATORS
    from dd2lm_sim.plant import Plant

    doc = __doc__.split("\n\n", 1)[1].strip()
    p = sub.add_parser("plant", help="run the simulated arm open loop from a CSV t,u1,u2",
                       description=doc)
    p.add_argument("csv", metavar="IN.csv", help="columns t [s], u1, u2 [V] ('-' for stdin)")
    p.add_argument("--friction", default="stiction", type=_friction,
                   help="none|viscous|stiction, or one per joint 'stiction,viscous' "
                        "(default: %(default)s, the arm's own friction)")
    p.add_argument("--backend", default=default_of(build_arm_model, "backend"), choices=sorted(BACKENDS),
                   help="rigid-body model (default: %(default)s)")
    p.add_argument("--integrator", default=default_of(Plant, "integrator"), choices=INTEGRATORS,
                   help="fixed-step or adaptive integration (default: %(default)s)")
    p.add_argument("--substeps", type=int, default=default_of(Plant, "substeps"),
                   help="fixed steps per row (default: %(default)s)")
    p.add_argument("--q0", type=lambda s: _pair(s, "--q0"), default=(0.0, 0.0),
                   help="initial angles 'q1,q2' [rad] (default: 0,0)")
    p.add_argument("--v0", type=lambda s: _pair(s, "--v0"), default=(0.0, 0.0),
                   help="initial velocities 'v1,v2' [rad/s] (default: 0,0)")
    p.add_argument("--sensors", action="store_true",
                   help="run through the simulated DAQ and add its input volts")
    p.add_argument("--seed", type=int, default=0, help="noise seed for --sensors (default: %(default)s)")
    p.add_argument("--no-noise", action="store_true", help="--sensors without noise or ripple")
    p.add_argument("--aa-filter", action="store_true",
                   help="--sensors with appendix C's anti-aliasing filters (needs uniform t)")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from dd2lm.cli.common import params_from_args
    from dd2lm_control.csv_table import read_table, write_columns
    from dd2lm_sim.arm_model import build_arm_model
    from dd2lm_sim.plant import Plant

    params = params_from_args(args)
    table = read_table(args.csv, IN_COLUMNS)
    t = table[:, 0]
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        source = "stdin" if args.csv == "-" else args.csv
        raise ValueError(f"{source}: row {bad[0] + 3}, column 't': time must increase "
                         f"({float(t[bad[0] + 1])!r} after {float(t[bad[0]])!r})")
    plant = Plant(build_arm_model(params, backend=args.backend), friction=args.friction,
                  integrator=args.integrator, substeps=args.substeps)
    plant.reset(args.q0, args.v0, t=float(t[0]))
    daq = cal = None
    columns = STATE_COLUMNS
    if args.sensors:
        from dd2lm_hw.calibration import Calibration
        from dd2lm_sim.daq import SimulatedDaq
        daq = SimulatedDaq(plant, params, seed=args.seed, noise=not args.no_noise,
                           aa_filter=args.aa_filter)
        cal = Calibration(params)
        columns = STATE_COLUMNS + daq.input_channels
    rows = []
    for k in range(len(t)):
        row = [plant.t, *plant.q, *plant.v, *plant.current, *plant.applied_voltage,
               *(float(s) for s in plant.stuck)]
        if daq is not None:
            row.extend(daq.read_inputs())
        rows.append(row)
        if k + 1 == len(t):
            break
        dt, u = float(t[k + 1] - t[k]), (float(table[k, 1]), float(table[k, 2]))
        if daq is not None:
            daq.write_outputs(cal.motor_to_dac(u))
            daq.advance(dt)
        else:
            plant.step(dt, u)
    write_columns(sys.stdout, columns, np.array(rows))
    return 0
