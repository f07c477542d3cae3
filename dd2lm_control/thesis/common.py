"""Helpers the chapter modules share: runs under a preset, records, RMS, figures."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from dd2lm_control.thesis.tasks import nominal_model


def rms(x, axis=0) -> np.ndarray:
    return np.sqrt(np.mean(np.square(x), axis=axis))


def specs(scenario: str, preset: str = "thesis", **options):
    """The RunSpecs of ``scenario`` on the nominal model under ``preset`` (ScenarioOptions fields)."""
    from dd2lm_control.experiments import ScenarioOptions, build_runs
    return build_runs(scenario, nominal_model(), ScenarioOptions(preset=preset, **options))


def run_spec(spec, **changes):
    """Run ``spec`` (with dataclass ``changes``) on the nominal model."""
    from dd2lm_control.experiments import run
    return run(replace(spec, **changes) if changes else spec, nominal_model())


def record_of(result, source: str):
    """The run as a recorded :class:`~dd2lm_control.validation.ArmRecord`: measured states,
    applied voltages held over each sample, the reference."""
    from dd2lm_control.validation import ArmRecord
    return ArmRecord(t=result.t, q=result.q_meas, v=result.v_meas, t_u=result.t, u=result.u_applied,
                     t_ref=result.t, q_ref=result.q_ref, v_ref=result.v_ref, a_ref=result.a_ref,
                     source=source)


def roughness(u: np.ndarray) -> np.ndarray:
    """RMS sample-to-sample change of a signal per column, /√2 (white noise: its std)."""
    return rms(np.diff(u, axis=0)) / np.sqrt(2.0)


def plot_joints(path, title: str, t, series, ylabel: str, v_max: float | None = None):
    """One panel per joint: ``series`` is [(label, (N, 2) array, style)]; time from the run's start."""
    if path is None:
        return None
    from dd2lm_control.plotting import joint_figure, save_joint_figure

    fig, axes = joint_figure()
    for j, ax in enumerate(axes):
        for label, data, style in series:
            ax.plot(t, data[:, j], style, lw=0.6 if "measured" in label else 1.0, label=label)
        if v_max is not None:
            for k, s in enumerate((-1, 1)):
                ax.axhline(s * v_max, color="k", lw=0.5, ls=":", label="±v_max" if k == 0 else None)
        ax.set_ylabel(f"link {j + 1} {ylabel}")
    save_joint_figure(fig, axes, title, path)
    return path.name
