"""The standard report of a recorded run: plots and a one-page summary.

``run_summary(rec)`` computes the figures of merit; ``write_report(rec, out)``
writes ``positions.png`` (angles and set points), ``velocities.png``
(measured and observed), ``voltages.png`` (applied, and commanded when
recorded) and ``summary.md`` linking them.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from dd2lm_control.validation.arm_record import ArmRecord


def _timing(t: np.ndarray) -> dict:
    dt = np.diff(t)
    med = float(np.median(dt)) if len(dt) else float("nan")
    return {"samples": int(len(t)), "duration_s": float(t[-1] - t[0]), "rate_hz": 1.0 / med,
            "dt_min_s": float(dt.min()), "dt_max_s": float(dt.max()),
            "gaps": int(np.sum(dt > 3 * med))}


def run_summary(rec: ArmRecord, v_max: float) -> dict:
    """Timing, tracking error, velocity, voltage and observer figures per joint (SI units)."""
    out = {"source": rec.source, "timing": _timing(rec.t), "joints": []}
    qd = None
    if rec.t_ref is not None:
        qd, _, _ = rec.reference_at(rec.t)
    u = rec.u
    for j in range(2):
        joint = {"peak_velocity": float(np.max(np.abs(rec.v[:, j]))),
                 "peak_voltage": float(np.max(np.abs(u[:, j]))),
                 "rms_voltage": float(np.sqrt(np.mean(u[:, j] ** 2))),
                 "saturated_fraction": float(np.mean(np.abs(u[:, j]) >= 0.999 * v_max))}
        if qd is not None:
            e = qd[:, j] - rec.q[:, j]
            joint.update(rms_error=float(np.sqrt(np.mean(e ** 2))), max_error=float(np.max(np.abs(e))),
                         final_error=float(e[-1]))
        if rec.t_obs is not None:
            v_obs = np.interp(rec.t, rec.t_obs, rec.v_obs[:, j])
            joint["rms_observed_minus_measured_velocity"] = float(np.sqrt(np.mean((v_obs - rec.v[:, j]) ** 2)))
        out["joints"].append(joint)
    return out


def _plots(rec: ArmRecord, out: Path, v_max: float, command) -> list[Path]:
    from dd2lm_control.plotting import joint_figure, save_joint_figure

    panels = {
        "positions": ("angle [rad]", [("actual", rec.t, rec.q, "C0-", 1.0)]
                      + ([("set point", rec.t_ref, rec.q_ref, "k--", 1.0)] if rec.t_ref is not None else [])),
        "velocities": ("velocity [rad/s]", [("measured", rec.t, rec.v, "C7-", 0.6)]
                       + ([("observed", rec.t_obs, rec.v_obs, "C1-", 1.0)] if rec.t_obs is not None else [])
                       + ([("desired", rec.t_ref, rec.v_ref, "k--", 1.0)] if rec.t_ref is not None else [])),
        "voltages": ("voltage [V]", [("applied", rec.t_u, rec.u, "C3-", 1.0)]
                     + ([("commanded", command[0], command[1], "C0:", 1.0)] if command is not None else [])),
    }
    paths = []
    for name, (ylabel, series) in panels.items():
        fig, axes = joint_figure()
        for j, ax in enumerate(axes):
            for label, t, y, style, lw in series:
                ax.plot(t, y[:, j], style, lw=lw, label=label)
            if name == "voltages":
                for s in (-1, 1):
                    ax.axhline(s * v_max, color="k", lw=0.5, ls=":")
            ax.set_ylabel(f"link {j + 1} {ylabel}")
        paths.append(save_joint_figure(fig, axes, f"{Path(rec.source).name}: {name}", out / f"{name}.png"))
    return paths


def _markdown(summary: dict, config: dict, plots: list[Path]) -> str:
    t = summary["timing"]
    lines = [f"# Run report: {summary['source']}", "",
             f"{t['samples']} joint-state samples over {t['duration_s']:.3f} s at {t['rate_hz']:.1f} Hz "
             f"(intervals {t['dt_min_s'] * 1e3:.3f}-{t['dt_max_s'] * 1e3:.3f} ms, {t['gaps']} gap(s)).", ""]
    if config:
        c = config.get("controller")
        name = c.get("controller") if isinstance(c, dict) else c
        bits = [f"controller {name}" if name else None,
                f"profile {config['profile']}" if "profile" in config else None,
                f"feedback {config['feedback']}" if "feedback" in config else None]
        lines += ["Configuration: " + ", ".join(b for b in bits if b) + ".", ""]
    rows = [("peak velocity [rad/s]", "peak_velocity", "{:.3f}"), ("peak voltage [V]", "peak_voltage", "{:.2f}"),
            ("RMS voltage [V]", "rms_voltage", "{:.2f}"), ("time at ±v_max", "saturated_fraction", "{:.1%}"),
            ("RMS tracking error [rad]", "rms_error", "{:.4f}"), ("max tracking error [rad]", "max_error", "{:.4f}"),
            ("final error [rad]", "final_error", "{:+.4f}"),
            ("RMS observed − measured velocity [rad/s]", "rms_observed_minus_measured_velocity", "{:.4f}")]
    lines += ["| | joint 1 | joint 2 |", "|---|---:|---:|"]
    for label, key, fmt in rows:
        j1, j2 = summary["joints"]
        if key in j1:
            lines.append(f"| {label} | {fmt.format(j1[key])} | {fmt.format(j2[key])} |")
    lines += [""] + [f"![{p.stem}]({p.name})" for p in plots] + [""]
    return "\n".join(lines)


def _ticks_markdown(source: str) -> str:
    """summary.md's paragraph on the sample clock's ticks of a stack bag (empty otherwise)."""
    from dd2lm_control.tick_counts import bag_tick_count, tick_lines

    path = Path(source)
    return "\n".join(["", *tick_lines(bag_tick_count(path))]) if path.is_dir() else ""


def write_report(rec: ArmRecord, out_dir: str | Path, v_max: float, command=None) -> tuple[dict, list[Path]]:
    """Write the plots and ``summary.md`` to ``out_dir``; ``command`` is (t, u) of
    voltage_command when recorded. Returns the summary and the files written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = run_summary(rec, v_max)
    plots = _plots(rec, out, v_max, command)
    md = out / "summary.md"
    md.write_text(_markdown(summary, rec.config or {}, plots) + _ticks_markdown(rec.source))
    return summary, plots + [md]
