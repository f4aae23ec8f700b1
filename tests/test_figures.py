"""The figures a newcomer found hard to read (issue 20): no text clipped at the canvas edge
(``fig.get_tightbbox`` inside the figure), winding angles wrapped, helicopter marks that leave
the colours visible, identical robustness curves named together, single-severity panels
centred. Small data only: the figures, not the sweeps, are under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot.controllers import make_controller
from acrobot.grids import torus
from acrobot.simulate import Trajectory
from acrobot.viz.plots import plot_trajectory

PAPER = AcrobotParams.paper()
LONG = ("/home/someone/projects/acrobot/designs/paper/comsip_then_lqr_500.json (design), "
        "comsip_then_lqr (literal, gains Kpθ,Kdθ,Kpr,Kdr = 1645, 480.5, 386.1, -348; LQR when "
        "x̃ᵀ S x̃ < 933.5), |τa| <= 500 N m")  # fmt: skip


def assert_inside_canvas(fig, tol_in: float = 0.02) -> None:
    """Every artist's extent (text included) lies inside the figure [in]."""
    fig.canvas.draw()
    bbox = fig.get_tightbbox(fig.canvas.get_renderer())
    w, h = fig.get_size_inches()
    assert bbox.x0 >= -tol_in and bbox.y0 >= -tol_in, (bbox, w, h)
    assert bbox.x1 <= w + tol_in and bbox.y1 <= h + tol_in, (bbox, w, h)


def _winding_traj() -> Trajectory:
    """θa winds +20 turns while θp wobbles: the helicopter of the issue."""
    t = np.linspace(0.0, 10.0, 2001)
    x = np.column_stack([0.3 * np.sin(3 * t), 40 * math.pi * t / 10, 0.9 * np.cos(3 * t),
                         np.full_like(t, 4 * math.pi)])  # fmt: skip
    return Trajectory(t=t, x=x, u=np.zeros_like(t), params=PAPER, info={})


def test_simulate_plot_wraps_a_winding_run_and_keeps_its_long_title_inside():
    traj = _winding_traj()
    fig = plot_trajectory(traj, title=LONG)
    assert_inside_canvas(fig)
    ax = fig.axes[0]
    for line in ax.get_lines()[:2]:
        y = np.asarray(line.get_ydata(), float)
        assert np.nanmax(np.abs(y)) <= 180.0  # wrapped, not 7200°
    labels = [line.get_label() for line in ax.get_lines()[:2]]
    assert "net +20 turns" in labels[1] and "turns" not in labels[0]
    assert ax.get_ylim() == (-190.0, 190.0) and "wrapped" in ax.get_ylabel()
    # the wrapped curve equals the wrapped angle where it is drawn (breaks are NaN)
    y = np.asarray(ax.get_lines()[1].get_ydata(), float)
    t = np.asarray(ax.get_lines()[1].get_xdata(), float)
    ok = np.isfinite(y)
    wrapped = np.degrees(np.angle(np.exp(1j * 40 * math.pi * t[ok] / 10)))
    d = np.radians(y[ok] - wrapped)  # equal as angles (±180° is one point)
    np.testing.assert_allclose(np.exp(1j * d), 1.0, atol=1e-9)


def test_simulate_summary_prints_wrapped_angles_with_their_turns(capsys):
    from acrobot.cli.simulate import _fmt_state

    text = _fmt_state(np.array([0.0, 40 * math.pi + 0.1, 0.0, 0.0]))
    assert f"θa = {math.degrees(0.1):.4f}° (+20 turns)" in text and "7200" not in text


def _fake_basin(n: int, n_v: int = 1):
    xr = pytest.importorskip("xarray")
    thp = np.linspace(-180.0, 175.0, n)
    P, A = np.meshgrid(thp, thp, indexing="ij")
    conv = np.abs(P) + np.abs(A) < 250
    div = np.abs(P) + np.abs(A) > 330
    heli = (np.abs(P) > 60) & conv
    settle = np.random.default_rng(0).uniform(2.0, 20.0, (n, n))
    dims = ("velocity", "theta_p", "theta_a")
    data = {k: (dims, np.repeat(v[None], n_v, 0)) for k, v in
            {"converged": conv & ~div, "diverged": div, "helicopter": heli | div,
             "settle_time": settle}.items()}  # fmt: skip
    return xr.Dataset(data, coords={"theta_p": thp, "theta_a": thp,
                                    "dthp": ("velocity", np.zeros(n_v)),
                                    "dtha": ("velocity", np.arange(n_v, dtype=float))},
                      attrs={"t_final": 20.0, "controller": {"description": LONG},
                             "criterion": {"description": "|θp|,|θa| < 2°, held 2 s"},
                             "converged_fraction": 0.8})  # fmt: skip


@pytest.mark.parametrize("n, n_v", [(72, 1), (12, 1), (12, 2), (6, 4)])
def test_basin_map_text_inside_and_helicopter_marks_leave_the_colours(n, n_v):
    from matplotlib.collections import QuadMesh

    from acrobot.viz.basin import DENSE_CELL_PT, plot_basin

    ds = _fake_basin(n, n_v)
    fig = plot_basin(ds)
    assert_inside_canvas(fig)
    ax = fig.axes[0]
    marks = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
    cell_pt = 72 * fig.get_figwidth() * ax.get_position().width / n
    if cell_pt < DENSE_CELL_PT:  # dense: outlined, no marks over the colours
        assert not marks and ax.collections[-1] not in ax.findobj(QuadMesh)
    else:
        (m,) = marks
        assert m.get_markersize() <= 0.4 * cell_pt  # the cell's colour shows around it
        heli = ds.helicopter.values[0] & ~ds.diverged.values[0]
        assert len(m.get_xdata()) == heli.sum()  # no mark on a diverged cell


def test_compare_map_marks_helicopters_as_its_table_counts_them():
    from acrobot.analysis.compare import compare_grid
    from acrobot.viz.compare import plot_compare_basins

    ctrls = {"comsip": make_controller("comsip", PAPER), "lqr": make_controller("lqr", PAPER)}
    res = compare_grid(PAPER, ctrls, thp_deg=torus(12), tha_deg=torus(12), t_final=0.5)
    fig = plot_compare_basins(res)
    assert_inside_canvas(fig)
    for ax, name in zip(fig.axes, res.names, strict=False):
        marks = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
        n_marked = sum(len(m.get_xdata()) for m in marks)
        r = res.rows[name]
        expected = int(np.sum(np.asarray(r["helicopter"], bool) & ~np.asarray(r["diverged"], bool)))
        assert n_marked in (expected, 0)  # the table's count (or outlined when dense)


def test_robustness_identical_curves_are_named_together_and_one_severity_is_centred():
    from acrobot.analysis.robustness import RobustnessConfig, robustness_benchmark
    from acrobot.viz.robustness import plot_category

    c = make_controller("comsip", PAPER)
    cfg = RobustnessConfig.quick(n_starts=2, t_final=0.5, categories=("delay", "model"),
                                 delay=(0.02,))  # fmt: skip
    res = robustness_benchmark(PAPER, {"a": c, "b": c}, cfg, 0)
    fig = plot_category(res, category="delay")
    assert_inside_canvas(fig)
    ax = fig.axes[0]
    (line,) = ax.get_lines()  # the same controller twice: one curve, both names
    assert "a (" in line.get_label() and "b (" in line.get_label()
    assert "same curve" in line.get_label()
    lo, hi = ax.get_xlim()
    assert list(ax.get_xticks()) == [pytest.approx(20.0)] or list(ax.get_xticks()) == [
        pytest.approx(0.02)
    ]
    assert lo < ax.get_xticks()[0] < hi and math.isclose(ax.get_xticks()[0] - lo,
                                                         hi - ax.get_xticks()[0])  # fmt: skip
    assert_inside_canvas(plot_category(res, category="model"))


def test_tune_history_inside_canvas():
    pytest.importorskip("optuna")
    from acrobot.analysis.tune import design_set, tune_design
    from acrobot.viz.tune import plot_history

    x0s = design_set("grid", (-10.0, 10.0), (-10.0, 10.0), (0.0, 0.0), (0.0, 0.0), n=2)
    from acrobot.criteria import ConvergenceCriterion

    res = tune_design("ncpfl", PAPER, x0s, 2, 0, t_final=0.2,
                      criterion=ConvergenceCriterion(hold=0.1))  # fmt: skip
    assert_inside_canvas(plot_history(res, reference_label="family defaults"))
