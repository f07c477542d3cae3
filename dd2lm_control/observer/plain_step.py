"""The observer's per-sample step in plain floats, written out for one observer.

:meth:`dd2lm_control.observer.Observer.update` integrates
E(x̂)·dx̂/dt = χ̇(x̂, u) + T·(y − ŷ) over one sample with u and y held. For a
form with generated plain-float functions the step is the same handful of
operations every sample, and at 1 kHz the Python calls and list
comprehensions around the two generated functions cost more than the
functions. :func:`plain_step` writes the step out once, for the gain T (its
entries as literals), the fed-back outputs and the integrator, as the source
of one function: per stage one call of each generated function and the output
error and T·e as straight arithmetic, in the order of the generic loop
(``Observer.derivative``), so the result is the same floats.
"""
from __future__ import annotations

import math
from typing import Callable, Sequence

_INTEGRATORS = ("euler", "rk4")


def plain_step(xdot: Callable, outputs: Callable, index: Sequence[int],
               T_rows: Sequence[Sequence[float]], integrator: str, n_inputs: int,
               motor_input: Callable | None = None) -> Callable:
    """``step(x, u, y, dt) -> list``: the states after one sample of dt [s].

    ``x``: the states (a list of floats); ``u``: the ``n_inputs`` volts; ``y``:
    the measured fed-back outputs. The generated functions take the states and
    one input tuple (the volts, then one observer input per state):
    ``xdot(x, w)`` is ẋ, ``outputs(x, w)`` every output, evaluated with the
    observer inputs 0; y[k] is row ``index[k]`` of ``outputs``. ``T_rows``: the
    gain, one row per state, one entry per fed-back output. ``motor_input(x,
    u)``, if given, is the volts ``xdot`` sees at the states x (the smooth
    friction law's correction). ``integrator``: ``euler`` or ``rk4``.
    """
    if integrator not in _INTEGRATORS:
        raise ValueError(f"integrator '{integrator}' is not one of {', '.join(_INTEGRATORS)}")
    n, m = len(T_rows), len(index)
    if any(len(row) != m for row in T_rows):
        raise ValueError(f"T_rows: each of the {n} rows needs {m} entries, one per fed-back output")
    if not all(math.isfinite(t) for row in T_rows for t in row):
        raise ValueError(f"T_rows = {T_rows}: the gain must be finite")
    us = [f"u{i}" for i in range(n_inputs)]
    lines = ["def step(x, u, y, dt):",
             f"    {', '.join(f'x{i}' for i in range(n))}, = x",
             f"    {', '.join(f'y{k}' for k in range(m))}, = y",
             f"    {', '.join(us)}, = u",
             f"    w0 = ({', '.join(us + ['0.0'] * n)},)",
             "    h = 0.5 * dt"]

    def stage(point: list[str], k: str) -> None:
        """Lines evaluating the derivative at the states ``point`` into k0..k(n-1)."""
        lines.append(f"    p = ({', '.join(point)},)")
        lines.append("    yh = outputs(p, w0)")
        lines.extend(f"    e{j} = y{j} - yh[{index[j]}]" for j in range(m))
        gains = [" + ".join(f"{float(t)!r} * e{j}" for j, t in enumerate(row)) for row in T_rows]
        volts = ", ".join(us)
        if motor_input is not None:
            volts = ", ".join(f"v{i}" for i in range(n_inputs))
            lines.append(f"    {volts}, = motor_input(p, u)")
        lines.append(f"    {', '.join(f'{k}{i}' for i in range(n))}, = xdot(p, ({volts}, {', '.join(gains)}))")

    stage([f"x{i}" for i in range(n)], "a")
    if integrator == "euler":
        lines.append(f"    return [{', '.join(f'x{i} + dt * a{i}' for i in range(n))}]")
    else:
        for prev, k, size in (("a", "b", "h"), ("b", "c", "h"), ("c", "d", "dt")):
            stage([f"x{i} + {size} * {prev}{i}" for i in range(n)], k)
        lines.append("    d6 = dt / 6.0")
        lines.append("    return [" + ", ".join(f"x{i} + d6 * (a{i} + 2.0 * (b{i} + c{i}) + d{i})"
                                              for i in range(n)) + "]")
    namespace = {"xdot": xdot, "outputs": outputs, "motor_input": motor_input}
    exec(compile("\n".join(lines) + "\n", "<observer plain step>", "exec"), namespace)
    return namespace["step"]
