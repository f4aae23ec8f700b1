"""The browser view of one run: the Acrobot animated, with its time histories.

:func:`run_page` takes a :class:`~acrobot.simulate.Trajectory` and returns one self-contained
HTML page: the links, the CoM and the equivalent variable-length pendulum (base to CoM,
length rs, angle θs) animated, with play/pause, a speed choice and a time scrubber, beside
the plots of θs, rs, τa and the joint angles θp, θa, whose cursor follows the animation
(click a plot to jump there); a push window is shaded on every plot and its force drawn at
the tip. Data in, string out: nothing simulated, nothing written.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..animate import frame_indices
from ._page import document

if TYPE_CHECKING:  # pragma: no cover
    from ...simulate import Trajectory

__all__ = ["run_page", "run_data"]


def _rounded(values: np.ndarray, decimals: int) -> list[float | None]:
    v = np.round(np.asarray(values, dtype=np.float64), decimals)
    return [None if not np.isfinite(e) else float(e) for e in v]


def run_data(
    traj: Trajectory, *, title: str | None = None, fps: float = 50.0, max_frames: int = 3000
) -> dict:
    """The data of :func:`run_page` (what the page's script reads).

    Parameters
    ----------
    traj : Trajectory
    title : str, optional
        Heading of the page (default "Acrobot run", with the controller's ``repr`` below).
    fps : float
        Frames per simulated second kept (at most ``max_frames`` in all, see
        :func:`acrobot.viz.animate.frame_indices`).
    max_frames : int

    Returns
    -------
    dict
        ``t`` [s], ``thp``, ``tha`` [rad] (the state's, for the links), ``ths`` [deg],
        ``rs`` [m] (the CoM, eq. 10, as a pendulum), ``tau`` [N m], ``push``, ``lp``, ``la``,
        ``r_upright`` [m], ``index`` (the trajectory sample of each frame), ``title``,
        ``lines`` (description).
    """
    t = np.asarray(traj.t, dtype=np.float64)
    idx, _ = frame_indices(t, fps, 1.0, int(max_frames))
    x = np.asarray(traj.x, dtype=np.float64)[idx]
    sip = traj.sip[idx]
    p = traj.params
    push = traj.push
    info = traj.info
    lines = [
        f"plant: lp = {p.lp:g} m, la = {p.la:g} m, mp = {p.mp:g} kg, ma = {p.ma:g} kg, "
        f"g = {p.g:g} m/s²",
        f"run: {info.get('method', 'rk4')}, dt = {info.get('dt', float('nan')):g} s, "
        f"{t[-1] - t[0]:g} s, {idx.size} frames kept of {t.size} samples",
    ]
    if info.get("controller") and title is None:  # a given title names the controller
        c = str(info["controller"])
        lines.insert(1, f"controller: {c if len(c) <= 200 else c[:197] + '...'}")
    if push is not None:
        lines.append(f"push: ({push.fx:g}, {push.fy:g}) N at the tip, "
                     f"{push.t_start:g} <= t < {push.t_end:g} s")  # fmt: skip
    return {
        "kind": "run",
        "title": title or "Acrobot run",
        "lines": lines,
        "lp": p.lp,
        "la": p.la,
        "r_upright": p.r_upright,
        "index": [int(i) for i in idx],
        "t": _rounded(t[idx], 6),
        "thp": _rounded(x[:, 0], 6),
        "tha": _rounded(x[:, 1], 6),
        "ths": _rounded(np.degrees(sip[:, 0]), 4),
        "rs": _rounded(sip[:, 1], 6),
        "tau": _rounded(np.asarray(traj.u, dtype=np.float64)[idx], 4),
        "push": None
        if push is None
        else {"fx": push.fx, "fy": push.fy, "t0": push.t_start, "t1": push.t_end},  # fmt: skip
    }


def run_page(
    traj: Trajectory, *, title: str | None = None, fps: float = 50.0, max_frames: int = 3000
) -> str:
    """One self-contained HTML page showing the run (arguments: :func:`run_data`).

    Returns
    -------
    str
        The page; write it to a ``.html`` file and open it in any browser.
    """
    data = run_data(traj, title=title, fps=fps, max_frames=max_frames)
    return document(data["title"], data, ("common.js", "run.js"))
