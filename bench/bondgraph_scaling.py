"""How the generated code of an n-link arm scales, n = 2…10, in both code modes.

For the n-link generator's vertical arm (torque inputs, gravity, a tip mass
on links 1…n−1) it prints per n: the derivation time of the forward and
inverse forms, the code-generation time, the operations each generated call
evaluates (forward ``xdot``, inverse ``y``; after CSE) and the µs per call
of both against ``pinocchio.aba``/``pinocchio.rnea`` on the same arm (built
independently, test/support/pinocchio_chain.py), each figure with its ratio
to n−1. Timings: REPEAT alternated pairs (ours, then Pinocchio, order
swapped every round), median and spread (min–max). The expanded mode (the
DD2lm's) is derived up to EXPANDED_MAX links only (it grows as n³; above three
links it has no explicit xdot).
Targets (issue 16): the 10-link arm's forms derived in < 10 s; operations
at n = 10 ≤ 6× those at n = 5; the 2-link inverse ≤ 1× pinocchio.rnea.
Run: ``python -m bench.bondgraph_scaling``.
"""
from __future__ import annotations

import statistics
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

LINKS = range(2, 11)
EXPANDED_MAX = 3
REPEAT = 7
DERIVE_TARGET_S = 10.0
OPS_RATIO_TARGET = 6.0
INVERSE_RATIO_TARGET = 1.0


def _arm(n: int, directory: Path):
    """(model file, Pinocchio model and data) of the n-link arm."""
    import yaml

    from dd2lm_sim.bondgraph.nlink import G_STANDARD, planar_arm

    lengths = [0.4 - 0.02 * i for i in range(n)]
    masses = [2.0 - 0.1 * i for i in range(n)]
    tips = [0.3] * (n - 1)
    path = directory / f"arm{n}.yaml"
    path.write_text(yaml.safe_dump(planar_arm(lengths, masses, tip_masses=tips, gravity=G_STANDARD),
                                   sort_keys=False))
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "test" / "support"))
    from pinocchio_chain import pinocchio_arm
    return path, pinocchio_arm(lengths, masses, tips, G_STANDARD)


def _pairs(ours, theirs, number: int) -> tuple[list[float], list[float]]:
    """Per-call times [s] of two callables over REPEAT alternated rounds."""
    a, b = [], []
    for r in range(REPEAT):
        order = ((ours, a), (theirs, b)) if r % 2 == 0 else ((theirs, b), (ours, a))
        for fn, out in order:
            out.append(timeit.timeit(fn, number=number) / number)
    return a, b


def _spread(values, scale=1e6) -> str:
    return f"{statistics.median(values) * scale:.2f} [{min(values) * scale:.2f}-{max(values) * scale:.2f}]"


def measure(n: int, mode: str, directory: Path) -> dict:
    """Every figure of one arm in one code mode (forms: forward and rigid_inverse)."""
    import pinocchio as pin

    from dd2lm_sim.bondgraph.codegen_forms import expression_set
    from dd2lm_sim.bondgraph.codegen_python import operation_counts
    from dd2lm_sim.bondgraph.forms import model_form
    from dd2lm_sim.bondgraph.model import load_model
    from dd2lm_sim.bondgraph.numeric import JointMap, load_form

    path, (pm, pd) = _arm(n, directory)
    t0 = time.perf_counter()
    fwd = model_form("forward", path, mode)
    t1 = time.perf_counter()
    inv = model_form("rigid_inverse", path, mode)
    t2 = time.perf_counter()
    cache = directory / f"cache-{mode}"
    ffns = load_form("forward", {}, path, directory=cache, mode=mode)
    ifns = load_form("rigid_inverse", {}, path, directory=cache, mode=mode)
    t3 = time.perf_counter()
    parameters = load_model(path).parameters
    fops = operation_counts(expression_set(fwd, parameters))
    iops = operation_counts(expression_set(inv, parameters))
    rng = np.random.default_rng(n)
    q, v, tau, a = (rng.uniform(-1, 1, n) for _ in range(4))
    x, qv = JointMap(ffns).state(q, v).tolist(), JointMap(ifns).state(q, v).tolist()
    u, acc = [tau[int(name[3:]) - 1] for name in ffns.input_names], a.tolist()   # inputs tau_i
    # the generated calls agree with Pinocchio before they are timed
    np.testing.assert_allclose(ffns.joint_acceleration(x, u), pin.aba(pm, pd, q, v, tau), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ifns.fns.y(qv, acc), pin.rnea(pm, pd, q, v, a), rtol=1e-9, atol=1e-9)
    xdot, y = ffns.fns.xdot, ifns.fns.y
    number = max(500, 20000 // n ** 2)
    fwd_t, aba_t = _pairs(lambda: xdot(x, u), lambda: pin.aba(pm, pd, q, v, tau), number)
    inv_t, rnea_t = _pairs(lambda: y(qv, acc), lambda: pin.rnea(pm, pd, q, v, a), number)
    return {"derive_fwd": t1 - t0, "derive_inv": t2 - t1, "generate": t3 - t2,
            "ops_fwd": fops["xdot"], "ops_inv": iops["y"], "fwd": fwd_t, "aba": aba_t,
            "inv": inv_t, "rnea": rnea_t}


def main() -> None:
    print("n-link arm (gravity, tip masses), forward xdot(x, tau) and inverse y(x, a); "
          f"times per call in us: median [min-max] of {REPEAT} alternated pairs; the machine may be shared")
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for mode, n in [("causal", n) for n in LINKS] + [("expanded", n) for n in LINKS if n <= EXPANDED_MAX]:
            r = rows[mode, n] = measure(n, mode, Path(tmp))
            prev = rows.get((mode, n - 1))

            def ratio(key, r=r, prev=prev):
                if prev is None:
                    return "     "
                now = statistics.median(r[key]) if isinstance(r[key], list) else r[key]
                was = statistics.median(prev[key]) if isinstance(prev[key], list) else prev[key]
                return f"x{now / was:4.2f}"
            fwd_ratio = statistics.median(r["fwd"]) / statistics.median(r["aba"])
            inv_ratio = statistics.median(r["inv"]) / statistics.median(r["rnea"])
            print(f"{mode:8s} n={n:2d} derive fwd {r['derive_fwd']:6.2f} s {ratio('derive_fwd')} "
                  f"inv {r['derive_inv']:5.2f} s {ratio('derive_inv')}  generate {r['generate']:6.2f} s | "
                  f"ops fwd {r['ops_fwd']:5d} {ratio('ops_fwd')} inv {r['ops_inv']:4d} {ratio('ops_inv')} | "
                  f"fwd {_spread(r['fwd'])} {ratio('fwd')} (aba {_spread(r['aba'])}, x{fwd_ratio:.1f}) "
                  f"inv {_spread(r['inv'])} {ratio('inv')} (rnea {_spread(r['rnea'])}, x{inv_ratio:.2f})",
                  flush=True)
    c10, c5 = rows["causal", 10], rows["causal", 5]
    derive10 = c10["derive_fwd"] + c10["derive_inv"]
    print(f"target: 10-link forward + inverse derived in {derive10:.2f} s "
          f"(target < {DERIVE_TARGET_S:g} s, ratio {derive10 / DERIVE_TARGET_S:.2f}); "
          f"code generation {c10['generate']:.2f} s more")
    for key, what in (("ops_fwd", "forward xdot"), ("ops_inv", "inverse y")):
        growth = c10[key] / c5[key]
        print(f"target: {what} operations n=10 / n=5 = {c10[key]}/{c5[key]} = {growth:.2f} "
              f"(target <= {OPS_RATIO_TARGET:g}, ratio {growth / OPS_RATIO_TARGET:.2f})")
    for mode in ("expanded", "causal"):
        r = rows[mode, 2]
        per = statistics.median(r["inv"]) / statistics.median(r["rnea"])
        print(f"target: 2-link inverse ({mode}) {statistics.median(r['inv']) * 1e6:.2f} us vs rnea "
              f"{statistics.median(r['rnea']) * 1e6:.2f} us = x{per:.2f} "
              f"(target <= {INVERSE_RATIO_TARGET:g}, ratio {per / INVERSE_RATIO_TARGET:.2f})")


if __name__ == "__main__":
    main()
