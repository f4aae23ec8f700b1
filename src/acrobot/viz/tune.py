"""Figure of a gain search: :func:`plot_history` of a :class:`~acrobot.analysis.tune.TuneResult`.

Takes data and draws; never simulates or searches. A new figure lives on an Agg canvas outside
pyplot (:func:`acrobot.viz.plots.new_figure`); matplotlib is imported only when drawing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .plots import figure_of, new_figure, panel_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..analysis.tune import TuneResult

__all__ = ["plot_history", "plot_histories"]


def plot_history(
    result: TuneResult, *, ax: Axes | None = None, reference_label: str | None = None
) -> Figure:
    """Converged fraction of every trial and the best so far, the reference trial marked.

    Parameters
    ----------
    result : TuneResult
        Its ``history`` (``trial``, ``fraction``, ``best_fraction``, ``reference``) is drawn:
        one dot per complete trial, the best-so-far fraction as a step line (best in the
        exact lexicographic order of the search, so it can improve on ties in fraction), and
        the reference trial (the paper's printed gains) as a star. Fractions in percent.
    ax : Axes, optional
        Draw into these axes; default a new 8 x 4.5 in figure.
    reference_label : str, optional
        Legend of the reference trial (default: the paper's gains, with their values, for a
        CoM-SIP gain search; "reference trial" otherwise).

    Returns
    -------
    Figure
    """
    if ax is None:
        fig = new_figure(figsize=(8.0, 4.5))
        ax = fig.add_subplot()
    else:
        fig = figure_of(ax)
    h = result.history
    trial = np.asarray(h["trial"])
    frac = 100.0 * np.asarray(h["fraction"])
    best = 100.0 * np.asarray(h["best_fraction"])
    ref = np.asarray(h["reference"], dtype=bool)
    ax.plot(trial[~ref], frac[~ref], "o", ms=4, color="C0", alpha=0.7, label="trial")
    ax.step(trial, best, where="post", color="C1", lw=2, label="best so far")
    if ref.any():
        g = None if result.reference is None else result.reference.get("gains")
        if reference_label is not None:
            label = reference_label
        elif result.family == "comsip" and g is not None:
            label = "paper's gains (" + ", ".join(f"{v:g}" for v in g) + ")"
        else:
            label = "reference trial"
        ax.plot(trial[ref], frac[ref], "*", ms=14, color="C3", mec="k", zorder=3, label=label)
    ax.plot(
        [result.trial],
        [100.0 * result.fraction],
        "D",
        ms=8,
        mfc="none",
        mec="C2",
        mew=2,
        zorder=4,
        label=f"best: trial {result.trial}",
    )
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # trials are whole numbers
    ax.set_xlabel("trial")
    ax.set_ylabel(f"converged [% of {result.n_states} states]")
    ax.set_ylim(-3.0, 103.0)
    ax.set_xlim(-0.5, max(float(trial.max()) if trial.size else 0.0, 1.0) + 0.5)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    ax.set_title(f"{result.family} search: converged fraction per trial")
    return fig


def plot_histories(
    results: Mapping[str, TuneResult], *, ax: Axes | Sequence[Axes] | None = None
) -> Figure:
    """:func:`plot_history` of several searches side by side, one panel each (titled by key).

    Parameters
    ----------
    results : mapping of str to TuneResult
        E.g. one search per variant of the controller.
    ax : Axes or sequence of Axes, optional
        One per search; default a new figure, side by side.

    Returns
    -------
    Figure
    """
    if ax is None:
        fig = new_figure(figsize=(5.0 * len(results), 3.6), layout="constrained")
        axes = list(np.atleast_1d(fig.subplots(1, len(results))))
    else:
        axes = panel_axes(ax, len(results), "search")
        fig = figure_of(axes[0])
    for a, (name, r) in zip(axes, results.items(), strict=True):
        plot_history(r, ax=a)
        a.set_title(f"{name}: converged fraction per trial", fontsize=9)
    return fig
