"""Actual against simulated link positions and velocities (figures 4.16-4.24)."""
from __future__ import annotations

from pathlib import Path


def plot_validation(out_dir: str | Path, rec, sims: dict, mode: str) -> list[Path]:
    """``sims`` maps a friction model name to its :class:`~.runs.Simulation`; writes
    ``<mode>_positions.png`` and ``<mode>_velocities.png``."""
    from dd2lm_control.plotting import joint_figure, save_joint_figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for quantity, unit in (("positions", "rad"), ("velocities", "rad/s")):
        fig, axes = joint_figure()
        for j, ax in enumerate(axes):
            measured = rec.q if quantity == "positions" else rec.v
            ax.plot(rec.t, measured[:, j], color="k", lw=0.8, label="actual")
            if quantity == "positions" and rec.t_ref is not None:
                ax.plot(rec.t_ref, rec.q_ref[:, j], color="0.6", ls="--", lw=0.8, label="set point")
            for k, (friction, sim) in enumerate(sims.items()):
                y = sim.q if quantity == "positions" else sim.v
                ax.plot(sim.t, y[:, j], color=f"C{k}", lw=1, label=f"{friction} friction")
            ax.set_ylabel(f"link {j + 1} [{unit}]")
        paths.append(save_joint_figure(fig, axes, f"{mode} simulation: actual and simulated link {quantity}",
                                       out / f"{mode}_{quantity}.png", rec.config.title()))
    return paths
