"""Figures of the almost-global-balance results: the Pareto front and a design's map."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .plots import figure_of, new_figure

__all__ = ["plot_pareto", "plot_outcome_map"]

_KIND_COLOURS = {
    "": "#1a9641",
    "not settled": "#abd9e9",
    "limit cycle": "#d7191c",
    "equilibrium": "#fdae61",
    "diverged": "#7f0000",
}


def plot_pareto(
    curves: Mapping[str, tuple[Sequence[float], Sequence[float]]],
    *,
    references: Mapping[str, tuple[float, float]] | None = None,
    ax: Any = None,
    title: str = "Converged fraction against the torque limit",
) -> Any:
    """Converged fraction [%] against the torque limit [N m], one curve per family.

    Parameters
    ----------
    curves : mapping label -> (limits, fractions)
        Fractions in [0, 1].
    references : mapping label -> (limit, fraction), optional
        Single reference points (e.g. the printed-gain ComSip).
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    if ax is None:
        fig = new_figure(figsize=(7.0, 4.2), layout="constrained")
        ax = fig.subplots()
    else:
        fig = figure_of(ax)
    for label, (lim, frac) in curves.items():
        ax.plot(lim, 100 * np.asarray(frac, dtype=float), "o-", label=label)
    for label, (ref_lim, ref_frac) in (references or {}).items():
        ax.plot([ref_lim], [100 * ref_frac], "k^" if "paper" in label else "ks", ms=8, label=label)
    ax.set_xscale("log")
    ax.set_xlabel("torque limit |τa| ≤ L [N m]")
    ax.set_ylabel("converged [%]")
    ax.set_ylim(-2, 102)
    ax.axhline(99, color="0.6", lw=0.8, ls="--")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title)
    return fig


def plot_outcome_map(
    thp_deg: np.ndarray,
    tha_deg: np.ndarray,
    kind: np.ndarray,
    *,
    ax: Any = None,
    title: str = "",
) -> Any:
    """Outcome per initial state of a torus at rest: converged or the failure kind.

    Parameters
    ----------
    thp_deg, tha_deg : ndarray, shape (n,)
        Axes [deg].
    kind : ndarray of str, shape (n, n)
        ``""`` for converged, else a failure kind, indexed ``[θp, θa]``.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    names = list(_KIND_COLOURS)
    code = np.vectorize(names.index)(kind)
    if ax is None:
        fig = new_figure(figsize=(5.0, 4.4), layout="constrained")
        ax = fig.subplots()
    else:
        fig = figure_of(ax)
    step = (thp_deg[1] - thp_deg[0]) if len(thp_deg) > 1 else 1.0
    ext = [tha_deg[0] - step / 2, tha_deg[-1] + step / 2, thp_deg[0] - step / 2,
           thp_deg[-1] + step / 2]  # fmt: skip
    ax.imshow(code, origin="lower", extent=ext, cmap=ListedColormap(list(_KIND_COLOURS.values())),
              vmin=-0.5, vmax=len(names) - 0.5, interpolation="nearest", aspect="auto")  # fmt: skip
    ax.set_xlabel("θa(0) [deg]")
    ax.set_ylabel("θp(0) [deg]")
    present = sorted(set(kind.ravel()), key=names.index)
    ax.legend(
        handles=[Patch(color=_KIND_COLOURS[k], label=k or "converged") for k in present],
        fontsize=7,
        loc="upper right",
    )
    ax.set_title(title, fontsize=9)
    return fig
