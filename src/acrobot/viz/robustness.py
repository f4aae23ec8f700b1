"""Success against severity, one line per controller: the figures of ``acrobot robustness``.

:func:`plot_category` draws one category of a
:class:`~acrobot.analysis.robustness.RobustnessResult`: the fraction of runs held (y, 0 to 1)
against the severity in physical units (x), a line with markers per controller; the
``model`` category gets one panel per sub-case (each scaled parameter, added damping, added
Coulomb friction), since their severities have different units. The legend gives each
controller's category score; controllers with the same curve are drawn once and named together
(so none hides another), and a panel of a single severity shows that value centred, as its
only tick. :func:`plot_robustness` makes the figures of every category.
Data in, figures out; nothing simulated.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .plots import asked, figure_of, new_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..analysis.robustness import RobustnessResult

__all__ = ["plot_category", "plot_robustness"]

#: Panels per row of the model-mismatch figure.
MAX_COLUMNS = 4
_MARKERS = "osD^vP*X"
_STYLES = ("-", "--", "-.", ":")
_CASE_TITLES = {
    "mp": "mp scaled",
    "ma": "ma scaled",
    "lp": "link p length (lp, lcp) scaled",
    "la": "link a length (la, lca) scaled",
    "Ip": "Ip scaled",
    "Ia": "Ia scaled",
    "damping": "damping added (both joints)",
    "coulomb": "Coulomb friction added (both joints)",
}


def _draw(ax: Axes, result: RobustnessResult, category: str, case: str, scores: dict) -> None:
    levels = [d for d in result.levels() if d["category"] == category and d["case"] == case]
    unit = levels[0]["unit"] if levels else ""
    # controllers with the same curve are drawn once, named together (else the later one
    # hides the earlier exactly)
    curves: dict[tuple, list[str]] = {}
    for name in result.names:
        pts = tuple(sorted((d["value"], d["held"]) for d in levels if d["controller"] == name))
        if pts:
            curves.setdefault(pts, []).append(name)
    xs: set[float] = set()
    for j, (pts, names) in enumerate(curves.items()):
        x, y = np.array(pts).T
        xs.update(x.tolist())
        label = ", ".join(f"{n} ({scores[n][category]:.2f})" for n in names)
        if len(names) > 1:
            label += ": same curve"
        ax.plot(x, y, marker=_MARKERS[j % len(_MARKERS)], ms=5 if len(x) == 1 else 4,
                label=label, ls=_STYLES[j % len(_STYLES)], lw=2.2 - 0.3 * (j % 4))  # fmt: skip
    if len(xs) == 1:  # one severity: the point centred, its value the only tick
        (v,) = xs
        half = max(abs(v) * 0.5, 1e-3)
        ax.set_xlim(v - half, v + half)
        ax.set_xticks([v])
    ax.set_ylim(-0.04, 1.04)
    ax.set_ylabel("fraction held")
    ax.set_xlabel(f"severity [{unit}]" if unit not in ("×", "κ") else
                  ("scale factor" if unit == "×" else "response κ per step"))  # fmt: skip
    ax.grid(True, lw=0.4, alpha=0.5)


def plot_category(
    result: RobustnessResult,
    *,
    category: str,
    ax: Axes | None = None,
    title: bool | None = None,
) -> Figure:
    """Success against severity of ``category`` for every controller.

    Parameters
    ----------
    result : RobustnessResult
    category : str
        One of ``result.config.categories``.
    ax : Axes, optional
        Where to draw (not for ``model``, which needs a panel per sub-case); default a new
        figure.
    title : bool, optional
        The figure-level title (category and run): default on a new figure only.

    Returns
    -------
    Figure

    Raises
    ------
    ValueError
        ``category`` not in the result, or ``ax`` given for ``model``.
    """
    from ..analysis.robustness import CATEGORY_TITLES

    if category not in result.config.categories:
        raise ValueError(
            f"category {category!r} not in the result ({', '.join(result.config.categories)})"
        )
    scores = result.scores()
    own = ax is None
    text = f"{CATEGORY_TITLES[category]}: {result.describe()}"
    if category == "model":
        if ax is not None:
            raise ValueError("the model category draws one panel per sub-case: pass no ax")
        cases = list(dict.fromkeys(c for c, k in zip(result.runs["case"], result.runs["category"],
                                                    strict=True) if k == "model"))  # fmt: skip
        cols = min(len(cases), MAX_COLUMNS)
        nrows = -(-len(cases) // cols)
        fig = new_figure(figsize=(3.6 * cols, 3.0 * nrows + 0.9), layout="constrained")
        axs = list(np.atleast_1d(fig.subplots(nrows, cols, squeeze=False)).ravel())
        for extra in axs[len(cases) :]:
            extra.set_visible(False)
        for a, case in zip(axs, cases, strict=False):
            _draw(a, result, category, case, scores)
            a.set_title(_CASE_TITLES.get(case, case), fontsize="small")
        handles, labels = axs[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncols=min(5, len(labels)),
                   fontsize="small", title="controller (category score)")  # fmt: skip
    else:
        if ax is None:
            fig = new_figure(figsize=(6.4, 4.4), layout="constrained")
            ax = fig.subplots()
        else:
            fig = figure_of(ax)
        _draw(ax, result, category, category, scores)
        ax.legend(fontsize="small", title="controller (score)", title_fontsize="small")
    if asked(title, own):
        import textwrap

        width = max(40, int(fig.get_figwidth() * 13))
        fig.suptitle(textwrap.fill(text, width), fontsize="small")
    return fig


def plot_robustness(result: RobustnessResult) -> dict[str, Figure]:
    """:func:`plot_category` for every category of ``result``: ``{category: Figure}``."""
    return {cat: plot_category(result, category=cat) for cat in result.config.categories}
