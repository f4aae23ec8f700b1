"""Plot helpers of one shape (issue 22, item 4): every ``plot_*`` of :mod:`acrobot.viz` is
exported there, takes ``ax`` as a keyword (default None: a figure of its own), and draws
into a caller's 2×2 figure without touching the other axes or the figure itself (no
suptitle, figure legend or colour bar outside the given axes unless asked);
:func:`plot_history` draws a search of every family."""

from __future__ import annotations

import inspect
import math
import types

import numpy as np
import pytest

import acrobot.viz as viz
from acrobot.controllers import FAMILIES
from acrobot.params import AcrobotParams

PAPER = AcrobotParams.paper()
#: Helpers that return something else than one Figure (a figure per category).
NOT_ONE_FIGURE = {"plot_robustness"}


def _states(n: int = 3) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.uniform(-1, 1, (n, 4)) * np.array([0.05, 0.05, 0.1, 0.1])


def _trajectory():
    from acrobot import ComSip, simulate

    return simulate(PAPER, ComSip(PAPER), np.radians([10, -35, 0, 0]), 0.3)


def _basin():
    from acrobot import LQR
    from acrobot.analysis.basin import basin_map

    return basin_map(
        PAPER, LQR(PAPER), thp_deg=(-2, 2, 3), tha_deg=(-2, 2, 3), t_final=2.5, progress=False
    )


def _compare():
    from acrobot import LQR
    from acrobot.analysis.compare import compare_grid

    return compare_grid(
        PAPER, {"lqr": LQR(PAPER)}, thp_deg=(-2, 2, 3), tha_deg=(-2, 2, 3), t_final=2.5
    )


def _tune(family: str = "ncpfl"):
    from acrobot.analysis.tune import tune_design

    fixed = {"horizon": 60.0, "guesses": 2.0, "cold_iterations": 20.0} if family == "mpc" else None
    search = ["q_p"] if family == "lqr" else None
    lim = 50.0 if family == "mpc" else None
    return tune_design(family, PAPER, _states(2), 1, t_final=2.5, torque_limit=lim, fixed=fixed,
                       search=search)  # fmt: skip


def _robustness():
    from acrobot import LQR
    from acrobot.analysis.robustness import RobustnessConfig, robustness_benchmark

    cfg = RobustnessConfig.quick(n_starts=2, t_final=1.5)
    return robustness_benchmark(PAPER, {"lqr": LQR(PAPER)}, cfg, 0, progress=False)


def _direction(unit: str):
    x = np.linspace(-0.2, 0.2, 9)
    u = x**2
    return types.SimpleNamespace(direction="tangential" if unit == "rad" else "radial",
                                 unit=unit, counts=np.ones(9), X=x, U=u, U_eff=u, U_slow=u,
                                 X_min=0.0, interior=True, X_sim=0.01)  # fmt: skip


def _fig2():
    from acrobot.analysis.kapitza.fig2 import Fig2Data

    t = np.linspace(0, 5, 500)
    env = types.SimpleNamespace(t_peaks=np.array([1.0, 2.0]), decay_rate=0.3)
    f = np.linspace(0, 20, 100)
    return Fig2Data(t=t, theta_s=np.sin(9 * t), theta_s_slow=0.1 * np.sin(t), freq=f,
                    amplitude=np.exp(-f), peaks=[(9.0, 0.5)], fast=(9.0, 0.5), slow=(1.0, 0.1),
                    theta_a_rate=0.0, envelope=env, analysis=None, traj=None, info={})  # type: ignore[arg-type]  # fmt: skip


def _their_trajectory():
    from acrobot.analysis.realaigym import scoring as rg

    t = np.arange(50) * 0.01
    return rg.Trajectory(t=t, x=np.zeros((50, 4)), u=np.zeros((50, 2)))


def _maps_panel():
    g = np.array([-10.0, 0.0, 10.0])
    return [("panel", g, g, np.zeros((3, 3), int), np.zeros((3, 3), bool))]


#: name -> (number of panels it draws, call(ax) drawing into ``ax``).
CALLS = {
    "plot_trajectory": (4, lambda ax: viz.plot_trajectory(_trajectory(), ax=ax)),
    "plot_basin": (1, lambda ax: viz.plot_basin(_basin(), ax=ax)),
    "plot_compare_basins": (1, lambda ax: viz.plot_compare_basins(_compare(), ax=ax)),
    "plot_history": (1, lambda ax: viz.plot_history(_tune(), ax=ax)),
    "plot_histories": (2, lambda ax: viz.plot_histories({"a": _tune(), "b": _tune()}, ax=ax)),
    "plot_pareto": (1, lambda ax: viz.plot_pareto({"x": ([100, 200], [0.5, 0.9])}, ax=ax)),
    "plot_outcome_map": (
        1,
        lambda ax: viz.plot_outcome_map(
            np.array([0.0, 1.0]),
            np.array([0.0, 1.0]),
            np.array([["", "diverged"], ["", ""]]),
            ax=ax,
        ),
    ),  # fmt: skip
    "plot_outcome_maps": (1, lambda ax: viz.plot_outcome_maps(_maps_panel(), ax=ax)),
    "plot_horizon_curves": (
        1,
        lambda ax: viz.plot_horizon_curves(
            [5.0, 10.0], {"p": {"converged": [10, 20], "helicopter": [5, 5]}}, ax=ax
        ),
    ),  # fmt: skip
    "plot_elbow_travel": (
        1,
        lambda ax: viz.plot_elbow_travel(
            {"a": (np.array([0.0, 30.0]), np.array([0.1, 2.0]))}, ax=ax
        ),
    ),  # fmt: skip
    "plot_category": (1, lambda ax: viz.plot_category(_robustness(), category="delay", ax=ax)),
    "plot_denominator": (
        2,
        lambda ax: viz.plot_denominator(
            np.linspace(-3, 3, 5), np.ones((5, 5)) + np.arange(5), ax=ax
        ),
    ),  # fmt: skip
    "plot_fig2": (2, lambda ax: viz.plot_fig2(_fig2(), ax=ax)),
    "plot_effective_potential": (
        2,
        lambda ax: viz.plot_effective_potential(
            types.SimpleNamespace(
                tangential=_direction("rad"),
                radial=_direction("m"),
                omega=9.0,
                omega_source="fast peak",
            ),
            ax=ax,
        ),
    ),  # fmt: skip
    "plot_pendulum_chart": (
        1,
        lambda ax: viz.plot_pendulum_chart(
            np.array([0.05, 0.1]),
            np.array([10.0, 100.0]),
            np.array([[0, 1], [1, 1]], bool),
            [{"ratio": 0.1, "floquet": 50.0, "effective": 55.0, "simulate": math.nan}],
            1.0,
            9.81,
            ax=ax,
        ),
    ),  # fmt: skip
    "plot_timeseries": (3, lambda ax: viz.plot_timeseries(_their_trajectory(), ax=ax)),
}


def _plot_helpers() -> list[str]:
    return [n for n in viz.__all__ if n.startswith("plot_")]


def test_every_plot_helper_is_exported_has_one_shape_and_is_tested_here():
    names = _plot_helpers()
    assert set(names) - NOT_ONE_FIGURE == set(CALLS)
    for n in names:
        sig = inspect.signature(getattr(viz, n))
        if n in NOT_ONE_FIGURE:
            continue
        ax = sig.parameters["ax"]
        assert ax.kind is inspect.Parameter.KEYWORD_ONLY and ax.default is None, n
        first = next(iter(sig.parameters.values()))
        assert first.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD, n  # the data
        assert all(p.kind is inspect.Parameter.KEYWORD_ONLY
                   for p in sig.parameters.values() if p.default is not inspect.Parameter.empty
                   ), f"{n}: style options are keyword-only"  # fmt: skip


def _state(fig):
    """Everything a helper must leave alone: the other axes' artists, the figure's own."""
    return {
        "axes": list(fig.axes),
        "children": {id(a): list(a.get_children()) for a in fig.axes},
        "texts": list(fig.texts),
        "legends": list(fig.legends),
        "suptitle": fig.get_suptitle(),
    }


@pytest.mark.parametrize("name", sorted(CALLS))
def test_a_helper_draws_only_inside_the_callers_axes(name):
    n, call = CALLS[name]
    fig = viz.new_figure(figsize=(8, 8))
    rows = 3 if n > 3 else 2
    grid = list(fig.subplots(rows, 2).ravel())
    mine, others = grid[:n], grid[n:]
    before = _state(fig)
    out = call(mine[0] if n == 1 else mine)
    assert out is fig
    after = _state(fig)
    assert after["axes"] == before["axes"], f"{name} added axes (a colour bar?)"
    assert after["texts"] == before["texts"] and after["legends"] == before["legends"]
    assert after["suptitle"] == before["suptitle"], f"{name} wrote a figure title"
    for a in others:
        assert after["children"][id(a)] == before["children"][id(a)], f"{name} drew outside"
    assert all(len(a.get_children()) > len(before["children"][id(a)]) for a in mine), name


def test_figure_level_elements_are_drawn_when_asked():
    fig = viz.new_figure(figsize=(8, 8))
    a = fig.subplots(2, 2)
    viz.plot_basin(_basin(), ax=a[0, 0], title=True, legend=True, colorbar=True)
    assert fig.get_suptitle() and fig.legends and len(fig.axes) == 5
    own = viz.plot_basin(_basin())  # a figure of its own has them by default
    assert own.get_suptitle() and own.legends


@pytest.mark.parametrize("family", list(FAMILIES))
def test_plot_history_draws_a_search_of_every_family(family):
    res = _tune(family)
    fig = viz.plot_history(res)
    (ax,) = fig.axes
    assert family in ax.get_title() and ax.get_lines()
