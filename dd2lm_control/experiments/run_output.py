"""Write a run to a bag with the ROS stack's topics, and plot it like the thesis."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from dd2lm_control import bag, interface
from dd2lm_control.plotting import TIME_LABEL, joint_figure, pyplot, save, save_joint_figure


def write_bag(result, path: Path, config: dict) -> Path:
    """One message per sample on joint_states (measured), observed_joint_states,
    reference, voltage_command and applied_voltage, and the run's config."""
    path = Path(path)
    if path.exists():
        raise ValueError(f"bag {path} already exists; choose another --out directory")
    with bag.BagWriter(path) as w:
        w.write(interface.CONFIG, 0.0, bag.string_msg(json.dumps(config)))
        for k, t in enumerate(result.t):
            t = float(t)
            w.write(interface.JOINT_STATES, t, bag.joint_state_msg(t, result.q_meas[k], result.v_meas[k]))
            if result.q_obs is not None:
                w.write(interface.OBSERVED_JOINT_STATES, t, bag.joint_state_msg(t, result.q_obs[k], result.v_obs[k]))
            w.write(interface.REFERENCE, t, bag.reference_msg(t, result.q_ref[k], result.v_ref[k], result.a_ref[k]))
            w.write(interface.VOLTAGE_COMMAND, t, bag.array_msg(result.u_cmd[k]))
            w.write(interface.APPLIED_VOLTAGE, t, bag.array_msg(result.u_applied[k]))
    return path


def plot_run(result, out_dir: Path, title: str) -> list[Path]:
    """positions.png, velocities.png, voltages.png (applied and commanded) and
    tracking_error.png, as in figures 5.14-5.16 / 6.6-6.7; the run's configuration
    under each title."""
    from dd2lm_control.plotting import joint_panels
    from dd2lm_control.run_config import RunConfig

    out_dir = Path(out_dir)
    subtitle = RunConfig.from_records([summary(result)]).title()
    t, ref = result.t, {"color": "k", "ls": "--", "lw": 1.0}
    line, steps = {"lw": 1.0}, {"drawstyle": "steps-post"}
    observed = result.q_obs is not None
    panels = [
        ("positions", "angle [rad]", [("set point", t, result.q_ref, ref), ("actual", t, result.q, {"color": "C0", **line})]
         + ([("observed", t, result.q_obs, {"color": "C1", **line})] if observed else []), None),
        ("velocities", "velocity [rad/s]", [("measured", t, result.v_meas, {"color": "C7", "lw": 0.6}),
                                             ("actual", t, result.v, {"color": "C0", **line}),
                                             ("desired", t, result.v_ref, ref)]
         + ([("observed", t, result.v_obs, {"color": "C1", **line})] if observed else []), None),
        ("voltages", "voltage [V]", [("applied", t, result.u_applied, {"color": "C3", **line, **steps}),
                                     ("commanded", t, result.u_cmd, {"color": "C0", "ls": ":", **line, **steps})],
         result.v_max),
        ("tracking_error", "error θd − θ [rad]", [("set point − actual", t, result.q_ref - result.q,
                                                   {"color": "C2", **line})], None),
    ]
    return [joint_panels(out_dir / f"{name}.png", f"{title}: {name.replace('_', ' ')}", ylabel, series,
                         subtitle, limit, float(t[-1]))
            for name, ylabel, series, limit in panels]


def plot_comparison(results, out_dir: Path, title: str) -> Path:
    """Position error of every run of a scenario on one figure (§6.4.3, figures 5.5-5.7)."""
    fig, axes = joint_figure()
    for r in results:
        for j, ax in enumerate(axes):
            ax.plot(r.t, r.q_ref[:, j] - r.q[:, j], lw=1.0, label=r.spec.label)
    for j, ax in enumerate(axes):
        ax.set_ylabel(f"link {j + 1} error [rad]")
    return save_joint_figure(fig, axes, f"{title}: position error θd − θ", Path(out_dir) / "comparison.png")


def plot_observer(results, out_dir: Path, title: str) -> Path:
    """Observed against actual outputs for each pole set (figures 5.5-5.7)."""
    fig, axes = pyplot().subplots(len(results), 2, sharex=True, figsize=(9, 2.6 * len(results)), squeeze=False)
    fig.suptitle(f"{title}: observed (colour) against actual (black) outputs")
    for row, r in zip(axes, results):
        row[0].plot(r.t, r.q, "k-", lw=0.8)
        row[0].plot(r.t, r.q_obs, lw=1.0)
        row[0].set_ylabel(f"{r.spec.label}\nangle [rad]", fontsize=8)
        row[1].plot(r.t, r.v, "k-", lw=0.8)
        row[1].plot(r.t, r.v_obs, lw=1.0)
        row[1].set_ylabel("velocity [rad/s]", fontsize=8)
        for ax in row:
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel(TIME_LABEL)
    return save(fig, Path(out_dir) / "observer.png")


def summary(result) -> dict:
    """The run's configuration, for the bag's config topic and the metrics file."""
    s = result.spec
    out = {"label": s.label, "profile": s.profile.name, "controller": s.controller.describe(),
           "feedback": s.feedback, "arm": {"kind": s.arm.kind, "friction": s.arm.friction,
                                            "noise_q": list(s.arm.noise.q), "noise_v": list(s.arm.noise.v),
                                            "noise_start": s.arm.noise.start},
           "rate_hz": s.rate, "q0": list(s.q0), "v0": list(s.v0), "seed": s.seed,
           "velocity_filter_hz": s.velocity_filter_hz, "differentiate": list(s.differentiate),
           "observer_filter_hz": s.observer_filter_hz, "observer_voltage": s.observer_voltage}
    model_file = getattr(getattr(s.controller, "model", None), "model_file", None)
    if model_file is not None:
        out["model_file"] = str(model_file)
    if s.link is not None:
        out["link"] = {"modules": list(s.link.modules), "max_rate_hz": s.link.max_rate,
                       "delay_s": s.link.delay}
    if s.overrides:
        out["arm_overrides"] = dict(s.overrides)
    if result.observer_gain is not None:
        g = result.observer_gain
        out["observer"] = {**{k: v for k, v in s.observer.items() if k != "form"},
                           "form": _form_name(s.observer.get("form", "bondgraph")),
                           "poles": np.real(g.requested).tolist(),
                           "achieved_poles": np.real(g.achieved).tolist(),
                           "q0": list(s.observer_q0 or s.q0), "v0": list(s.observer_v0 or s.v0)}
        out["observer"]["outputs"] = list(g.outputs)
    return out


def _form_name(form) -> str:
    return form if isinstance(form, str) else type(form).__name__
