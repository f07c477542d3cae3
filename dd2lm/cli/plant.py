"""``dd2lm plant``: drive the simulated arm open loop with a CSV of motor voltages.

The thesis's open-loop simulations (§4.3, fig 4.24) feed the measured motor
voltages to each model; this does the same for the simulated arm. Row k's
demand u1..un [V] (one per joint: u1, u2 for the DD2lm) is held from t_k to
t_{k+1}; the output has the state at every t_k, columns t, q1..qn, v1..vn,
i1..in, ua1..uan, stuck1..stuckn (the first row is the initial state; i and ua
are those at t_k under the demand held before it, zero at the first row). With
``--model FILE`` the arm is that bond-graph file's (e.g. config/models/three_link.yaml
with ``--params config/three_link.yaml``, its parameters). With ``--sensors`` the run
goes through the simulated DAQ (12-bit DAC on the demand) and the output adds
the input-channel voltages (pot, tach per joint, then the monitors) sampled at each t_k.
"""
from __future__ import annotations

import argparse
import sys


def _columns(n: int) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The input and output columns for n joints."""
    def each(prefix):
        return tuple(f"{prefix}{j}" for j in range(1, n + 1))
    return ("t", *each("u")), ("t", *each("q"), *each("v"), *each("i"), *each("ua"), *each("stuck"))


def _numbers(text: str, name: str) -> tuple[float, ...]:
    try:
        return tuple(float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name} must be numbers, one per joint, 'a,b[,...]', "
                                         f"got '{text}'") from None


def _friction(text: str):
    parts = text.split(",")
    return parts[0] if len(parts) == 1 else tuple(parts)


def register(sub) -> None:
    from dd2lm.cli.common import add_param_args, default_of
    from dd2lm_sim.arm_model import BACKENDS, build_arm_model
    from dd2lm_sim.integrators import INTEGRATORS
    from dd2lm_sim.plant import Plant

    doc = __doc__.split("\n\n", 1)[1].strip()
    p = sub.add_parser("plant", help="run the simulated arm open loop from a CSV t,u1,u2 (t,u1..un)",
                       description=doc)
    p.add_argument("csv", metavar="IN.csv", help="columns t [s], u1..un [V] ('-' for stdin)")
    p.add_argument("--model", metavar="FILE", default=None,
                   help="bond-graph model file of the arm (e.g. config/models/three_link.yaml; "
                        "give its parameters with --params; default: the DD2lm)")
    p.add_argument("--friction", default="stiction", type=_friction,
                   help="none|viscous|stiction, or one per joint 'stiction,viscous' "
                        "(default: %(default)s, the arm's own friction)")
    p.add_argument("--backend", default=default_of(build_arm_model, "backend"), choices=sorted(BACKENDS),
                   help="rigid-body model (default: %(default)s)")
    p.add_argument("--integrator", default=default_of(Plant, "integrator"), choices=INTEGRATORS,
                   help="fixed-step or adaptive integration (default: %(default)s)")
    p.add_argument("--substeps", type=int, default=default_of(Plant, "substeps"),
                   help="fixed steps per row (default: %(default)s)")
    p.add_argument("--q0", type=lambda s: _numbers(s, "--q0"), default=None,
                   help="initial angles 'q1,q2[,...]' [rad], one per joint (default: zeros)")
    p.add_argument("--v0", type=lambda s: _numbers(s, "--v0"), default=None,
                   help="initial velocities 'v1,v2[,...]' [rad/s] (default: zeros)")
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
    model = build_arm_model(params, backend=args.backend, model_file=args.model)
    n = model.n_joints
    in_columns, state_columns = _columns(n)
    for option, value in (("--q0", args.q0), ("--v0", args.v0)):
        if value is not None and len(value) != n:
            raise ValueError(f"{option} {','.join(f'{x:g}' for x in value)}: give {n} numbers, one "
                             f"per joint ({', '.join(model.joint_names)})")
    table = read_table(args.csv, in_columns)
    t = table[:, 0]
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        source = "stdin" if args.csv == "-" else args.csv
        raise ValueError(f"{source}: row {bad[0] + 3}, column 't': time must increase "
                         f"({float(t[bad[0] + 1])!r} after {float(t[bad[0]])!r})")
    plant = Plant(model, friction=args.friction, integrator=args.integrator, substeps=args.substeps)
    plant.reset(args.q0, args.v0, t=float(t[0]))
    daq = cal = None
    columns = state_columns
    if args.sensors:
        from dd2lm_hw.calibration import Calibration
        from dd2lm_sim.daq import SimulatedDaq
        daq = SimulatedDaq(plant, params, seed=args.seed, noise=not args.no_noise,
                           aa_filter=args.aa_filter)
        cal = Calibration(params)
        columns = state_columns + daq.input_channels
    rows = []
    for k in range(len(t)):
        row = [plant.t, *plant.q, *plant.v, *plant.current, *plant.applied_voltage,
               *(float(s) for s in plant.stuck)]
        if daq is not None:
            row.extend(daq.read_inputs())
        rows.append(row)
        if k + 1 == len(t):
            break
        dt, u = float(t[k + 1] - t[k]), tuple(float(x) for x in table[k, 1:n + 1])
        if daq is not None:
            daq.write_outputs(cal.motor_to_dac(u))
            daq.advance(dt)
        else:
            plant.step(dt, u)
    write_columns(sys.stdout, columns, np.array(rows))
    return 0
