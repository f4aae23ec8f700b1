"""Time-history figures of a simulated run, in the style of the paper's Figs. 3 and 4.

Plotting functions take data (a :class:`~acrobot.simulate.Trajectory`) and optional axes,
draw, and return the figure; they never simulate. New figures live on matplotlib's Agg
canvas and are not registered with pyplot: no display is needed, the global backend is
left alone (so this is also safe inside a notebook), and nothing leaks when the caller drops
the figure. matplotlib is imported only when a function is called.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, cast

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..simulate import Trajectory

__all__ = [
    "new_figure",
    "plot_trajectory",
    "shade_push",
    "wrapped_deg",
    "fit_title",
    "panel_axes",
    "asked",
]

#: Number of stacked panels drawn by :func:`plot_trajectory`.
N_PANELS = 4


def figure_of(ax: Axes) -> Figure:
    """The figure ``ax`` is drawn on (typed: Matplotlib types ``Axes.figure`` as a figure or
    a subfigure)."""
    return cast("Figure", ax.figure)


def asked(flag: bool | None, own: bool) -> bool:
    """Whether to draw a figure-level element (a suptitle, a figure legend, a colour bar
    outside the panels): ``flag`` if the caller said, else only on a figure of the helper's
    own (``own``: no ``ax`` was given). The one rule of every ``plot_*`` helper: given the
    caller's axes, it draws inside them and nowhere else unless asked."""
    return own if flag is None else bool(flag)


def panel_axes(ax: Any, n: int, what: str = "panel") -> list[Axes]:
    """The caller's ``ax`` (one Axes, or a sequence or array of them) as a list of ``n``
    Axes; ValueError naming ``what`` if it does not hold ``n``."""
    axes = [ax] if not isinstance(ax, Sequence | np.ndarray) else list(np.ravel(ax))
    if len(axes) != n:
        raise ValueError(f"ax must hold one Axes per {what} ({n}), got {len(axes)}")
    return axes


def new_figure(**kwargs: Any) -> Figure:
    """A :class:`matplotlib.figure.Figure` on an Agg canvas, outside pyplot.

    Parameters
    ----------
    **kwargs
        Passed to :class:`~matplotlib.figure.Figure` (``figsize`` [in], ``dpi``, ...).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def wrapped_deg(a: np.ndarray) -> tuple[np.ndarray, float]:
    """Angles ``a`` [rad], shape (n,), wrapped to (-180, 180] [deg] with NaN where they wrap
    (so that a line is not drawn across the panel), and the net turns ``(a[-1] - a[0]) /
    2π`` of the unwrapped angle."""
    from ..conventions import wrap_angle

    a = np.asarray(a, dtype=float)
    w = np.degrees(np.where(np.abs(a) <= np.pi, a, wrap_angle(a)))  # exact where in range
    jump = np.abs(np.diff(w)) > 180.0
    out = w.copy()
    if jump.any():
        out = np.insert(w, np.flatnonzero(jump) + 1, np.nan)
    turns = float((a[-1] - a[0]) / (2.0 * np.pi)) if a.size else 0.0
    return out, turns


def _with_breaks(t: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``t`` with NaN inserted where :func:`wrapped_deg` of ``a`` inserts its breaks."""
    from ..conventions import wrap_angle

    a = np.asarray(a, dtype=float)
    w = np.degrees(np.where(np.abs(a) <= np.pi, a, wrap_angle(a)))
    jump = np.abs(np.diff(w)) > 180.0
    return np.insert(np.asarray(t, float), np.flatnonzero(jump) + 1, np.nan)


def fit_title(fig: Figure, title: str, fontsize: str = "medium") -> None:
    """``fig.suptitle(title)`` broken into lines that fit the figure's width (a long label,
    e.g. a design file's path and its controller, is never clipped at the sides)."""
    import textwrap

    width_in = fig.get_figwidth()
    chars = max(20, int(width_in * 72 / 7.0))  # about 7 pt per character at "medium"
    fig.suptitle(textwrap.fill(title, chars), fontsize=fontsize)


def shade_push(ax: Axes, traj: Trajectory, label: str | None = None) -> None:
    """Shade the push window ``[t_start, t_end)`` of ``traj`` on ``ax`` (nothing if no push)."""
    push = traj.push
    if push is None:
        return
    ax.axvspan(push.t_start, push.t_end, color="0.88", zorder=0, lw=0, label=label)


def plot_trajectory(
    traj: Trajectory,
    *,
    ax: Sequence[Axes] | None = None,
    title: str | None = None,
) -> Figure:
    """Stacked time histories of a run, sharing the time axis.

    Panels, top to bottom: joint angles ``θp, θa`` [deg] (wrapped to ±180° when a run winds,
    its net turns in the legend); CoM angle ``θs`` [deg] (wrapped likewise); CoM
    radius ``rs`` [m] with its upright value dashed; elbow torque ``τa`` [N m] (drawn as
    held over each step, with the torque limit dashed when there is one). The push window,
    if any, is shaded on every panel.

    Parameters
    ----------
    traj : Trajectory
        The run (``t`` (n,), ``x`` (n, 4), ``u`` (n,)); a RealAIGym record
        (:class:`acrobot.analysis.realaigym.Trajectory`) converts with
        ``record.to_run(params)`` (it draws the CoM of a plant).
    ax : sequence of 4 Axes, optional
        Draw into these, top to bottom; default a new figure, 8 x 9 in.
    title : str, optional
        Figure title (a suptitle: drawn when given).

    Returns
    -------
    Figure

    Raises
    ------
    TypeError
        ``traj`` is not a simulated run (a RealAIGym record: the message says how to convert).
    """
    if not hasattr(traj, "sip"):
        raise TypeError(
            f"plot_trajectory draws a simulated run (acrobot.simulate.Trajectory), got "
            f"{type(traj).__name__}: a RealAIGym record converts with record.to_run(params)"
        )
    if ax is not None:
        axes = panel_axes(ax, N_PANELS)
        fig = figure_of(axes[0])
    else:
        fig = new_figure(figsize=(8.0, 9.0), layout="constrained")
        axes = list(fig.subplots(N_PANELS, 1, sharex=True))
    t = np.asarray(traj.t)
    x = np.asarray(traj.x)
    sip = traj.sip
    ths = np.degrees(np.unwrap(sip[:, 0]))  # continuous through ±180°
    push = traj.push
    push_label = None if push is None else f"push ({push.fx:g}, {push.fy:g}) N"

    a = axes[0]
    shade_push(a, traj, push_label)
    wound = False
    for k, name in ((0, "θp (passive)"), (1, "θa (active)")):
        w, turns = wrapped_deg(x[:, k])
        wound |= np.nanmax(np.abs(np.degrees(x[:, k]))) > 180.0
        label = name + (f", net {turns:+.0f} turns" if abs(turns) >= 0.5 else "")
        a.plot(_with_breaks(t, x[:, k]), w, label=label)
    a.axhline(0.0, color="0.5", lw=0.6)
    a.set_ylabel("joint angle [deg]" + (", wrapped" if wound else ""))
    if wound:
        a.set_ylim(-190.0, 190.0)
        a.set_yticks([-180, -90, 0, 90, 180])
    a.legend(loc="upper right", fontsize="small")

    a = axes[1]
    shade_push(a, traj)
    if np.nanmax(np.abs(ths)) > 180.0:  # winds: wrapped, so that the panel keeps its detail
        w, _ = wrapped_deg(sip[:, 0])
        a.plot(_with_breaks(t, sip[:, 0]), w, color="C2")
        a.set_ylim(-190.0, 190.0)
        a.set_yticks([-180, -90, 0, 90, 180])
        a.set_ylabel("θs [deg], wrapped")
    else:
        a.plot(t, ths, color="C2")
        a.set_ylabel("θs [deg]")
    a.axhline(0.0, color="0.5", lw=0.6)

    a = axes[2]
    shade_push(a, traj)
    a.plot(t, sip[:, 1], color="C3")
    a.axhline(traj.params.r_upright, color="0.4", lw=0.8, ls="--", label="rs at upright")
    a.set_ylabel("rs [m]")
    a.legend(loc="upper right", fontsize="small")

    a = axes[3]
    shade_push(a, traj)
    held = traj.info.get("method") == "rk4" and traj.info.get("zoh", False)  # zero-order hold
    a.plot(t, traj.u, color="C4", drawstyle="steps-post" if held else "default")
    lim = traj.info.get("torque_limit")
    if lim is not None:
        for s in (-1.0, 1.0):
            a.axhline(s * lim, color="0.4", lw=0.8, ls="--")
    a.axhline(0.0, color="0.5", lw=0.6)
    a.set_ylabel("τa [N m]")
    a.set_xlabel("time [s]")

    for a in axes:
        a.set_xlim(t[0], t[-1])
        a.grid(True, lw=0.3, alpha=0.6)
    if title:
        fit_title(fig, title)
    return fig
