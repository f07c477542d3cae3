"""Figures of the two joints over time, as the thesis draws them, saved as PNG."""
from __future__ import annotations

from pathlib import Path


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def joint_figure(rows: int = 2, figsize=(8, 6)):
    """A figure with one panel per joint, sharing the time axis."""
    return pyplot().subplots(rows, 1, sharex=True, figsize=figsize)


def save_joint_figure(fig, axes, title: str, path: Path) -> Path:
    """Grid, legend and title on the top panel, time label on the bottom; save and close."""
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time [s]")
    return save(fig, path)


def save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    pyplot().close(fig)
    return path
