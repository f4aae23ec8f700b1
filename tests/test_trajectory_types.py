"""One run, two layouts (issue 22, item 3): a simulated run (:class:`acrobot.simulate.Trajectory`,
elbow torque ``u`` (N,)) and a RealAIGym record (:class:`acrobot.analysis.realaigym.Trajectory`,
both torques ``u`` (N, 2)) convert into each other explicitly, and every scorer and plot that
needs the other layout converts implicitly (it used to fail with a bare ``IndexError``)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from acrobot import simulate
from acrobot.analysis import realaigym as rg
from acrobot.controllers import LQR
from acrobot.params import AcrobotParams

PAPER = AcrobotParams.paper()


@pytest.fixture(scope="module")
def run():
    """A short LQR run from a small tilt under a torque limit (the Python path: no compile)."""
    return simulate(PAPER, LQR(PAPER), np.array([0.01, -0.02, 0.0, 0.0]), 0.5, 1e-3,
                    torque_limit=150.0)  # fmt: skip


def test_a_simulated_run_converts_to_their_layout(run):
    rec = rg.Trajectory.from_run(run)
    np.testing.assert_array_equal(rec.t, run.t)
    np.testing.assert_array_equal(rec.x, run.x)
    assert rec.u.shape == (run.t.size, 2)
    np.testing.assert_array_equal(rec.u[:, 1], run.u)
    np.testing.assert_array_equal(rec.u[:, 0], 0.0)  # the passive shoulder
    assert rg.as_trajectory(rec) is rec  # their layout passes as it is


def test_scorers_accept_a_simulated_run(run):
    rec = rg.Trajectory.from_run(run)
    direct = rg.criteria(PAPER, run)
    assert direct == rg.criteria(PAPER, rec)
    assert direct.max_tau == pytest.approx(np.max(np.abs(run.u))) and direct.max_tau > 0.0
    assert rg.energy(run) == rg.energy(rec) > 0.0
    assert rg.to_csv_text(run) == rg.to_csv_text(rec)
    assert rg.uptime(PAPER, run) == pytest.approx(run.t[-1])  # near upright throughout


def test_a_record_converts_back_to_a_run(run):
    back = rg.Trajectory.from_run(run).to_run(PAPER)
    np.testing.assert_array_equal(back.u, run.u)
    np.testing.assert_array_equal(back.x, run.x)
    np.testing.assert_array_equal(back.sip, run.sip)  # the plant's CoM: the params came along
    driven = rg.Trajectory(run.t, run.x, np.ones((run.t.size, 2)))
    with pytest.raises(ValueError, match="shoulder"):
        driven.to_run(PAPER)


def test_anything_else_is_refused_by_name():
    with pytest.raises(TypeError, match="acrobot.simulate.Trajectory"):
        rg.criteria(PAPER, np.zeros((10, 4)))


def test_plots_take_either_layout(run):
    from matplotlib.figure import Figure

    from acrobot.viz import plot_timeseries, plot_trajectory

    fig = plot_timeseries(run, torque_limit=150.0)
    assert isinstance(fig, Figure)
    torques = fig.axes[2].lines[1].get_ydata()  # joint 2 (elbow) in their torque panel
    np.testing.assert_array_equal(torques, run.u)
    rec = rg.Trajectory.from_run(run)
    with pytest.raises(TypeError, match=r"to_run\(params\)"):
        plot_trajectory(rec)
    assert isinstance(plot_trajectory(rec.to_run(PAPER)), Figure)
