"""Figures of judged outcomes (:mod:`acrobot.analysis.outcomes`): data in, figure out.

- :func:`plot_outcome_maps`: panels of initial (θp, θa), each cell coloured by the strictest
  criterion its run meets (:func:`~acrobot.analysis.outcomes.outcome_categories`), helicopter
  runs dotted.
- :func:`plot_horizon_curves`: fractions meeting each criterion against the horizon.
- :func:`plot_elbow_travel`: the elbow's travel against the initial θp along a line.

Like :mod:`.plots`: matplotlib only when called, new figures on an Agg canvas outside pyplot,
an optional ``ax``/``axes``, the figure returned; nothing is simulated here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .plots import asked, figure_of, new_figure, panel_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "OUTCOME_COLOURS",
    "OUTCOME_NAMES",
    "plot_elbow_travel",
    "plot_horizon_curves",
    "plot_outcome_maps",
]

#: Colours of the outcome categories 0-4 (diverged, joint 2°, CoM 2°/2 cm, θs 2° only, none).
OUTCOME_COLOURS = ("#7f0000", "#1a9641", "#2c7bb6", "#abd9e9", "0.82")
#: Legend names of the outcome categories 0-4.
OUTCOME_NAMES = (
    "diverged",
    "joint 2° (converged)",
    "CoM 2°/2 cm",
    "θs 2° only (rs free)",
    "none of these",
)


def _axes_grid(fig: Figure, n: int, ncols: int) -> np.ndarray:
    nrows = -(-n // ncols)
    return np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()


def plot_outcome_maps(
    panels: Sequence[tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
    *,
    ncols: int = 3,
    title: str | None = None,
    ax: Axes | Sequence[Axes] | None = None,
    legend: bool | None = None,
) -> Figure:
    """Outcome category maps over initial (θp, θa), helicopter runs marked.

    Parameters
    ----------
    panels : sequence of (title, theta_p, theta_a, categories, helicopter)
        ``theta_p`` (n_p,), ``theta_a`` (n_a,) grid points [deg]; ``categories`` (n_p, n_a)
        ints 0-4 (:data:`OUTCOME_NAMES`); ``helicopter`` (n_p, n_a) bool. The minority is
        marked: black dots on helicopter runs, or white circles on the others where most
        runs helicopter.
    ncols : int
        Panels per row of a new figure.
    title : str, optional
        Figure title (a suptitle: drawn when given).
    ax : Axes or sequence of Axes, optional
        One per panel; default a new figure.
    legend : bool, optional
        The figure-level legend of the categories: default on a new figure only (inside
        the caller's ``ax`` nothing is drawn outside them unless asked).

    Returns
    -------
    Figure
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    own = ax is None
    if own:
        nrows = -(-len(panels) // ncols)
        fig = new_figure(figsize=(3.3 * ncols + 0.4, 3.2 * nrows + 0.9), layout="constrained")
        axes = list(_axes_grid(fig, len(panels), ncols))
    else:
        axes = panel_axes(ax, len(panels))
        fig = figure_of(axes[0])
    cmap = ListedColormap(OUTCOME_COLOURS)
    norm = BoundaryNorm(np.arange(-0.5, 5.0, 1.0), cmap.N)
    for a, (name, thp, tha, cat, heli) in zip(axes, panels, strict=False):
        thp, tha = np.asarray(thp), np.asarray(tha)
        step_p = thp[1] - thp[0] if thp.size > 1 else 360.0
        step_a = tha[1] - tha[0] if tha.size > 1 else 360.0
        xe = np.concatenate([thp - step_p / 2, [thp[-1] + step_p / 2]])
        ye = np.concatenate([tha - step_a / 2, [tha[-1] + step_a / 2]])
        a.pcolormesh(xe, ye, np.asarray(cat).T, cmap=cmap, norm=norm)
        heli = np.asarray(heli, dtype=bool)
        xp, ya = np.meshgrid(thp, tha, indexing="ij")
        ms = max(0.6, min(3.0, 90.0 / max(thp.size, 1)))
        if heli.mean() <= 0.5:
            a.plot(xp[heli], ya[heli], ".", color="k", ms=ms, ls="none")
        else:
            a.plot(xp[~heli], ya[~heli], "o", mfc="w", mec="k", mew=0.3, ms=ms, ls="none")
        a.set_title(name, fontsize=8)
        a.set_xlabel("initial θp [deg]", fontsize=8)
        a.set_ylabel("initial θa [deg]", fontsize=8)
        a.tick_params(labelsize=7)
        a.set_aspect("equal")
    for a in list(axes)[len(panels) :]:
        a.set_visible(False)
    handles: list[Any] = [
        Patch(color=c, label=n) for c, n in zip(OUTCOME_COLOURS, OUTCOME_NAMES, strict=True)
    ]
    handles.append(
        Line2D([], [], marker=".", color="k", ls="none", label="helicopter (elbow swept > 2π)")
    )
    handles.append(
        Line2D(
            [],
            [],
            marker="o",
            mfc="w",
            mec="k",
            ls="none",
            label="no helicopter (panels where most runs helicopter)",
        )
    )
    if asked(legend, own):
        if own:
            fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=7)
        else:
            fig.legend(handles=handles, loc="lower center", ncols=3, fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def plot_horizon_curves(
    horizons: Sequence[float],
    panels: Mapping[str, Mapping[str, Sequence[float]]],
    *,
    dashed: Sequence[str] = ("helicopter",),
    ax: Axes | Sequence[Axes] | None = None,
) -> Figure:
    """Fractions [%] against the horizon, one panel per gain set.

    Parameters
    ----------
    horizons : sequence of float
        Horizons T [s] (x axis).
    panels : mapping of panel title to (mapping of curve label to fractions [%])
        Each curve has one value per horizon.
    dashed : sequence of str
        Curve labels drawn as black dashed lines (the rest as markers and lines).
    ax : Axes or sequence of Axes, optional
        One per panel; default a new figure, two panels per row.

    Returns
    -------
    Figure
    """
    n = len(panels)
    if ax is None:
        cols = min(n, 2)
        rows = -(-n // cols)
        fig = new_figure(figsize=(5.2 * cols, 3.4 * rows + 0.4), layout="constrained")
        axes = list(_axes_grid(fig, n, cols))
    else:
        axes = panel_axes(ax, n)
        fig = figure_of(axes[0])
    hs = list(horizons)
    for a, (name, curves) in zip(axes, panels.items(), strict=False):
        for label, values in curves.items():
            if label not in dashed:
                a.plot(hs, list(values), "o-", label=label)
        for label in dashed:
            if label in curves:
                a.plot(hs, list(curves[label]), "k--", label=label)
        a.set_title(name, fontsize=9)
        a.set_xlabel("horizon T [s]")
        a.set_ylabel("fraction of the grid [%]")
        a.set_ylim(-3, 103)
        a.grid(alpha=0.3)
    for a in list(axes)[n:]:
        a.set_visible(False)
    axes[0].legend(fontsize=7)
    return fig


def plot_elbow_travel(
    lines: Mapping[str, tuple[np.ndarray, np.ndarray]],
    *,
    threshold_deg: float = 60.0,
    ax: Axes | None = None,
) -> Figure:
    """Elbow travel (``max θa − min θa``, in turns) against the initial θp, log scale.

    Parameters
    ----------
    lines : mapping of label to (theta_p [deg], turns)
        One curve each.
    threshold_deg : float
        ``±`` this initial θp is marked (the paper's "θp > 60°" remark).
    ax : Axes, optional
        Default a new 8 x 4 in figure.

    Returns
    -------
    Figure
    """
    if ax is None:
        fig = new_figure(figsize=(8, 4), layout="constrained")
        ax = fig.subplots()
    else:
        fig = figure_of(ax)
    for label, (thp, turns) in lines.items():
        ax.semilogy(thp, np.maximum(turns, 1e-3), ".-", ms=3, lw=0.8, label=label)
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="one turn (helicopter)")
    for s in (-threshold_deg, threshold_deg):
        ax.axvline(s, color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("initial θp [deg] (θa = 0, at rest)")
    ax.set_ylabel("elbow travel max θa − min θa [turns]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return fig
