"""GIF animation of a simulated run: the two links, the CoM and the equivalent pendulum.

Takes a :class:`~acrobot.simulate.Trajectory` and draws; it never simulates. Frames are the
trajectory's samples nearest to a regular grid of ``speed / fps`` simulated seconds, drawn
with :class:`matplotlib.animation.FuncAnimation` and written by
:class:`matplotlib.animation.PillowWriter`, on an Agg canvas outside pyplot.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import tip_position
from .plots import new_figure

if TYPE_CHECKING:  # pragma: no cover
    from ..simulate import Trajectory

__all__ = ["animate_trajectory", "frame_indices", "MAX_FPS"]

#: GIF frame delays are whole 1/100 s and browsers slow down delays under 2/100 s:
#: faster than 50 frames per second cannot be shown as asked.
MAX_FPS = 50


def frame_indices(t: np.ndarray, fps: float, speed: float = 1.0, max_frames: int = 600):
    """Sample indices to show, and the frame rate that plays them at ``speed``.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s], increasing.
    fps : float
        Frames per second of the animation.
    speed : float
        Simulated seconds per second of animation.
    max_frames : int
        At most this many frames; a longer run is shown with fewer frames per simulated
        second and a correspondingly lower frame rate, so its duration stays the same.

    Returns
    -------
    idx : ndarray of int, shape (m,)
        Indices into ``t`` (nearest sample to each frame time), first and last included.
    fps_out : float
        Frame rate [1/s] that plays ``idx`` at ``speed``.
    """
    t = np.asarray(t, dtype=float)
    duration = float(t[-1] - t[0])
    n = max(int(math.floor(duration * fps / speed + 1e-9)) + 1, 1)
    fps_out = float(fps)
    if n > max_frames:
        n = max_frames
        fps_out = (n - 1) * speed / duration
    times = t[0] + np.linspace(0.0, duration, n) if n > 1 else t[:1]
    idx = np.clip(np.searchsorted(t, times), 0, t.size - 1)
    left = np.clip(idx - 1, 0, t.size - 1)
    idx = np.where(np.abs(t[left] - times) <= np.abs(t[idx] - times), left, idx)
    return idx, fps_out


def _check_animation(path, fps, speed, max_frames) -> Path:
    """:func:`animate_trajectory`'s output arguments checked; the path as a ``Path``."""
    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise ValueError(f"animation must be a .gif file, got {str(path)!r}")
    if not (1 <= int(fps) <= MAX_FPS) or int(fps) != fps:
        raise ValueError(f"fps must be an integer from 1 to {MAX_FPS}, got {fps}")
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed must be positive, got {speed}")
    if int(max_frames) < 1:
        raise ValueError(f"max_frames must be at least 1, got {max_frames}")
    return path


def animate_trajectory(
    traj: Trajectory,
    path: str | Path,
    fps: int = 30,
    speed: float = 1.0,
    max_frames: int = 600,
    *,
    dpi: int = 80,
    trail: float = 1.0,
    title: str | None = None,
) -> Path:
    """Write a GIF of the run.

    Drawn per frame: the passive link (base to elbow) and the active link (elbow to tip),
    the CoM (eq. 10) with the equivalent pendulum from the base to it dashed, the CoM's path
    over the last ``trail`` seconds, an arrow at the tip while a push is active, and the time.

    Parameters
    ----------
    traj : Trajectory
        The run.
    path : str or Path
        Output file, ``.gif``.
    fps : int
        Frames per second, 1 to :data:`MAX_FPS`.
    speed : float
        Playback speed: simulated seconds per second of animation, > 0.
    max_frames : int
        Cap on the number of frames (see :func:`frame_indices`), >= 1.
    dpi : int
        Resolution; the figure is 5 x 5 in (400 x 400 px at 80 dpi).
    trail : float
        Length of the CoM's trace [s]; 0 for none.
    title : str, optional
        Title above the scene.

    Returns
    -------
    Path
        ``path``.
    """
    from matplotlib.animation import FuncAnimation

    path = _check_animation(path, fps, speed, max_frames)

    t = np.asarray(traj.t, dtype=float)
    x = np.asarray(traj.x, dtype=float)
    idx, fps_out = frame_indices(t, fps, speed, int(max_frames))
    pts = tip_position(traj.params, x[:, :2].T)  # (2 points, 2 coords, n): elbow, tip
    elbow, tip = pts[0].T, pts[1].T
    sip = traj.sip
    com = np.column_stack([-sip[:, 1] * np.sin(sip[:, 0]), sip[:, 1] * np.cos(sip[:, 0])])  # (10)
    push = traj.push
    reach = traj.params.lp + traj.params.la
    lim = 1.15 * reach
    n_trail = int(round(trail / (t[1] - t[0]))) if t.size > 1 and trail > 0 else 0

    fig = new_figure(figsize=(5.0, 5.0), dpi=dpi)
    fig.subplots_adjust(left=0.14, right=0.97, bottom=0.11, top=0.93)
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.6, color="0.85")
    (base,) = ax.plot([0.0], [0.0], marker="^", ms=12, color="k", zorder=3)  # passive joint
    if title:
        ax.set_title(title, fontsize="small")
    (links,) = ax.plot(
        [],
        [],
        "-o",
        lw=4,
        ms=7,
        color="C0",
        mfc="C0",
        zorder=2,
        solid_capstyle="round",
        label="links",
    )
    (pendulum,) = ax.plot([], [], "--", lw=1.5, color="C3", label="equivalent pendulum")
    (com_dot,) = ax.plot([], [], "X", ms=10, color="C3", zorder=4, label="CoM")
    (com_trail,) = ax.plot([], [], "-", lw=0.8, color="C3", alpha=0.4)
    clock = ax.text(0.03, 0.96, "", transform=ax.transAxes, va="top", family="monospace")
    arrow = ax.annotate(
        "",
        xy=(0.0, 0.0),
        xytext=(0.0, 0.0),
        visible=False,
        arrowprops={"arrowstyle": "->", "color": "C1", "lw": 2},
    )
    ax.legend(loc="lower right", fontsize="x-small")
    _freeze_static(fig, ax, [base, links, pendulum, com_dot, com_trail, clock, arrow])

    def draw(k: int):
        i = int(idx[k])
        links.set_data([0.0, elbow[i, 0], tip[i, 0]], [0.0, elbow[i, 1], tip[i, 1]])
        pendulum.set_data([0.0, com[i, 0]], [0.0, com[i, 1]])
        com_dot.set_data([com[i, 0]], [com[i, 1]])
        j = max(i - n_trail, 0)
        com_trail.set_data(com[j : i + 1, 0], com[j : i + 1, 1])
        clock.set_text(f"t = {t[i]:6.2f} s")
        fx, fy = (0.0, 0.0) if push is None else push.force(t[i])
        f = math.hypot(fx, fy)
        arrow.set_visible(f > 0)
        if f > 0:  # arrow pointing along the force, its head at the tip
            arrow.xy = (tip[i, 0], tip[i, 1])
            arrow.set_position(
                (tip[i, 0] - 0.25 * reach * fx / f, tip[i, 1] - 0.25 * reach * fy / f)
            )
        return links, pendulum, com_dot, com_trail, clock, arrow

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False, repeat=False)
    anim.save(path, writer=_canvas_writer(fps_out), dpi=fig.dpi)
    return path


def _freeze_static(fig, ax, moving) -> None:
    """Render everything but the ``moving`` artists once, and show that image behind the
    axes instead of redrawing axes, ticks, grid, labels and legend: each frame then draws only
    the moving artists (a full draw of this figure costs ~5x more)."""
    shown = [a.get_visible() for a in moving]
    for a in moving:
        a.set_visible(False)
    fig.canvas.draw()
    background = np.asarray(fig.canvas.buffer_rgba()).copy()  # (height, width, 4), top row first
    for a, v in zip(moving, shown, strict=True):
        a.set_visible(v)
    ax.set_axis_off()  # spines, ticks, grid, axis labels
    ax.patch.set_visible(False)
    ax.title.set_visible(False)
    ax.get_legend().set_visible(False)
    fig.patch.set_visible(False)
    fig.figimage(background, xo=0, yo=0, origin="upper", zorder=-1)


def _canvas_writer(fps: float):
    """A :class:`~matplotlib.animation.PillowWriter` that takes each frame from the canvas
    :class:`~matplotlib.animation.FuncAnimation` has just drawn, instead of drawing the
    figure a second time through ``savefig``, and reduces it to a GIF palette with the fast
    octree quantizer (Pillow's default median cut costs ~40 ms a frame). Together about 3x
    faster than the stock writer."""
    from matplotlib.animation import PillowWriter
    from PIL import Image

    class CanvasPillowWriter(PillowWriter):
        def grab_frame(self, **savefig_kwargs) -> None:
            canvas = self.fig.canvas
            rgba = Image.frombuffer(
                "RGBA",
                canvas.get_width_height(),
                canvas.buffer_rgba(),  # type: ignore[attr-defined]  # an Agg canvas
                "raw",
                "RGBA",
                0,
                1,
            )
            self._frames.append(  # type: ignore[attr-defined]  # PillowWriter's frame list
                rgba.convert("RGB").quantize(
                    colors=255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
                )
            )

    return CanvasPillowWriter(fps=fps)  # type: ignore[arg-type]  # PIL takes a float rate
