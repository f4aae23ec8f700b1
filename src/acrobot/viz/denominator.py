"""Figure of the denominator ``A + Mp P`` of eq. (25) (:mod:`acrobot.analysis.denominator`).

Data in, figure out; matplotlib only when called, a new figure on an Agg canvas outside pyplot.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .plots import asked, figure_of, new_figure, panel_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_denominator"]


def plot_denominator(
    ang: np.ndarray,
    den: np.ndarray,
    *,
    ax: Sequence[Axes] | None = None,
    colorbar: bool | None = None,
) -> Figure:
    """``|A + Mp P|`` over (θp, θa) (log colour scale), and against θa at the first θp.

    Parameters
    ----------
    ang : ndarray, shape (n,)
        Grid angles [rad], the same for θp and θa.
    den : ndarray, shape (n, n)
        ``A + Mp P`` at (θp = ang[i], θa = ang[j]), at rest.
    ax : (Axes, Axes), optional
        Map and profile axes; default a new 10 x 4 in figure.
    colorbar : bool, optional
        The map's colour bar (beside it, outside the given axes): default on a new figure
        only.

    Returns
    -------
    Figure
    """
    from matplotlib.colors import LogNorm

    if ax is None:
        fig = new_figure(figsize=(10, 4), layout="constrained")
        ax0, ax1 = fig.subplots(1, 2)
    else:
        ax0, ax1 = panel_axes(ax, 2)
        fig = figure_of(ax0)
    deg = np.degrees(ang)
    step = deg[1] - deg[0]
    edges = np.concatenate([deg - step / 2, [deg[-1] + step / 2]])
    mesh = ax0.pcolormesh(edges, edges, np.abs(den).T, norm=LogNorm(), cmap="viridis")
    if asked(colorbar, ax is None):
        fig.colorbar(mesh, ax=ax0, label="abs(A + Mp P)")
    ax0.set_xlabel("θp [deg]")
    ax0.set_ylabel("θa [deg]")
    ax0.set_aspect("equal")
    ax1.plot(deg, np.abs(den[0]), color="C0")
    ax1.set_xlabel("θa [deg]")
    ax1.set_ylabel("abs(A + Mp P) (any θp, at rest)")
    ax1.set_ylim(bottom=0.0)
    ax1.grid(alpha=0.3)
    return fig
