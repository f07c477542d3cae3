"""``dd2lm friction-pipeline``: identify the arm's friction, then control with it (ch 4 -> ch 6)."""
from __future__ import annotations

import argparse

DESCRIPTION = """Offline: the identification runs of joints 1 and 2 on the simulated hardware
(bags), dd2lm identify on each (svf) written as one parameter overlay, then the demo's
closed loop (computed torque on the observer's estimate, demanding profile, stiction)
before (viscous model) and after (the overlay, Coulomb compensation, the observer's
smooth friction). Prints the identified values and both runs' tracking errors."""


def register(sub: argparse._SubParsersAction) -> None:
    from dd2lm.cli.common import add_param_args

    p = sub.add_parser("friction-pipeline", help="identify friction, write the overlay, control with it",
                       description=DESCRIPTION)
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (bags, overlay, pipeline.json)")
    p.add_argument("--overlay", default=None, metavar="F",
                   help="where the overlay goes (default: DIR/identified.yaml)")
    p.add_argument("--seed", type=int, default=0, help="noise seed of the identification runs (default: %(default)s)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_param_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json

    from dd2lm.cli.common import params_from_args
    from dd2lm_control.identification.pipeline import run_pipeline

    s = run_pipeline(args.out, params_from_args(args), args.seed, overlay=args.overlay)
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    sim = s["simulator"]
    for j, name in ((0, "joint1"), (1, "joint2")):
        r = s["identified"][name]
        print(f"{name}: B = {r['B']:.4g} N*m*s/rad, f1 = {r['f1']:.4g}, f2 = {r['f2']:.4g} N*m identified "
              f"(the simulated arm: {sim['B'][j]:g}, {sim['f1'][j]:g}, {sim['f2'][j]:g}) from {r['bag']}")
    print(f"overlay: {s['overlay']}")
    for when in ("before", "after"):
        t = s[when]
        print(f"{when:6s}: RMS error {t['rms_rad'][0]:.4f} / {t['rms_rad'][1]:.4f} rad, final "
              f"{t['final_rad'][0]:.4f} / {t['final_rad'][1]:.4f} rad, max {t['max_rad'][0]:.4f} / "
              f"{t['max_rad'][1]:.4f} rad (joint 1 / joint 2)")
    return 0
