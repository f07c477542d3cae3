"""Bond-graph derivation speed: the DD2lm forms and the n-link forward model.

Targets (issue 3): all three DD2lm forms (forward, observer, inverse)
derived in under 5 s; the 6-link forward model in under 60 s. Also prints
the per-call cost of the lambdified DD2lm inverse model against
``pinocchio.rnea`` (the generated code of the codegen part aims at ≤ 2).
Run: ``python -m bench.bondgraph_derive``.
"""
from __future__ import annotations

import time

import numpy as np

DD2LM_TARGET_S = 5.0
NLINK_TARGET_S = 60.0


def _timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def main() -> None:
    from dd2lm_sim.bondgraph import load_model, model_from_dict
    from dd2lm_sim.bondgraph.forms import forward_form, inverse_form, observer_form
    from dd2lm_sim.bondgraph.nlink import G_STANDARD, planar_arm

    model = load_model()
    total = 0.0
    for fn in (forward_form, observer_form, inverse_form):
        form, dt = _timed(fn, model)
        total += dt
        _, dl = _timed(form.lambdify)
        print(f"dd2lm {form.name:9s} derive {dt:6.3f} s   lambdify {dl:6.3f} s")
    print(f"dd2lm three forms: {total:.3f} s (target {DD2LM_TARGET_S:g} s, "
          f"ratio {total / DD2LM_TARGET_S:.3f})")

    for n in range(2, 7):
        data = planar_arm([0.3] * n, [0.5] * n, gravity=G_STANDARD)
        form, dt = _timed(forward_form, model_from_dict(data, f"{n}-link"))
        ops = sum(e.count_ops() for e in form.rhs) + sum(e.count_ops() for e in form.E)
        print(f"{n}-link forward (gravity): derive {dt:6.3f} s, {ops} operations"
              + (f"  (target {NLINK_TARGET_S:g} s, ratio {dt / NLINK_TARGET_S:.4f})" if n == 6 else ""))

    _inverse_call(model)


def _inverse_call(model) -> None:
    from dd2lm_sim.bondgraph import bind_parameters
    from dd2lm_sim.bondgraph.forms import inverse_form
    from dd2lm_sim.params import load_params
    from dd2lm_sim.rigid_body import PinocchioArm
    import pinocchio as pin

    params = load_params()
    inv = inverse_form(model, friction=False).lambdify()
    p = inv.params(bind_parameters(model, params))
    arm = PinocchioArm(params)
    x, a = np.array([0.1, 0.2, 0.3, 0.4]), np.array([1.0, 2.0])
    q, v = x[:2].copy(), x[2:].copy()
    n = 20000
    t0 = time.perf_counter()
    for _ in range(n):
        inv._y(x, a, p)
    t_bg = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(n):
        pin.rnea(arm.model, arm.data, q, v, a)
    t_pin = (time.perf_counter() - t0) / n
    print(f"inverse per call: lambdified {t_bg * 1e6:.2f} us, pinocchio.rnea {t_pin * 1e6:.2f} us, "
          f"ratio {t_bg / t_pin:.2f} (generated code aims at <= 2)")


if __name__ == "__main__":
    main()
