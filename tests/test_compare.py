"""``acrobot.analysis.compare``, its compiled metrics kernel, its figure and ``acrobot compare``.

The metrics kernel (:mod:`acrobot.batch.metrics`) repeats the batch kernel's scheme, so its
states must equal :func:`acrobot.batch.simulate_many`'s to ``TOL = 1e-10`` (absolute, on
angles in rad and rates in rad/s of order 1: room for a different but equally correct
rounding only; a difference in the scheme is > 1e-8 after a second of simulated time, as in
``tests/test_batch.py``). Its sums (effort, energy, smoothness) are compared with the same
sums taken by NumPy on the recorded trajectory: the terms are identical, only the order of
summation differs, so they agree to ``SUM_RTOL = 1e-12`` relative (the rounding of a sum of
``n = 1000`` positive terms is below ``n`` ulp ~ 2e-13 relative).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams, ConvergenceCriterion
from acrobot.analysis.compare import (
    ROW_METRICS,
    SUMMARY_COLUMNS,
    compare_controllers,
    compare_grid,
    grid_states,
)
from acrobot.batch import simulate_many
from acrobot.cli import main
from acrobot.controllers import CONTROLLER_NAMES, make_controller

TOL = 1e-10  # see module docstring
SUM_RTOL = 1e-12  # see module docstring
T_FINAL = 1.0  # [s]: 1000 steps
PLANTS = {
    "paper": AcrobotParams.paper(),
    # friction is plant-only: exercises the 13-entry plant vector in the kernel
    "spong+friction": AcrobotParams.spong().replace(damping_p=0.05, coulomb_a=0.1),
}


def _x0s(rows: int = 5, seed: int = 0) -> np.ndarray:
    """Small random states around upright; some controllers diverge from some of them,
    which exercises the divergence path too."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, (rows, 4)) * np.array([0.05, 0.05, 0.1, 0.1])


def _controllers(params: AcrobotParams) -> dict:
    return {name: make_controller(name, params) for name in CONTROLLER_NAMES}


def _hand_sums(res, dt: float) -> dict[str, np.ndarray]:
    """Effort, energy and smoothness of the module docstring of
    :mod:`acrobot.analysis.compare`, by NumPy on recorded trajectories."""
    u, tha = res.u, res.x[:, :, 1]
    return {
        "effort": np.sum(u[:, :-1] ** 2, axis=1) * dt,
        "energy": np.sum(np.abs(u[:, :-1] * np.diff(tha, axis=1)), axis=1),
        "smoothness": np.std(np.diff(u, axis=1), axis=1),
    }


@pytest.mark.parametrize("plant", list(PLANTS))
def test_metrics_kernel_equals_simulate_many(plant):
    """Outcome and final states equal simulate_many's; the sums equal hand integrals of the
    recorded run, for every controller kind."""
    params = PLANTS[plant]
    x0s = _x0s()
    crit = ConvergenceCriterion()
    cmp = compare_controllers(params, _controllers(params), x0s, T_FINAL, criterion=crit)
    assert set(cmp.info["engine"].values()) == {"compiled"}
    for name, ctrl in _controllers(params).items():
        ref = simulate_many(params, ctrl, x0s, T_FINAL, criterion=crit, record_every=1)
        rows = cmp.rows[name]
        np.testing.assert_array_equal(rows["diverged"], ref.diverged)
        np.testing.assert_array_equal(rows["converged"], ref.converged)
        np.testing.assert_array_equal(rows["helicopter"], ref.helicopter)
        np.testing.assert_allclose(rows["settle_time"], ref.settle_time, rtol=0, atol=TOL)
        np.testing.assert_allclose(rows["max_abs_torque"], ref.max_abs_torque, rtol=0, atol=TOL)
        ok = ~ref.diverged
        hand = _hand_sums(ref, 1e-3)
        for key in ("effort", "energy", "smoothness"):
            np.testing.assert_allclose(rows[key][ok], hand[key][ok], rtol=SUM_RTOL, atol=0)


def test_metrics_kernel_states_equal_simulate_many():
    """The kernel's final states themselves (not only the derived outcome) equal the batch
    engine's, through the low-level entry point."""
    from acrobot.batch.metrics import run_metrics
    from acrobot.kernels import controller_spec
    from acrobot.simulate import RUNAWAY_RATE

    params = PLANTS["spong+friction"]
    x0s = _x0s(4, seed=3)
    for ctrl in _controllers(params).values():
        ref = simulate_many(params, ctrl, x0s, T_FINAL)
        out = run_metrics(params.plant_array()[None], np.zeros(4, int), [controller_spec(ctrl)],
                          np.zeros(4, int), x0s, 1000, 1e-3, RUNAWAY_RATE, 0.0, 0.0)  # fmt: skip
        np.testing.assert_allclose(out["x_final"], ref.x_final, rtol=0, atol=TOL)


def test_lqr_from_upright_costs_nothing(paper):
    """From exactly upright, LQR's torque is -K 0 = 0 at every step: zero effort, energy,
    smoothness and peak torque, converged at t = 0 (exact: no rounding enters)."""
    cmp = compare_controllers(paper, {"lqr": make_controller("lqr", paper)},
                              np.zeros((1, 4)), 3.0)  # fmt: skip
    (s,) = cmp.totals
    assert s["converged_fraction"] == 1.0
    assert s["settle_median"] == 0.0 and s["settle_worst"] == 0.0
    for key in ("max_abs_torque", "effort", "energy", "smoothness"):
        assert s[key] == 0.0, key


def test_summary_aggregates_over_converged_rows(spong_plant):
    """The summary is the stated aggregation of the per-row values (medians, maxima over the
    converged rows; fraction and counts over all rows)."""
    x0s, _ = grid_states((-6.0, 6.0, 3), (-6.0, 6.0, 3))
    cmp = compare_controllers(
        spong_plant,
        {"spong": make_controller("spong", spong_plant, values={"limit": 20.0})},
        x0s,
        6.0,
    )
    r, s = cmp.rows["spong"], cmp.totals[0]
    conv = r["converged"]
    assert conv.any()  # something to aggregate
    assert s["converged_fraction"] == conv.mean()
    assert s["settle_median"] == np.median(r["settle_time"][conv])
    assert s["settle_worst"] == np.max(r["settle_time"][conv])
    assert s["max_abs_torque"] == np.max(r["max_abs_torque"][conv])
    for key in ("effort", "energy", "smoothness"):
        assert s[key] == np.median(r[key][conv])
    assert s["diverged"] == int(r["diverged"].sum())
    assert set(r) == set(ROW_METRICS)


def test_python_fallback_gives_the_same_metrics(spong_plant):
    """A controller without a compiled twin runs through simulate_many with recording; the
    same sums taken on its trajectories equal the compiled kernel's (SUM_RTOL; TOL for
    the peak torque)."""
    lqr = make_controller("lqr", spong_plant)
    x0s = _x0s(2, seed=1)
    cmp = compare_controllers(spong_plant, {"compiled": lqr, "python": lambda t, x: lqr(t, x)},
                              x0s, 0.5)  # fmt: skip
    assert cmp.info["engine"] == {"compiled": "compiled", "python": "python"}
    a, b = cmp.rows["compiled"], cmp.rows["python"]
    np.testing.assert_array_equal(a["converged"], b["converged"])
    np.testing.assert_allclose(a["max_abs_torque"], b["max_abs_torque"], rtol=0, atol=TOL)
    for key in ("effort", "energy", "smoothness"):
        np.testing.assert_allclose(a[key], b[key], rtol=SUM_RTOL, atol=0)


def test_grid_order_and_endpoints():
    """Both ends included, θa fastest (row = i_p n_a + i_a), rates on every row."""
    x0s, grid = grid_states((-30.0, 30.0, 7), (-10.0, 10.0, 3), rates=(0.5, -0.25))
    np.testing.assert_array_equal(grid["theta_p_deg"], [-30, -20, -10, 0, 10, 20, 30])
    np.testing.assert_array_equal(grid["theta_a_deg"], [-10, 0, 10])
    assert x0s.shape == (21, 4)
    np.testing.assert_allclose(np.degrees(x0s[4, :2]), [-20.0, 0.0], atol=1e-12)
    assert np.all(x0s[:, 2] == 0.5) and np.all(x0s[:, 3] == -0.25)
    with pytest.raises(ValueError, match="lo must be below hi"):
        grid_states((10.0, -10.0, 3), (0.0, 0.0, 1))


def test_tables_and_writers(paper, tmp_path):
    """Terminal, Markdown and CSV carry every summary column; Markdown escapes the | of
    |τa|; the CSV values are the summary's, at full precision."""
    cmp = compare_grid(paper, {"lqr": make_controller("lqr", paper), "comsip":
                       make_controller("comsip", paper)}, thp_deg=(-0.2, 0.2, 2),
                       tha_deg=(0.0, 0.0, 1), t_final=3.0)  # fmt: skip
    text = cmp.table()
    for _key, title, _unit, _how in SUMMARY_COLUMNS:
        assert title in text
    md = cmp.to_markdown()  # results return text; only the CLI writes files
    assert "max \\|τa\\| [N m]" in md and "median over converged rows" in md
    rows = [line.split(",") for line in cmp.to_csv().split()]
    assert rows[0] == ["controller", *(k for k, *_ in SUMMARY_COLUMNS)]
    by_name = {r[0]: r[1:] for r in rows[1:]}
    for s in cmp.totals:
        vals = by_name[s["name"]]
        for (key, *_), v in zip(SUMMARY_COLUMNS, vals, strict=True):
            assert (math.isnan(s[key]) and v == "nan") or float(v) == s[key]


def test_plot_one_basin_per_controller(spong_plant):
    ctrls = {n: make_controller(n, spong_plant) for n in ("lqr", "spong", "ncpfl")}
    cmp = compare_grid(
        spong_plant, ctrls, thp_deg=(-4.0, 4.0, 3), tha_deg=(-4.0, 4.0, 2), t_final=2.5
    )
    from acrobot.viz.compare import plot_compare_basins

    fig = plot_compare_basins(cmp)
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible() and ax.get_title()]
    assert [t.split(":")[0] for t in titles] == list(ctrls)
    with pytest.raises(ValueError, match="not made on a grid"):
        cmp.grid = None
        plot_compare_basins(cmp)


# ----------------------------------------------------------------------------- the CLI
def cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_writes_table_markdown_csv_and_plot(capsys, tmp_path):
    md, cs, png = tmp_path / "c.md", tmp_path / "c.csv", tmp_path / "c.png"
    code, out, err = cli(capsys, "compare", "--preset", "spong", "--controllers", "lqr,spong",
                         "--thp", "-3,3,2", "--tha", "0,0,1", "--t-final", "2.5", "--markdown",
                         str(md), "--csv", str(cs), "--plot", str(png))  # fmt: skip
    assert code == 0, err
    assert "lqr" in out and "spong" in out and "effort" in out
    assert md.read_text(encoding="utf-8").count("\n| ") == 3  # header and two controllers
    assert cs.read_text().splitlines()[1].startswith("lqr,")
    assert png.stat().st_size > 0


@pytest.mark.parametrize(
    "args, match",
    [
        (["--controllers", "lqr,foo"], "unknown controller"),
        (["--controllers", "lqr,lqr"], "named twice"),
        (["--preset", "nosuch"], "invalid choice"),
        (["--set", "random", "--plot", "x.png"], "needs --set grid"),
        (["--thp", "10,-10,3"], "LO must not exceed HI"),
        (["--controllers", "lqr", "--gains", "1,2,3,4"], "none of lqr has parameter Kpt"),
    ],
)
def test_cli_bad_input_one_line_exit_2(capsys, tmp_path, monkeypatch, args, match):
    monkeypatch.chdir(tmp_path)
    # --t-final above the default --hold (2 s): a shorter run is refused by that rule first
    code, out, err = cli(capsys, "compare", "--t-final", "2.5", *args)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and match in err, err
    assert "Traceback" not in err
