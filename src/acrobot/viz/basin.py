"""Basin-of-attraction maps: one panel per initial-velocity slice of a basin Dataset.

:func:`plot_basin` takes the :class:`xarray.Dataset` of
:func:`acrobot.analysis.basin.basin_map` and draws, per velocity slice, the grid of initial
angles (θp on x, θa on y, degrees), each cell centred on its grid point. For
``variable="converged"``: a converged cell is coloured by its settle time, a cell that did not
converge is grey, a diverged run dark red, and a small black ``x`` (about a third of a cell,
so that the colour around it shows) marks a run that helicoptered (its elbow swept more than
2π) and did not diverge (a diverged run is counted as diverged only, as in the tables of
:mod:`acrobot.analysis.compare`). :func:`draw_outcomes` draws one such map (also the
panels of :func:`acrobot.viz.compare.plot_compare_basins`). Each panel's title gives its
velocity and converged fraction; the figure's title the controller and the convergence
criterion. Any other variable of the Dataset is drawn as a colour map of its values. Like
:mod:`.plots`: data in, figure out, nothing simulated, matplotlib imported only when called.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .plots import asked, figure_of, new_figure, panel_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_basin", "draw_outcomes", "outcome_handles", "NOT_CONVERGED_COLOUR",
           "DIVERGED_COLOUR"]  # fmt: skip

#: Colour of runs that did not converge (and did not diverge).
NOT_CONVERGED_COLOUR = "0.78"
#: Colour of runs that diverged.
DIVERGED_COLOUR = "#7f0000"
#: Panels per row of a new figure.
MAX_COLUMNS = 3
#: Cells smaller than this [pt] are "dense": helicopter cells are outlined, not marked.
DENSE_CELL_PT = 8.0


def _edges(values: np.ndarray, axis: dict | None) -> np.ndarray:
    """Cell edges around grid points (uniform spacing; one point spans its whole range)."""
    v = np.asarray(values, dtype=float)
    if v.size > 1:
        step = v[1] - v[0]
    elif axis is not None:
        step = float(axis["stop"]) - float(axis["start"])
    else:
        step = 1.0
    return np.concatenate([v - step / 2, [v[-1] + step / 2]])


def draw_outcomes(
    a: Axes,
    xe: np.ndarray,
    ye: np.ndarray,
    converged: np.ndarray,
    diverged: np.ndarray,
    helicopter: np.ndarray,
    settle: np.ndarray,
    t_final: float,
) -> Any:
    """One outcome map on ``a``: settle time of converged cells (viridis, 0..``t_final`` [s]),
    not converged grey, diverged dark red, helicopter (not diverged) a small ``x`` (on a dense
    map, cells under :data:`DENSE_CELL_PT`, the helicopter region outlined instead).

    Parameters
    ----------
    a : Axes
    xe, ye : ndarray, shapes (P + 1,), (A + 1,)
        Cell edges along θp and θa [deg].
    converged, diverged, helicopter : ndarray of bool, shape (P, A)
    settle : ndarray, shape (P, A)
        Settle time [s] (used where converged).
    t_final : float
        Top of the colour scale [s].

    Returns
    -------
    The settle-time mesh (for a colour bar).
    """
    from matplotlib.colors import ListedColormap

    conv = np.asarray(converged, dtype=bool)
    div = np.asarray(diverged, dtype=bool)
    heli = np.asarray(helicopter, dtype=bool) & ~div
    status = np.where(div, 1.0, 0.0)
    status[conv] = np.nan
    a.pcolormesh(xe, ye, status.T, cmap=ListedColormap([NOT_CONVERGED_COLOUR, DIVERGED_COLOUR]),
                 vmin=0.0, vmax=1.0)  # fmt: skip
    mesh = a.pcolormesh(xe, ye, np.where(conv, settle, np.nan).T, cmap="viridis", vmin=0.0,
                        vmax=t_final)  # fmt: skip
    if heli.any():
        xc = 0.5 * (xe[:-1] + xe[1:])
        yc = 0.5 * (ye[:-1] + ye[1:])
        xp, ya = np.meshgrid(xc, yc, indexing="ij")
        fig = a.figure
        w_in = fig.get_figwidth() * a.get_position().width  # type: ignore[union-attr]
        h_in = fig.get_figheight() * a.get_position().height  # type: ignore[union-attr]
        cell_pt = 72.0 * min(w_in / max(len(xc), 1), h_in / max(len(yc), 1))
        if cell_pt >= DENSE_CELL_PT:  # a third of a cell: the colour around it shows
            ms = float(np.clip(0.35 * cell_pt, 2.0, 5.0))
            a.plot(xp[heli], ya[heli], "x", color="k", ms=ms, mew=ms / 5.0, ls="none")
        else:  # dense: the helicopter region outlined, every cell keeps its colour
            padded = np.pad(heli.astype(float), 1)
            xc2 = np.concatenate([[xe[0] - (xc[0] - xe[0])], xc, [xe[-1] + (xe[-1] - xc[-1])]])
            yc2 = np.concatenate([[ye[0] - (yc[0] - ye[0])], yc, [ye[-1] + (ye[-1] - yc[-1])]])
            a.contour(xc2, yc2, padded.T, levels=[0.5], colors="k", linewidths=0.6)
    return mesh


def outcome_handles() -> list[Any]:
    """Legend entries of :func:`draw_outcomes` (not converged, diverged, helicopter)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    return [
        Patch(color=NOT_CONVERGED_COLOUR, label="not converged"),
        Patch(color=DIVERGED_COLOUR, label="diverged"),
        Line2D([], [], marker="x", color="k", lw=0.6,
               label="helicopter, not diverged (x; dense: outlined)"),
    ]  # fmt: skip


def _slice_label(ds: Any, k: int) -> str:
    dthp = float(ds["dthp"].values[k]) if "dthp" in ds.coords else 0.0
    dtha = float(ds["dtha"].values[k]) if "dtha" in ds.coords else 0.0
    return f"(θ̇p, θ̇a) = ({dthp:g}, {dtha:g}) rad/s"


def plot_basin(
    ds: Any,
    *,
    ax: Axes | Sequence[Axes] | None = None,
    variable: str = "converged",
    title: bool | None = None,
    legend: bool | None = None,
    colorbar: bool | None = None,
) -> Figure:
    """Draw the basin map of every velocity slice of ``ds``.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`~acrobot.analysis.basin.basin_map`: dimensions ``(velocity, theta_p,
        theta_a)``, coordinates in degrees.
    ax : Axes or sequence of Axes, optional
        One Axes per velocity slice; default a new figure with a panel per slice.
    variable : str
        ``"converged"`` (default: settle time / not converged / diverged / helicopter) or
        the name of another variable of ``ds`` to draw as a colour map.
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
        ``variable`` not in ``ds``, or not one Axes per slice.
    """
    if variable not in ds.data_vars:
        raise ValueError(f"no variable {variable!r} in the dataset ({', '.join(ds.data_vars)})")
    n_v = int(ds.sizes.get("velocity", 1))
    if ax is None:
        cols = min(n_v, MAX_COLUMNS)
        rows = -(-n_v // cols)
        fig = new_figure(figsize=(4.6 * cols + 0.8, 4.2 * rows + 0.6), layout="constrained")
        axes = list(np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel())
        for extra in axes[n_v:]:
            extra.set_visible(False)
        axes = axes[:n_v]
    else:
        axes = panel_axes(ax, n_v, "velocity slice")
        fig = figure_of(axes[0])
    own = ax is None
    grid = ds.attrs.get("grid", {})
    xe = _edges(ds["theta_p"].values, grid.get("theta_p_deg"))
    ye = _edges(ds["theta_a"].values, grid.get("theta_a_deg"))
    t_final = float(ds.attrs.get("t_final", np.nanmax(ds["settle_time"].values, initial=1.0)))
    mesh = None
    for k, a in enumerate(axes):
        sl = ds.isel(velocity=k) if "velocity" in ds.dims else ds
        if variable == "converged":
            conv = np.asarray(sl["converged"].values, dtype=bool)
            mesh = draw_outcomes(a, xe, ye, conv, sl["diverged"].values, sl["helicopter"].values,
                                 np.asarray(sl["settle_time"].values, float), t_final)  # fmt: skip
            a.set_title(f"{_slice_label(ds, k)}: converged {100 * conv.mean():.1f}%",
                        fontsize="small")  # fmt: skip
        else:
            values = np.asarray(sl[variable].values, dtype=float)
            if values.ndim != 2:
                raise ValueError(f"{variable!r} is not a map (dims {sl[variable].dims})")
            mesh = a.pcolormesh(xe, ye, values.T, cmap="viridis")
            a.set_title(_slice_label(ds, k), fontsize="small")
        a.set_xlim(xe[0], xe[-1])
        a.set_ylim(ye[0], ye[-1])
        a.set_aspect("equal" if np.isclose(np.ptp(xe), np.ptp(ye)) else "auto")
        a.set_xlabel("initial θp [deg]")
        a.set_ylabel("initial θa [deg]")

    if variable == "converged":
        label = "settle time [s]"
        handles = outcome_handles()
        loc = "outside lower center" if own else "lower center"  # constrained layout
        if asked(legend, own):
            fig.legend(handles=handles, loc=loc, ncols=3 if len(axes) > 1 else 2,
                       fontsize="small")  # type: ignore[call-overload]  # fmt: skip
    else:
        units = ds[variable].attrs.get("units")
        label = f"{variable} [{units}]" if units else variable
    if asked(colorbar, own):
        fig.colorbar(mesh, ax=axes, label=label, shrink=0.9)  # type: ignore[arg-type]  # mesh is set: n_v >= 1
    if not asked(title, own):
        return fig
    controller = ds.attrs.get("controller", {}).get("description", "")
    criterion = ds.attrs.get("criterion", {}).get("description", "")
    frac = ds.attrs.get("converged_fraction")
    head = "basin of attraction"
    if frac is not None:
        head += f": converged {100 * float(frac):.1f}%"
    lines = [head, controller, f"converged = {criterion}, t_final = {t_final:g} s" if criterion
             else ""]  # fmt: skip
    width = max(40, int(fig.get_figwidth() * 13))  # characters of "small" text per line
    text = "\n".join(textwrap.fill(line, width) for line in lines if line)
    fig.suptitle(text, fontsize="small")
    return fig
