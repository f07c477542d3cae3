"""Actual against simulated link positions and velocities (figures 4.16-4.24)."""
from __future__ import annotations

from pathlib import Path


def plot_validation(out_dir: str | Path, rec, sims: dict, mode: str) -> list[Path]:
    """``sims`` maps a friction model name to its :class:`~.runs.Simulation`; writes
    ``<mode>_positions.png`` and ``<mode>_velocities.png``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for quantity, unit in (("positions", "rad"), ("velocities", "rad/s")):
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
        for j, ax in enumerate(axes):
            measured = rec.q if quantity == "positions" else rec.v
            ax.plot(rec.t, measured[:, j], color="k", lw=0.8, label="actual")
            if quantity == "positions" and rec.t_ref is not None:
                ax.plot(rec.t_ref, rec.q_ref[:, j], color="0.6", ls="--", lw=0.8, label="set point")
            for k, (friction, sim) in enumerate(sims.items()):
                y = sim.q if quantity == "positions" else sim.v
                ax.plot(sim.t, y[:, j], color=f"C{k}", lw=1, label=f"{friction} friction")
            ax.set_ylabel(f"link {j + 1} [{unit}]")
            ax.grid(alpha=0.3)
        axes[0].legend(loc="best", fontsize=8)
        axes[0].set_title(f"{mode} simulation: actual and simulated link {quantity}")
        axes[1].set_xlabel("time [s]")
        fig.tight_layout()
        path = out / f"{mode}_{quantity}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
