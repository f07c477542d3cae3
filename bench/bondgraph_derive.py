"""Bond-graph derivation speed: the DD2lm forms and the n-link forward model.

Targets (issue 3): all three DD2lm forms (forward, observer, inverse)
derived in under 5 s; the 6-link forward model in under 60 s. Also prints
the time to generate each form's module source (the code the stack
evaluates) and the per-call cost of the backend's generated inverse model
against ``pinocchio.rnea`` (aim ≤ 2).
Run: ``python -m bench.bondgraph_derive``.
"""
from __future__ import annotations

import time
import timeit

import numpy as np

DD2LM_TARGET_S = 5.0
NLINK_TARGET_S = 60.0


def _timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def main() -> None:
    from dd2lm_sim.bondgraph import load_model, model_from_dict
    from dd2lm_sim.bondgraph.codegen_forms import expression_set
    from dd2lm_sim.bondgraph.codegen_python import generate_module
    from dd2lm_sim.bondgraph.forms import forward_form, inverse_form, observer_form
    from dd2lm_sim.bondgraph.nlink import G_STANDARD, planar_arm

    model = load_model()
    total = 0.0
    for fn in (forward_form, observer_form, inverse_form):
        form, dt = _timed(fn, model)
        total += dt
        _, dg = _timed(lambda: generate_module(expression_set(form, model.parameters, model.name)))
        print(f"dd2lm {form.name:9s} derive {dt:6.3f} s   generate code {dg:6.3f} s")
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
    """Per-call cost of the bondgraph backend's inverse (generated module) vs pinocchio.rnea."""
    import pinocchio as pin

    from dd2lm_sim.bondgraph.backend import BondGraphArm
    from dd2lm_sim.params import load_params
    from dd2lm_sim.rigid_body import PinocchioArm

    params = load_params()
    backend, arm = BondGraphArm(params), PinocchioArm(params)
    q, v, a = np.array([0.1, 0.2]), np.array([0.3, 0.4]), np.array([1.0, 2.0])
    def per_call(fn, *args, number=20000, repeat=5):
        """Best time per call over ``repeat`` runs (the machine is shared)."""
        return min(timeit.repeat(lambda: fn(*args), number=number, repeat=repeat)) / number

    t_pin = per_call(pin.rnea, arm.model, arm.data, q, v, a)
    t_raw = per_call(backend._rinv.fns.y, [0.1, 0.2, 0.3, 0.4], [1.0, 2.0])
    t_arm = per_call(backend.inverse, q, v, a)
    t_fwd = per_call(backend.forward_voltage, q, v, a)
    print(f"pinocchio.rnea per call {t_pin * 1e6:.2f} us; generated inverse y(x, u) "
          f"{t_raw * 1e6:.2f} us (ratio {t_raw / t_pin:.2f}, aim <= 2); "
          f"BondGraphArm.inverse with numpy in/out {t_arm * 1e6:.2f} us (ratio {t_arm / t_pin:.2f}); "
          f"forward_voltage {t_fwd * 1e6:.2f} us")


if __name__ == "__main__":
    main()
