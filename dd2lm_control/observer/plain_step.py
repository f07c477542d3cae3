"""The observer's per-sample step in plain floats, written out for one observer.

:meth:`dd2lm_control.observer.Observer.update` integrates
E(x̂)·dx̂/dt = χ̇(x̂, u) + T·(y − ŷ) over one sample with u and y held. For a
form with plain functions (``xdot(x, u, l)``, ``outputs(x, u)``) the step is
the same handful of operations every sample, and at 1 kHz the Python calls
and list comprehensions around the two generated functions cost more than
the functions. :func:`plain_step` writes the step out once, for the gain T
(its entries as literals), the fed-back outputs and the integrator, as the
source of one function: per stage one call of each generated function and
the output error and T·e as straight arithmetic, in the order of the loop
it replaces (``sum`` over a row from 0), so the result is the same floats.
"""
from __future__ import annotations

import math
from typing import Callable, Sequence

_INTEGRATORS = ("euler", "rk4")


def plain_step(xdot: Callable, outputs: Callable, index: Sequence[int],
               T_rows: Sequence[Sequence[float]], integrator: str) -> Callable:
    """``step(x, u, y, dt) -> list``: the states after one sample of dt [s] from the states
    ``x`` (a list of floats), the volts ``u`` and the measured outputs ``y`` (the fed-back
    ones, in ``index`` order: ``index[k]`` is y[k]'s row of ``outputs``), with the gain
    rows ``T_rows`` (one per state, one entry per fed-back output) and ``integrator``
    ``euler`` or ``rk4``."""
    if integrator not in _INTEGRATORS:
        raise ValueError(f"integrator '{integrator}' is not one of {', '.join(_INTEGRATORS)}")
    n, m = len(T_rows), len(index)
    if any(len(row) != m for row in T_rows):
        raise ValueError(f"T_rows: each of the {n} rows needs {m} entries, one per fed-back output")
    if not all(math.isfinite(t) for row in T_rows for t in row):
        raise ValueError(f"T_rows = {T_rows}: the gain must be finite")
    xs = [f"x{i}" for i in range(n)]
    lines = ["def step(x, u, y, dt):", f"    {', '.join(xs)}, = x",
             f"    {', '.join(f'y{k}' for k in range(m))}, = y", "    h = 0.5 * dt"]

    def stage(point: list[str], k: str) -> None:
        """Lines evaluating the derivative at the states ``point`` into k0..k(n-1)."""
        pt = f"({', '.join(point)},)"
        lines.append(f"    p = {pt}")
        lines.append("    yh = outputs(p, u)")
        lines.extend(f"    e{j} = y{j} - yh[{index[j]}]" for j in range(m))
        gains = [" + ".join(f"{float(t)!r} * e{j}" for j, t in enumerate(row)) for row in T_rows]
        lines.append(f"    {', '.join(f'{k}{i}' for i in range(n))}, = xdot(p, u, ({', '.join(gains)},))")

    stage(xs, "a")
    if integrator == "euler":
        lines.append(f"    return [{', '.join(f'x{i} + dt * a{i}' for i in range(n))}]")
    else:
        for prev, k, step_name in (("a", "b", "h"), ("b", "c", "h"), ("c", "d", "dt")):
            stage([f"x{i} + {step_name} * {prev}{i}" for i in range(n)], k)
        lines.append("    d6 = dt / 6.0")
        lines.append("    return [" + ", ".join(f"x{i} + d6 * (a{i} + 2.0 * (b{i} + c{i}) + d{i})"
                                              for i in range(n)) + "]")
    namespace = {"xdot": xdot, "outputs": outputs}
    exec(compile("\n".join(lines) + "\n", "<observer plain step>", "exec"), namespace)
    return namespace["step"]
