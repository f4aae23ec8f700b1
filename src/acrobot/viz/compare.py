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
from .plots import new_figure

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


def plot_compare_basins(result: CompareResult, axes: Sequence[Axes] | None = None) -> Figure:
    """Draw the basin map of every controller of ``result``.

    Parameters
    ----------
    result : CompareResult
        From :func:`~acrobot.analysis.compare.compare_grid` (``result.grid`` set).
    axes : sequence of Axes, optional
        One per controller; default a new figure with a panel per controller.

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
    if axes is None:
        cols = min(k, MAX_COLUMNS)
        nrows = -(-k // cols)
        fig = new_figure(figsize=(4.2 * cols + 0.9, 3.9 * nrows + 1.0), layout="constrained")
        grid_axes = list(np.atleast_1d(fig.subplots(nrows, cols, squeeze=False)).ravel())
        for extra in grid_axes[k:]:
            extra.set_visible(False)
        axs = grid_axes[:k]
    else:
        axs = list(np.ravel(axes))  # type: ignore[arg-type]  # an array of Axes
        if len(axs) != k:
            raise ValueError(f"need one Axes per controller ({k}), got {len(axs)}")
        fig = axs[0].figure
    p = np.asarray(result.grid["theta_p_deg"], dtype=float)
    a = np.asarray(result.grid["theta_a_deg"], dtype=float)
    xe, ye = _edges(p), _edges(a)
    shape = (p.size, a.size)
    mesh = None
    for ax, name in zip(axs, names, strict=True):
        r = result.rows[name]
        conv = np.asarray(r["converged"], dtype=bool).reshape(shape)
        mesh = draw_outcomes(
            ax, xe, ye, conv, np.asarray(r["diverged"], bool).reshape(shape),
            np.asarray(r["helicopter"], bool).reshape(shape),
            np.asarray(r["settle_time"], float).reshape(shape), result.t_final,
        )  # fmt: skip
        ax.set_title(f"{name}: converged {100 * conv.mean():.1f}%", fontsize="small")
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        ax.set_aspect("equal" if np.isclose(np.ptp(xe), np.ptp(ye)) else "auto")
        ax.set_xlabel("initial θp [deg]")
        ax.set_ylabel("initial θa [deg]")
    handles = outcome_handles()
    loc = "outside lower center" if axes is None else "lower center"
    fig.legend(handles=handles, loc=loc, ncols=3 if k > 1 else 2, fontsize="small")  # type: ignore[call-overload]  # "outside ..." locs are not in the stubs
    fig.colorbar(mesh, ax=axs, label="settle time [s]", shrink=0.9)  # type: ignore[arg-type]  # mesh is set: k >= 1
    width = max(40, int(fig.get_figwidth() * 13))
    lines = ("controllers side by side: basins of attraction", result.describe())
    text = "\n".join(textwrap.fill(s, width) for s in lines)
    fig.suptitle(text, fontsize="small")
    return fig
