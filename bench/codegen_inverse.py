"""Generated DD2lm inverse model per call against pinocchio.rnea, and code-generation time.

Run: ``python -m bench.codegen_inverse``. Prints

- the time to derive the forward, observer and inverse forms from
  config/models/dd2lm.yaml and generate and cache their modules (cold cache,
  target < 5 s), and to load them again from the cache in a fresh process;
- the generated inverse model ``y(x, u)`` per call (tuple and numpy inputs)
  against ``pinocchio.rnea`` per call from Python, and the ratio (target <= 2);
- the generated forward ``xdot(x, u)`` against solving E(x)·ẋ = rhs with
  ``numpy.linalg.solve`` on the generated E and rhs, and the generated
  observer ``xdot`` (plain floats) against the same form evaluated by
  ``sympy.lambdify`` (numpy, E⁻¹·rhs by ``numpy.linalg.solve``: the tests'
  oracle, test/support/lambdified.py), after checking they agree.
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

FORMS = ("forward", "observer", "inverse")


def per_call(fn, number=20000, repeat=7) -> float:
    """Best time per call [s] over ``repeat`` runs of ``number`` calls."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def generation_times(directory: Path) -> tuple[float, float]:
    """(cold derive + generate + cache of FORMS [s], warm load of FORMS in a fresh process [s])."""
    from dd2lm_sim.bondgraph.numeric import generated_form_module

    start = time.perf_counter()
    for form in FORMS:
        generated_form_module(form, directory=directory)
    cold = time.perf_counter() - start
    script = (f"import time; t = time.perf_counter()\n"
              f"from dd2lm_sim.bondgraph.numeric import generated_form_module\n"
              f"from pathlib import Path\n"
              f"for f in {FORMS!r}: generated_form_module(f, directory=Path({str(directory)!r}))\n"
              f"import sys; assert 'sympy' not in sys.modules\n"
              f"print(time.perf_counter() - t)")
    warm = float(subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                                check=True).stdout)
    return cold, warm


def main() -> None:
    import pinocchio as pin

    from dd2lm_sim.bondgraph.numeric import load_form
    from dd2lm_sim.params import load_params
    from dd2lm_sim.rigid_body import PinocchioArm

    with tempfile.TemporaryDirectory() as tmp:
        cold, warm = generation_times(Path(tmp))
        params = load_params()
        inverse = load_form("inverse", params, directory=Path(tmp)).fns.y
        forward = load_form("forward", params, directory=Path(tmp)).fns
        observer = load_form("observer", params, directory=Path(tmp)).fns
    print(f"derive + generate + cache forward/observer/inverse: {cold:.2f} s (target < 5 s)")
    print(f"load the three cached modules in a fresh process:   {warm * 1e3:.1f} ms (no sympy imported)")

    arm = PinocchioArm(params)
    model, data = arm.model, arm.data
    q, v, a = np.array([0.3, -0.7]), np.array([1.2, -0.4]), np.array([3.0, -2.0])
    x_tuple, a_tuple = tuple(q.tolist() + v.tolist()), tuple(a.tolist())
    x_array = np.concatenate([q, v])
    np.testing.assert_allclose(inverse(x_tuple, a_tuple)[0] - params.friction.b1 * v[0],
                               pin.rnea(model, data, q, v, a)[0], rtol=1e-9)
    t_rnea = per_call(lambda: pin.rnea(model, data, q, v, a))
    t_tuple = per_call(lambda: inverse(x_tuple, a_tuple))
    t_array = per_call(lambda: inverse(x_array, a))
    print(f"pinocchio.rnea per call:                    {t_rnea * 1e6:.3f} us")
    print(f"generated inverse y(x, u), tuple inputs:    {t_tuple * 1e6:.3f} us  ratio {t_tuple / t_rnea:.2f}")
    print(f"generated inverse y(x, u), numpy inputs:    {t_array * 1e6:.3f} us  ratio {t_array / t_rnea:.2f}"
          f" (target <= 2)")

    x, u = (0.4, -0.2, 0.3, 1.1), (5.0, -2.0)
    t_xdot = per_call(lambda: forward.xdot(x, u))
    t_solve = per_call(lambda: np.linalg.solve(np.array(forward.E(x)), np.array(forward.rhs(x, u))))
    print(f"generated forward xdot(x, u) per call:      {t_xdot * 1e6:.3f} us  "
          f"(E, rhs + numpy.linalg.solve: {t_solve * 1e6:.3f} us, ratio {t_xdot / t_solve:.2f})")

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "test" / "support"))
    from lambdified import lambdify

    from dd2lm_sim.bondgraph import bind_parameters, load_model
    from dd2lm_sim.bondgraph.forms import model_form
    form = model_form("observer")
    compiled = lambdify(form)
    oracle = compiled.bind(compiled.params(bind_parameters(load_model(), params)))
    l_obs = (0.1, -0.2, 0.3, -0.4)
    ul = tuple(u) + l_obs
    x_np, ul_np = np.array(x), np.array(ul)
    np.testing.assert_allclose(observer.xdot(x, ul), oracle.xdot(x_np, ul_np), rtol=1e-9)
    t_gen = per_call(lambda: observer.xdot(x, ul))
    t_lam = per_call(lambda: oracle.xdot(x_np, ul_np), number=2000)
    print(f"generated observer xdot per call:           {t_gen * 1e6:.3f} us  "
          f"(sympy.lambdify, numpy E and rhs + solve: {t_lam * 1e6:.1f} us, ratio {t_gen / t_lam:.3f})")

if __name__ == "__main__":
    main()
