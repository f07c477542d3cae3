"""Figures of the joints over time (a panel per joint), as the thesis draws them, saved as PNG.

Every figure of a run has the time in seconds from the run's start on its
x axis, a unit on every axis and a title naming the run.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

TIME_LABEL = "time from the run's start [s]"


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def joint_figure(rows: int = 2, figsize=None):
    """A figure with one panel per joint, sharing the time axis (8 x 6 in for two, 2.6 in
    more for each further joint)."""
    size = figsize if figsize is not None else (8, 6 + 2.6 * max(0, rows - 2))
    fig, axes = pyplot().subplots(rows, 1, sharex=True, figsize=size)
    return fig, np.atleast_1d(axes)


def save_joint_figure(fig, axes, title: str, path: Path, subtitle: str = "") -> Path:
    """Grid, legend and title (and ``subtitle``, the run's configuration) on the top
    panel, time label on the bottom; save and close."""
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[0].set_title(title + (f"\n{wrap(subtitle)}" if subtitle else ""), fontsize=9 if subtitle else 12)
    axes[-1].set_xlabel(TIME_LABEL)
    return save(fig, path)


def joint_panels(path: Path, title: str, ylabel: str, series, subtitle: str = "",
                 limit: float | None = None, t_end: float | None = None) -> Path:
    """One panel per joint of ``series``: (label, t [s], y (N, n), matplotlib keywords).

    ``ylabel`` names the quantity with its unit (``"angle [rad]"``); ``limit``
    draws ±limit lines with a legend entry (the amplifier's ±v_max [V]);
    ``t_end`` [s] ends the time axis (default: the latest sample).
    """
    fig, axes = joint_figure(max(np.shape(y)[1] for _, _, y, _ in series))
    for j, ax in enumerate(axes):
        for label, t, y, style in series:
            ax.plot(t, y[:, j], label=label, **style)
        if limit is not None:
            ax.axhline(limit, color="k", lw=0.6, ls=":", label=f"±v_max = ±{limit:g} V")
            ax.axhline(-limit, color="k", lw=0.6, ls=":")
        ax.set_ylabel(f"link {j + 1} {ylabel}")
    end = t_end if t_end is not None else max(float(np.max(t)) for _, t, _, _ in series)
    axes[-1].set_xlim(0.0, end)
    return save_joint_figure(fig, axes, title, path, subtitle)


def wrap(text: str, width: int = 100) -> str:
    """``text`` broken into lines of at most ``width`` characters at spaces."""
    import textwrap
    return "\n".join(textwrap.wrap(text, width)) or text


def save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    pyplot().close(fig)
    return path
