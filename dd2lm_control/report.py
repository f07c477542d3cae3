"""The standard report of a recorded run: plots and a one-page summary.

``run_summary(rec)`` computes the figures of merit; ``write_report(rec, out)``
writes ``positions.png`` (angles and set points), ``velocities.png``
(measured, observed and desired), ``voltages.png`` (applied and, when
recorded, commanded, on one time axis), ``tracking_error.png`` (θd − θ, when
the reference is recorded), optionally ``arm.gif`` (:mod:`.animation`), and
``summary.md`` with the run's configuration, linking them. Every time axis
is seconds from the run's start, from the samples' stamps.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from dd2lm_control.validation.arm_record import ArmRecord


def _timing(t: np.ndarray) -> dict:
    dt = np.diff(t)
    med = float(np.median(dt)) if len(dt) else float("nan")
    return {"samples": int(len(t)), "duration_s": float(t[-1] - t[0]), "rate_hz": 1.0 / med,
            "dt_min_s": float(dt.min()), "dt_max_s": float(dt.max()),
            "gaps": int(np.sum(dt > 3 * med))}


def tracking_error(rec: ArmRecord) -> np.ndarray | None:
    """θd − θ (N, 2) [rad] at the joint-state samples, None without a reference."""
    if rec.t_ref is None:
        return None
    qd, _, _ = rec.reference_at(rec.t)
    return qd - rec.q


def run_summary(rec: ArmRecord, v_max: float) -> dict:
    """Timing, tracking error, velocity, voltage and observer figures per joint (SI units)."""
    out = {"source": rec.source, "configuration": rec.config.title(), "timing": _timing(rec.t),
           "joints": []}
    err = tracking_error(rec)
    u = rec.u
    limits = np.broadcast_to(np.asarray(v_max, float), (rec.q.shape[1],))   # [V] one or per joint
    for j in range(rec.q.shape[1]):
        joint = {"peak_velocity": float(np.max(np.abs(rec.v[:, j]))),
                 "peak_voltage": float(np.max(np.abs(u[:, j]))),
                 "rms_voltage": float(np.sqrt(np.mean(u[:, j] ** 2))),
                 "saturated_fraction": float(np.mean(np.abs(u[:, j]) >= 0.999 * limits[j]))}
        if err is not None:
            e = err[:, j]
            joint.update(rms_error=float(np.sqrt(np.mean(e ** 2))), max_error=float(np.max(np.abs(e))),
                         final_error=float(e[-1]))
        if rec.t_obs is not None:
            v_obs = np.interp(rec.t, rec.t_obs, rec.v_obs[:, j])
            joint["rms_observed_minus_measured_velocity"] = float(np.sqrt(np.mean((v_obs - rec.v[:, j]) ** 2)))
        out["joints"].append(joint)
    return out


def _plots(rec: ArmRecord, out: Path, v_max: float) -> list[Path]:
    from dd2lm_control.plotting import joint_panels

    name = Path(rec.source).name
    if name == "bag":                        # runs/demo-<time>/bag: the run's folder names it
        name = Path(rec.source).resolve().parent.name
    subtitle = rec.config.title()
    thin, line, ref, steps = {"lw": 0.6}, {"lw": 1.0}, {"color": "k", "ls": "--", "lw": 1.0}, {"drawstyle": "steps-post"}
    t_end = float(rec.t[-1])
    panels = {
        "positions": ("angle [rad]", [("measured", rec.t, rec.q, {"color": "C0", **line})]
                      + ([("set point", rec.t_ref, rec.q_ref, ref)] if rec.t_ref is not None else []), None),
        "velocities": ("velocity [rad/s]", [("measured", rec.t, rec.v, {"color": "C7", **thin})]
                       + ([("observed", rec.t_obs, rec.v_obs, {"color": "C1", **line})] if rec.t_obs is not None else [])
                       + ([("desired", rec.t_ref, rec.v_ref, ref)] if rec.t_ref is not None else []), None),
        "voltages": ("voltage [V]", [("applied", rec.t_u, rec.u, {"color": "C3", **line, **steps})]
                     + ([("commanded", rec.t_cmd, rec.u_cmd, {"color": "C0", "ls": ":", **line, **steps})]
                        if rec.t_cmd is not None else []), v_max),
    }
    err = tracking_error(rec)
    if err is not None:
        panels["tracking_error"] = ("error θd − θ [rad]", [("set point − measured", rec.t, err,
                                                            {"color": "C2", **line})], None)
    return [joint_panels(out / f"{key}.png", f"{name}: {key.replace('_', ' ')}", ylabel, series,
                         subtitle, limit, t_end)
            for key, (ylabel, series, limit) in panels.items()]


def _configuration(rec: ArmRecord) -> list[str]:
    """The configuration section of summary.md: the run's title, then each node's own
    parameters (stack) or the run's record (offline)."""
    cfg = rec.config
    if not cfg:
        return ["## Configuration", "", "The bag has no config records.", ""]
    lines = ["## Configuration", "", f"{cfg.title()}.", ""]
    for node, params in cfg.node_settings().items():
        lines += [f"`{node}`: " + ", ".join(f"{k} = {_value(v)}" for k, v in params.items()) + ".", ""]
    if cfg.offline:
        record = {k: v for k, v in cfg.offline.items() if k not in ("arm_overrides",)}
        lines += ["Run record: " + ", ".join(f"{k} = {_value(v)}" for k, v in record.items()) + ".", ""]
        if cfg.offline.get("arm_overrides"):
            lines += ["Arm parameters overridden for the arm only: "
                      + ", ".join(f"{k} = {_value(v)}" for k, v in cfg.offline["arm_overrides"].items()) + ".", ""]
    if cfg.nodes:
        diff = cfg.arm_differences()
        arm = cfg.arm_parameters() or next(iter(cfg.nodes.values()))
        lines += [("The nodes' arm parameters disagree: "
                   + "; ".join(f"{k}: " + ", ".join(f"{n.rsplit('/', 1)[-1]} {_value(v)}" for n, v in by.items())
                               for k, by in diff.items()) + ".")
                  if diff else f"Every node ran with the same arm parameters ({len(arm)} values).", ""]
    for node, changed in cfg.changes.items():
        lines += [f"Changed while running, `{node}`: "
                  + ", ".join(f"{k} {_value(a)} → {_value(b)}" for k, (a, b) in changed.items()) + ".", ""]
    return lines


def _value(v) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) for x in v):
        return "[" + ", ".join(f"{x:g}" for x in v) + "]"
    return json.dumps(v) if isinstance(v, (dict, list)) else str(v)


def _markdown(summary: dict, rec: ArmRecord, files: list[Path]) -> str:
    t = summary["timing"]
    lines = [f"# Run report: {summary['source']}", "",
             f"{t['samples']} joint-state samples over {t['duration_s']:.3f} s at {t['rate_hz']:.1f} Hz "
             f"(intervals {t['dt_min_s'] * 1e3:.3f}-{t['dt_max_s'] * 1e3:.3f} ms, {t['gaps']} gap(s)).", ""]
    rows = [("peak velocity [rad/s]", "peak_velocity", "{:.3f}"), ("peak voltage [V]", "peak_voltage", "{:.2f}"),
            ("RMS voltage [V]", "rms_voltage", "{:.2f}"), ("time at ±v_max", "saturated_fraction", "{:.1%}"),
            ("RMS tracking error [rad]", "rms_error", "{:.4f}"), ("max tracking error [rad]", "max_error", "{:.4f}"),
            ("final error [rad]", "final_error", "{:+.4f}"),
            ("RMS observed − measured velocity [rad/s]", "rms_observed_minus_measured_velocity", "{:.4f}")]
    joints = summary["joints"]
    lines += ["| | " + " | ".join(f"joint {j}" for j in range(1, len(joints) + 1)) + " |",
              "|---|" + "---:|" * len(joints)]
    for label, key, fmt in rows:
        if key in joints[0]:
            lines.append(f"| {label} | " + " | ".join(fmt.format(j[key]) for j in joints) + " |")
    lines += [""] + _configuration(rec)
    lines += [f"![{p.stem}]({p.name})" for p in files] + [""]
    return "\n".join(lines)


def _ticks_markdown(source: str) -> str:
    """summary.md's paragraph on the sample clock's ticks of a stack bag (empty otherwise)."""
    from dd2lm_control.tick_counts import bag_tick_count, tick_lines

    path = Path(source)
    return "\n".join(["", *tick_lines(bag_tick_count(path))]) if path.is_dir() else ""


def write_report(rec: ArmRecord, out_dir: str | Path, v_max: float, animation: bool = False,
                 link_lengths: tuple[float, float] | None = None) -> tuple[dict, list[Path]]:
    """Write the plots (and with ``animation`` the arm's GIF, links ``link_lengths`` [m])
    and ``summary.md`` to ``out_dir``. Returns the summary and the files written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = run_summary(rec, v_max)
    files = _plots(rec, out, v_max)
    if animation:
        from dd2lm_control.animation import animate_arm
        files.append(animate_arm(rec, out / "arm.gif", link_lengths))
    md = out / "summary.md"
    md.write_text(_markdown(summary, rec, files) + _ticks_markdown(rec.source))
    return summary, files + [md]
