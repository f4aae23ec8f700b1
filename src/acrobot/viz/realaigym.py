"""RealAIGym's ``timeseries.png`` layout: positions, velocities and torques against time.

:func:`plot_timeseries` draws a :class:`~acrobot.analysis.realaigym.Trajectory` the way
their ``double_pendulum.utils.plotting.plot_timeseries`` does for the leaderboard: three
stacked panels sharing the time axis, joint 1 (shoulder) and joint 2 (elbow) in each, angles
in **their** convention (``q1 = θp + π``, 0 hanging) with lines at −π, 0, π, rates with a
line at 0, torques with lines at 0 and ±the torque limit. Data in, figure out.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .plots import figure_of, new_figure, panel_axes

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Sequence

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..analysis.realaigym import Trajectory
    from ..simulate import Trajectory as Run

__all__ = ["plot_timeseries"]


def plot_timeseries(
    traj: Trajectory | Run,
    *,
    ax: Sequence[Axes] | None = None,
    torque_limit: float = 6.0,
    title: str | None = None,
) -> Figure:
    """Their time-series figure of ``traj``.

    Parameters
    ----------
    traj : Trajectory or acrobot.simulate.Trajectory
        Samples in this package's convention (drawn in theirs); a simulated run is drawn
        with a zero shoulder torque (:func:`~acrobot.analysis.realaigym.as_trajectory`).
    ax : three Axes, optional
        Draw into these (positions, velocities, torques); else a new figure.
    torque_limit : float
        Elbow torque limit [N m], drawn as dashed lines.
    title : str, optional
        Figure title (a suptitle: drawn when given).

    Returns
    -------
    Figure
    """
    if ax is None:
        fig = new_figure(figsize=(9, 7), constrained_layout=True)
        axes = list(fig.subplots(3, 1, sharex=True))
    else:
        axes = panel_axes(ax, 3)
        fig = figure_of(axes[0])
    from ..analysis.realaigym import as_trajectory

    traj = as_trajectory(traj)
    ax_q, ax_v, ax_u = axes
    t = traj.t
    ax_q.plot(t, traj.x[:, 0] + math.pi, label="q1 (shoulder)")
    ax_q.plot(t, traj.x[:, 1], label="q2 (elbow)")
    for y in (-math.pi, 0.0, math.pi):
        ax_q.axhline(y, color="0.6", lw=0.6, ls="--")
    ax_q.set_ylabel("position [rad]")
    ax_v.plot(t, traj.x[:, 2], label="q̇1")
    ax_v.plot(t, traj.x[:, 3], label="q̇2")
    ax_v.axhline(0.0, color="0.6", lw=0.6, ls="--")
    ax_v.set_ylabel("velocity [rad/s]")
    ax_u.plot(t, traj.u[:, 0], label="u1")
    ax_u.plot(t, traj.u[:, 1], label="u2")
    for y in (-torque_limit, 0.0, torque_limit):
        ax_u.axhline(y, color="0.6", lw=0.6, ls="--")
    ax_u.set_ylabel("torque [N m]")
    ax_u.set_xlabel("time [s]")
    for a in axes:
        a.legend(loc="upper right", fontsize=8)
        a.grid(True, lw=0.4, alpha=0.5)
    if title:
        fig.suptitle(title)
    return fig
