"""An animation of the arm from a recorded run: both links, and the set point as a ghost.

Link 1 turns about the base by θ1, link 2 about the elbow by θ2 relative to
link 1 (so its absolute angle is θ1 + θ2), both measured from the x axis;
the links are drawn with the lengths l1, l2 [m] of the arm parameters. One
frame per 1/fps s of run time (the GIF plays in real time), written with
matplotlib's Pillow writer. The static parts (axes, base, legend) are drawn
once; each frame redraws only the moving artists over them (blitting), and
the writer takes the frame from the canvas as drawn.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

#: seconds of tip path drawn behind the arm
TRAIL_S = 1.0
#: GIF resolution [dots per inch of the 5 × 5.4 in figure]
DPI = 80


def arm_points(q: np.ndarray, l1: float, l2: float) -> np.ndarray:
    """Base, elbow and tip (3, 2) [m] of joint angles q = (θ1, θ2) [rad]."""
    elbow = l1 * np.array([np.cos(q[0]), np.sin(q[0])])
    tip = elbow + l2 * np.array([np.cos(q[0] + q[1]), np.sin(q[0] + q[1])])
    return np.array([[0.0, 0.0], elbow, tip])


def link_lengths(rec, params=None) -> tuple[float, float]:
    """(l1, l2) [m]: those the run's arm was simulated with (the hardware node's recorded
    parameters), else those of ``params`` (default: ``load_params()``)."""
    recorded = rec.config.arm_parameters() if rec.config else {}
    if "arm.l1" in recorded and "arm.l2" in recorded:
        return float(recorded["arm.l1"]), float(recorded["arm.l2"])
    if params is None:
        from dd2lm_sim.params import load_params
        params = load_params()
    return float(params.arm.l1), float(params.arm.l2)


def frame_times(t_end: float, fps: float) -> np.ndarray:
    """Frame times [s] from 0 to ``t_end`` at ``fps`` frames per second of run time."""
    if not (np.isfinite(fps) and 0 < fps <= 100):
        raise ValueError(f"--fps {fps!r} is out of range: must be in (0, 100] frames per second")
    return np.arange(int(np.floor(t_end * fps + 1e-9)) + 1) / fps


def _held(times: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    k = np.clip(np.searchsorted(times, t + 1e-9, side="right") - 1, 0, len(times) - 1)
    return values[k]


def arm_frames(rec, lengths: tuple[float, float], fps: float):
    """(frame times [s], measured arm (n, 3, 2) [m], set-point arm (n, 3, 2) or None): the
    joint state held from the last sample at or before each frame time."""
    l1, l2 = lengths
    times = frame_times(float(rec.t[-1]), fps)
    q = _held(rec.t, rec.q, times)
    arm = np.array([arm_points(x, l1, l2) for x in q])
    ghost = None
    if rec.t_ref is not None:
        ghost = np.array([arm_points(x, l1, l2) for x in _held(rec.t_ref, rec.q_ref, times)])
    return times, arm, ghost


def _blit_writer(fps: float):
    """matplotlib's Pillow writer, each frame taken from the canvas as it stands (the
    moving artists blitted over the background) instead of a whole new ``savefig``."""
    from matplotlib.animation import PillowWriter
    from PIL import Image

    class BlitPillowWriter(PillowWriter):
        def grab_frame(self, **savefig_kwargs):
            canvas = self.fig.canvas
            size = canvas.get_width_height(physical=True)
            frame = Image.frombuffer("RGBA", size, bytes(canvas.buffer_rgba()), "raw", "RGBA", 0, 1)
            self._frames.append(frame.convert("RGB"))
    return BlitPillowWriter(fps=fps)


def animate_arm(rec, path: str | Path, lengths: tuple[float, float] | None = None,
                fps: float = 25.0) -> Path:
    """Write the GIF of ``rec`` (an :class:`~dd2lm_control.validation.ArmRecord`) to ``path``;
    ``lengths`` (l1, l2) [m] default to :func:`link_lengths`."""
    from dd2lm_control.plotting import pyplot, wrap

    l1, l2 = lengths if lengths is not None else link_lengths(rec)
    times, arm, ghost = arm_frames(rec, (l1, l2), fps)
    q = _held(rec.t, rec.q, times)
    reach = 1.1 * (l1 + l2)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 5.4), dpi=DPI)
    ax.set_aspect("equal")
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    name = Path(rec.source).name
    if name == "bag":
        name = Path(rec.source).resolve().parent.name
    title = rec.config.title() if rec.config else ""
    ax.set_title(f"{name}: the arm\n{wrap(title, 70)}", fontsize=8)
    ax.plot([0], [0], "ks", ms=8)
    moving = {"animated": True}
    trail = ax.plot([], [], "-", color="C1", lw=0.8, alpha=0.6, label="tip, last second", **moving)[0]
    links = ax.plot([], [], "o-", color="C0", lw=5, ms=7, mfc="w", label="measured", **moving)[0]
    set_point = (ax.plot([], [], "o--", color="k", alpha=0.55, lw=1.5, ms=4, label="set point (ghost)",
                         **moving)[0] if ghost is not None else None)
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9, **moving)
    ax.legend(loc="lower right", fontsize=8)
    n_trail = max(1, int(round(TRAIL_S * fps)))

    def draw(k):
        links.set_data(arm[k, :, 0], arm[k, :, 1])
        if set_point is not None:
            set_point.set_data(ghost[k, :, 0], ghost[k, :, 1])
        lo = max(0, k - n_trail)
        trail.set_data(arm[lo:k + 1, 2, 0], arm[lo:k + 1, 2, 1])
        clock.set_text(f"t = {times[k]:5.2f} s\nθ1 = {q[k, 0]:+.3f} rad\nθ2 = {q[k, 1]:+.3f} rad")

    fig.tight_layout()
    path = Path(path)
    writer = _blit_writer(fps)
    canvas = fig.canvas
    with writer.saving(fig, path, dpi=DPI):
        canvas.draw()                                    # the static parts, once
        background = canvas.copy_from_bbox(fig.bbox)
        for k in range(len(times)):
            canvas.restore_region(background)
            draw(k)
            for artist in (trail, links, set_point, clock):
                if artist is not None:
                    ax.draw_artist(artist)
            writer.grab_frame()
    plt.close(fig)
    return path
