"""Plots of an identification: filtered data (figure 4.5) and the identified
model's open-loop simulation against the measurement (figures 4.6-4.11)."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_identification(out_dir: str | Path, segments, prepared, result, sim) -> list[Path]:
    """Write ``joint<N>_<method>_data.png`` and ``..._simulation.png``; return their paths.

    ``segments``/``prepared`` are the raw and filtered segments, ``sim`` a list of
    (q, v) open-loop simulations, one per segment.
    """
    from dd2lm_control.plotting import TIME_LABEL, joint_figure, save

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"joint{result.joint}_{result.method}"
    fig, (ax_u, ax_v) = joint_figure()
    for seg, prep in zip(segments, prepared):
        ax_u.plot(seg.t, seg.u, color="0.7", lw=0.8)
        ax_u.plot(prep.t, prep.u, color="C0", lw=1)
        if seg.v is not None:
            ax_v.plot(seg.t, seg.v, color="0.7", lw=0.8)
        ax_v.plot(prep.t, prep.v, color="C1", lw=1)
        stuck = np.where(prep.stuck, 0.0, np.nan)
        ax_v.plot(prep.t, stuck, color="k", lw=3, solid_capstyle="butt")
    ax_u.set_ylabel("voltage [V]")
    ax_u.set_title(f"Joint {result.joint}: measured (grey) and filtered input, zero where stiction holds")
    ax_v.set_ylabel("velocity [rad/s]")
    ax_v.set_xlabel(TIME_LABEL)
    ax_v.set_title("measured (grey) and filtered velocity; black: held by stiction")
    paths = [save(fig, out / f"{stem}_data.png")]

    fig, (ax_q, ax_v) = joint_figure()
    for k, (seg, (q, v)) in enumerate(zip(segments, sim)):
        ax_q.plot(seg.t, seg.q, color="k", lw=1, label="measured" if k == 0 else None)
        ax_q.plot(seg.t, q, color="C3", lw=1, label=f"{result.method} model" if k == 0 else None)
        if seg.v is not None:
            ax_v.plot(seg.t, seg.v, color="k", lw=0.8)
        ax_v.plot(seg.t, v, color="C3", lw=1)
    ax_q.set_ylabel("angle [rad]")
    ax_q.legend(loc="best")
    friction = "" if result.f1 is None else f", f1 {result.f1:.4g}, f2 {result.f2:.4g} N·m"
    ax_q.set_title(f"Joint {result.joint} open loop: I {result.I:.4g} kg·m², B {result.B:.3g} N·m·s/rad"
                   + friction)
    ax_v.set_ylabel("velocity [rad/s]")
    ax_v.set_xlabel(TIME_LABEL)
    paths.append(save(fig, out / f"{stem}_simulation.png"))
    return paths
