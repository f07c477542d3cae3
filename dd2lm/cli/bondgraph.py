"""``dd2lm bondgraph causality|nlink|from-urdf``: inspect a bond-graph file, generate planar arms,
import a planar URDF."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from dd2lm.cli.common import add_model_arg


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("bondgraph", help="bond-graph causality report and n-link generator",
                            description="Inspect bond-graph model files and generate planar arms.")
    modes = parser.add_subparsers(dest="mode", metavar="MODE", required=True)
    c = modes.add_parser("causality", help="SCAP causality report of a model file",
                         description="States, derivative-causality elements, algebraic loops "
                                     "and the causality of every bond.")
    add_model_arg(c)
    c.set_defaults(func=run_causality)
    n = modes.add_parser("nlink", help="write the bond graph of a planar n-link arm (YAML)",
                         description="Planar n-link arm (Gawthrop's pattern, thesis §2.3.2): "
                                     "uniform rods, optional tip masses, gravity and d.c. motors.")
    n.add_argument("links", type=int, metavar="N", help="number of links (>= 1)")
    n.add_argument("--lengths", required=True, metavar="L1,L2,..", help="link lengths [m]")
    n.add_argument("--masses", required=True, metavar="M1,M2,..", help="link masses [kg]")
    n.add_argument("--tip-masses", default="", metavar="MT1,..",
                   help="point masses at the ends of links 1..N-1 [kg]")
    n.add_argument("--gravity", type=float, default=None, metavar="G",
                   help="vertical plane with gravity G [m/s^2] along -y (default: horizontal)")
    n.add_argument("--k2", default="", metavar="K1,..", help="motor torque constants [N*m/A] "
                   "(with --ra and --b: voltage-driven motors; default: torque inputs)")
    n.add_argument("--ra", default="", metavar="R1,..", help="armature resistances [ohm]")
    n.add_argument("--b", default="", metavar="B1,..", help="viscous joint friction [N*m*s/rad]")
    n.add_argument("--out", default="-", metavar="F.yaml", help="output file, '-' for stdout (default: %(default)s)")
    n.set_defaults(func=run_nlink)
    u = modes.add_parser("from-urdf", help="bond graph of a planar serial-chain URDF (YAML)",
                         description="Turn a URDF serial chain of revolute/continuous joints with "
                                     "parallel axes (fixed joints merged into their parents) into a "
                                     "bond-graph model file. Gravity acts along -z of the root link; "
                                     "its component in the plane of motion is kept. Anything else "
                                     "exits 2 naming the joint or element, and writes no file.")
    u.add_argument("urdf", metavar="ROBOT.urdf", help="the URDF file")
    u.add_argument("-o", "--out", required=True, metavar="MODEL.yaml",
                   help="model file to write ('-' for stdout)")
    u.add_argument("--motors", metavar="PARAMS.yaml", default=None,
                   help="d.c. motor per joint: a YAML mapping joint name -> {k2: N*m/A, ra: ohm, "
                        "b: N*m*s/rad (optional), gain: V/V (optional amplifier)}; the model's "
                        "inputs become volts u1..un (default: joint torques tau1..taun)")
    u.add_argument("--gravity", type=float, default=9.81, metavar="G",
                   help="gravity [m/s^2] along -z of the root link (default: %(default)s, as Pinocchio)")
    u.set_defaults(func=run_from_urdf)


def run_causality(args: argparse.Namespace) -> int:
    from dd2lm_sim.bondgraph import assign_causality, derive, load_model

    model = load_model(args.model)
    causality = assign_causality(model)
    print(causality.report(model))
    for loop in derive(model, causality).loops:
        parts = []
        for var in loop:             # bond variables are named _e<i> / _f<i>
            bond = model.bonds[int(var[2:])]
            parts.append(f"{'effort' if var[1] == 'e' else 'flow'} on {bond.label()}")
        print("algebraic loop solved jointly: " + "; ".join(parts))
    return 0


def _floats(text: str, option: str, count: int | None, positive: bool = True) -> list[float]:
    if not text:
        return []
    try:
        values = [float(s) for s in text.split(",")]
    except ValueError:
        raise ValueError(f"{option}: '{text}' must be comma-separated numbers") from None
    if count is not None and len(values) != count:
        raise ValueError(f"{option}: need {count} values, got {len(values)}")
    bad = [v for v in values if (v <= 0 if positive else v < 0) or v != v]
    if bad:
        raise ValueError(f"{option}: {bad[0]:g} is out of range: must be "
                         f"{'> 0' if positive else '>= 0'}")
    return values


def _write(text: str, out: str) -> None:
    if out == "-":
        sys.stdout.write(text)
        return
    try:
        with open(out, "w") as f:
            f.write(text)
    except OSError as exc:
        raise ValueError(f"--out {out}: cannot write: {exc.strerror}") from None


def run_from_urdf(args: argparse.Namespace) -> int:
    import yaml

    from dd2lm_sim.bondgraph import model_from_dict
    from dd2lm_sim.bondgraph.urdf_import import model_from_urdf

    data = model_from_urdf(args.urdf, args.motors, args.gravity)
    source = Path(os.path.abspath(args.urdf))
    if args.out != "-":  # the URDF for robot_description, relative to the model file
        source = Path(os.path.relpath(source, os.path.dirname(os.path.abspath(args.out))))
    data["urdf"] = source.as_posix()
    model = model_from_dict(data, "imported model")   # validate before writing
    text = (f"# {model.name}: imported from {args.urdf} by `dd2lm bondgraph from-urdf`"
            + (f" with motors from {args.motors}" if args.motors else "") + "\n"
            "# Links as rigid bodies in the plane of motion (all joints at zero: lengths [m], masses [kg],\n"
            "# inertias about the axis through the centre of mass [kg*m^2]); see docs/bondgraph.md.\n"
            + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100))
    _write(text, args.out)
    if args.out != "-":
        joints = ", ".join(j.get("name", j["angle"]) for j in data["joints"])
        print(f"wrote {args.out}: {len(data['joints'])} joints ({joints})", file=sys.stderr)
    return 0


def run_nlink(args: argparse.Namespace) -> int:
    import yaml

    from dd2lm_sim.bondgraph import model_from_dict
    from dd2lm_sim.bondgraph.nlink import planar_arm

    n = args.links
    if n < 1:
        raise ValueError(f"N = {n} is out of range: must be >= 1")
    lengths = _floats(args.lengths, "--lengths", n)
    masses = _floats(args.masses, "--masses", n)
    tips = _floats(args.tip_masses, "--tip-masses", None, positive=False)
    motor = {k: getattr(args, k) for k in ("k2", "ra", "b")}
    motors = None
    if any(motor.values()):
        if not all(motor.values()):
            raise ValueError("motors need all of --k2, --ra and --b")
        motors = {k: _floats(v, f"--{k}", n, positive=(k != "b")) for k, v in motor.items()}
    if args.gravity is not None and not args.gravity > 0:
        raise ValueError(f"--gravity = {args.gravity:g} is out of range: must be > 0")
    data = planar_arm(lengths, masses, tip_masses=tips, gravity=args.gravity, motors=motors)
    model_from_dict(data, "generated model")   # validate before writing
    text = (f"# Planar {n}-link arm generated by `dd2lm bondgraph nlink` "
            "(Gawthrop's pattern, thesis §2.3.2)\n"
            + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100))
    _write(text, args.out)
    return 0
