"""Figures and animations (matplotlib, imported only when drawing).

Every plot helper has one shape, ``plot_*(data, *, ax=None, **style) -> Figure``: it takes
data and draws, never simulates; ``ax`` is the caller's Axes (or a sequence of them, one per
panel, for a helper that draws several panels), and without it the helper makes a figure of
its own (on an Agg canvas, outside pyplot). Given ``ax``, a helper draws inside those axes
only: figure-level elements (a suptitle, a figure legend, a colour bar beside the panels)
are drawn there only when asked (``title=``, ``legend=``, ``colorbar=``).

- :func:`plot_trajectory`: stacked time histories in the style of the paper's Figs. 3-4.
- :func:`plot_basin`, :func:`plot_compare_basins`: basin maps of a store, of a comparison.
- :func:`plot_history`, :func:`plot_histories`: a design search's trials (any family).
- :func:`plot_pareto`, :func:`plot_outcome_map`: the torque-limit front, a design's map.
- :func:`plot_outcome_maps`, :func:`plot_horizon_curves`, :func:`plot_elbow_travel`: the
  report's outcome figures.
- :func:`plot_category`, :func:`plot_robustness`: the robustness benchmark.
- :func:`plot_denominator`, :func:`plot_fig2`, :func:`plot_effective_potential`,
  :func:`plot_pendulum_chart`: the paper's structure and Kapitza figures.
- :func:`plot_timeseries`: RealAIGym's time-series figure.
- :func:`animate_trajectory`: a GIF of the links, the CoM and the equivalent pendulum.

They need no display (Agg canvas). The names are loaded on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module of :mod:`acrobot.viz` that defines it.
_WHERE = {
    "plot_trajectory": "plots",
    "new_figure": "plots",
    "shade_push": "plots",
    "animate_trajectory": "animate",
    "frame_indices": "animate",
    "MAX_FPS": "animate",
    "plot_basin": "basin",
    "plot_compare_basins": "compare",
    "plot_history": "tune",
    "plot_histories": "tune",
    "plot_pareto": "almost_global",
    "plot_outcome_map": "almost_global",
    "plot_outcome_maps": "outcomes",
    "plot_horizon_curves": "outcomes",
    "plot_elbow_travel": "outcomes",
    "plot_category": "robustness",
    "plot_robustness": "robustness",
    "plot_denominator": "denominator",
    "plot_fig2": "kapitza",
    "plot_effective_potential": "kapitza",
    "plot_pendulum_chart": "kapitza",
    "plot_timeseries": "realaigym",
}

__all__ = list(_WHERE)


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'acrobot.viz' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
