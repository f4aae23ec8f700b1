"""One basin map per controller, side by side: the figure of ``acrobot compare``.

:func:`plot_compare_basins` takes a :class:`~acrobot.analysis.compare.CompareResult` made on
a grid (:func:`~acrobot.analysis.compare.compare_grid`) and draws, per controller, the grid of
initial angles (θp on x, θa on y, degrees) in the colours of :func:`acrobot.viz.basin.plot_basin`:
a converged cell coloured by its settle time (one colour scale for all panels, 0 to
``t_final``), a cell that did not converge grey, a diverged run dark red, a small black ``x``
on a run that helicoptered and did not diverge (as the table counts them).
Data in, figure out; nothing simulated.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .basin import draw_outcomes, outcome_handles
from .plots import asked, figure_of, new_figure, panel_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..analysis.compare import CompareResult

__all__ = ["plot_compare_basins"]

#: Panels per row of a new figure.
MAX_COLUMNS = 3


def _edges(v: np.ndarray) -> np.ndarray:
    """Cell edges around the grid points (one point: a cell 1° wide)."""
    v = np.asarray(v, dtype=float)
    step = v[1] - v[0] if v.size > 1 else 1.0
    return np.concatenate([v - step / 2, [v[-1] + step / 2]])


def plot_compare_basins(
    result: CompareResult,
    *,
    ax: Axes | Sequence[Axes] | None = None,
    title: bool | None = None,
    legend: bool | None = None,
    colorbar: bool | None = None,
) -> Figure:
    """Draw the basin map of every controller of ``result``.

    Parameters
    ----------
    result : CompareResult
        From :func:`~acrobot.analysis.compare.compare_grid` (``result.grid`` set).
    ax : Axes or sequence of Axes, optional
        One per controller; default a new figure with a panel per controller.
    title, legend, colorbar : bool, optional
        The figure-level suptitle, outcome legend and colour bar; default: drawn on a new
        figure, not into the caller's ``ax`` (where the helper draws inside the given axes
        only) unless asked.

    Returns
    -------
    Figure

    Raises
    ------
    ValueError
        The result has no grid, or not one Axes per controller.
    """
    if result.grid is None:
        raise ValueError("the comparison was not made on a grid: no basin map to draw")
    names = result.names
    k = len(names)
    own = ax is None
    if own:
        cols = min(k, MAX_COLUMNS)
        nrows = -(-k // cols)
        fig = new_figure(figsize=(4.2 * cols + 0.9, 3.9 * nrows + 1.0), layout="constrained")
        grid_axes = list(np.atleast_1d(fig.subplots(nrows, cols, squeeze=False)).ravel())
        for extra in grid_axes[k:]:
            extra.set_visible(False)
        axs = grid_axes[:k]
    else:
        axs = panel_axes(ax, k, "controller")
        fig = figure_of(axs[0])
    p = np.asarray(result.grid["theta_p_deg"], dtype=float)
    a = np.asarray(result.grid["theta_a_deg"], dtype=float)
    xe, ye = _edges(p), _edges(a)
    shape = (p.size, a.size)
    mesh = None
    for a_, name in zip(axs, names, strict=True):
        r = result.rows[name]
        conv = np.asarray(r["converged"], dtype=bool).reshape(shape)
        mesh = draw_outcomes(
            a_, xe, ye, conv, np.asarray(r["diverged"], bool).reshape(shape),
            np.asarray(r["helicopter"], bool).reshape(shape),
            np.asarray(r["settle_time"], float).reshape(shape), result.t_final,
        )  # fmt: skip
        a_.set_title(f"{name}: converged {100 * conv.mean():.1f}%", fontsize="small")
        a_.set_xlim(xe[0], xe[-1])
        a_.set_ylim(ye[0], ye[-1])
        a_.set_aspect("equal" if np.isclose(np.ptp(xe), np.ptp(ye)) else "auto")
        a_.set_xlabel("initial θp [deg]")
        a_.set_ylabel("initial θa [deg]")
    handles = outcome_handles()
    loc = "outside lower center" if own else "lower center"
    if asked(legend, own):
        fig.legend(handles=handles, loc=loc, ncols=3 if k > 1 else 2, fontsize="small")  # type: ignore[call-overload]  # "outside ..." locs are not in the stubs
    if asked(colorbar, own):
        fig.colorbar(mesh, ax=axs, label="settle time [s]", shrink=0.9)  # type: ignore[arg-type]  # mesh is set: k >= 1
    if not asked(title, own):
        return fig
    width = max(40, int(fig.get_figwidth() * 13))
    lines = ("controllers side by side: basins of attraction", result.describe())
    text = "\n".join(textwrap.fill(s, width) for s in lines)
    fig.suptitle(text, fontsize="small")
    return fig
