"""Down-sampled trajectories of the cells of a map, for playing them back (the browser view).

A basin map or a comparison keeps one outcome per initial state, not its trajectory. To play
a cell's run, :func:`replay_rows` runs those initial states again through
:func:`acrobot.batch.simulate_many` (the same engine and scheme, so the same bits as the map:
the last recorded state equals the map's ``x_final`` when the step count is a multiple of the
recording stride) and keeps the joint angles every ``frame_dt`` seconds. A big map can be
replayed on a regular subset of its cells (:func:`subset_rows`). :func:`basin_replays` and
:func:`compare_replays` do it for a basin Dataset and a
:class:`~acrobot.analysis.compare.CompareResult`. Returns data; draws nothing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..controllers.base import Controller
from ..params import AcrobotParams
from ..records import Record

__all__ = ["Replays", "replay_rows", "subset_rows", "basin_states", "basin_replays",
           "compare_replays", "DEFAULT_FRAME_DT", "DEFAULT_MAX_CELLS"]  # fmt: skip

#: Default sampling of a replayed run [s] (10 frames per simulated second).
DEFAULT_FRAME_DT = 0.1
#: Default cap on the replayed cells of one map (a 37 x 37 map is replayed whole).
DEFAULT_MAX_CELLS = 1600


@dataclass(frozen=True, repr=False)
class Replays(Record):
    """Recorded joint angles of some rows of a set of initial states.

    Attributes
    ----------
    rows : ndarray of int, shape (k,)
        Which rows of the set were replayed (indices into its ``x0s``), increasing.
    t : ndarray, shape (m,)
        Sample times [s], ``0, frame_dt, ...``.
    angles : ndarray, shape (k, m, 2)
        ``(θp, θa)`` [rad] at each sample, unwrapped; NaN after a divergence.
    frame_dt : float
        Sampling [s] (a whole number of RK4 steps).
    """

    rows: np.ndarray
    t: np.ndarray
    angles: np.ndarray
    frame_dt: float


def subset_rows(shape: Sequence[int], max_cells: int | None) -> np.ndarray:
    """A regular subset of the cells of a ``(n_p, n_a)`` grid, at most ``max_cells`` of them.

    Every ``s``-th point along each axis (the smallest stride ``s`` that fits), so the subset
    covers the whole map evenly. Rows are θp-major (θa fastest), as in a basin map.

    Parameters
    ----------
    shape : (n_p, n_a)
        Grid size.
    max_cells : int or None
        Cap, >= 1; ``None`` for every cell.

    Returns
    -------
    ndarray of int
        Flat row indices, increasing.
    """
    n_p, n_a = (int(v) for v in shape)
    if max_cells is not None and (isinstance(max_cells, bool) or int(max_cells) < 1):
        raise ValueError(f"max_cells must be a positive integer, got {max_cells!r}")
    stride = 1
    if max_cells is not None:
        while math.ceil(n_p / stride) * math.ceil(n_a / stride) > int(max_cells):
            stride += 1
    ip, ia = np.meshgrid(np.arange(0, n_p, stride), np.arange(0, n_a, stride), indexing="ij")
    return np.sort((ip * n_a + ia).ravel())


def replay_rows(
    params: AcrobotParams,
    controller: Controller | None,
    x0s: np.ndarray,
    t_final: float,
    dt: float,
    *,
    rows: Sequence[int] | np.ndarray | None = None,
    frame_dt: float = DEFAULT_FRAME_DT,
    torque_limit: float | None = None,
    workers: int | None = None,
) -> Replays:
    """Run ``x0s[rows]`` again and keep their joint angles every ``frame_dt`` seconds.

    Parameters
    ----------
    params : AcrobotParams
    controller : controller or None
        As for :func:`acrobot.batch.simulate_many`.
    x0s : ndarray, shape (N, 4)
        Initial states [rad, rad/s].
    t_final, dt : float
        Duration and RK4 step [s] (those of the map).
    rows : sequence of int, optional
        Rows to replay; default all.
    frame_dt : float
        Sampling [s], rounded to a whole number (>= 1) of steps.
    torque_limit : float, optional
        Torque clip [N m], as in the map.
    workers : int, optional
        numba threads.

    Returns
    -------
    Replays
    """
    from ..batch import simulate_many

    x0s = np.asarray(x0s, dtype=np.float64)
    idx = np.arange(x0s.shape[0]) if rows is None else np.unique(np.asarray(rows, dtype=int))
    if idx.size and (idx[0] < 0 or idx[-1] >= x0s.shape[0]):
        raise ValueError(f"rows must index the {x0s.shape[0]} initial states")
    if not (math.isfinite(frame_dt) and frame_dt > 0):
        raise ValueError(f"frame_dt must be positive, got {frame_dt}")
    every = max(1, int(round(frame_dt / dt)))
    res = simulate_many(params, controller, x0s[idx], t_final, dt, record_every=every,
                        torque_limit=torque_limit, workers=workers)  # fmt: skip
    assert res.x is not None  # recorded
    return Replays(rows=idx, t=np.asarray(res.t), angles=np.asarray(res.x[:, :, :2]),
                   frame_dt=every * float(dt))  # fmt: skip


def basin_states(ds: Any) -> np.ndarray:
    """Initial states of every cell of a basin Dataset, rows ``(velocity, θp, θa)``-ordered
    (θa fastest) like :func:`~acrobot.analysis.basin.basin_rows`: shape ``(V n_p n_a, 4)``
    [rad, rad/s]."""
    thp = np.radians(np.asarray(ds["theta_p"].values, dtype=np.float64))
    tha = np.radians(np.asarray(ds["theta_a"].values, dtype=np.float64))
    vel = np.column_stack([np.atleast_1d(ds["dthp"].values), np.atleast_1d(ds["dtha"].values)])
    iv, ip, ia = np.unravel_index(np.arange(vel.shape[0] * thp.size * tha.size),
                                  (vel.shape[0], thp.size, tha.size))  # fmt: skip
    return np.column_stack([thp[ip], tha[ia], vel[iv, 0], vel[iv, 1]])


def basin_replays(
    ds: Any,
    controller: Controller | None,
    *,
    frame_dt: float = DEFAULT_FRAME_DT,
    max_cells: int | None = DEFAULT_MAX_CELLS,
    workers: int | None = None,
) -> list[Replays]:
    """Replays of a basin map's cells, one :class:`Replays` per velocity slice.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`~acrobot.analysis.basin.basin_map` (plant, ``t_final``, ``dt`` read from
        its attributes).
    controller : controller or None
        The one the map was made with (its limits included).
    frame_dt : float
        Sampling [s].
    max_cells : int or None
        Replay at most this many cells per slice (a regular subset, :func:`subset_rows`).
    workers : int, optional

    Returns
    -------
    list of Replays
        ``rows`` index the cells of the slice (θp-major).
    """
    params = AcrobotParams(**ds.attrs["params"])
    n_p, n_a = ds.sizes["theta_p"], ds.sizes["theta_a"]
    x0s = basin_states(ds).reshape(-1, n_p * n_a, 4)
    keep = subset_rows((n_p, n_a), max_cells)
    return [replay_rows(params, controller, x0s[k], float(ds.attrs["t_final"]),
                        float(ds.attrs["dt"]), rows=keep, frame_dt=frame_dt, workers=workers)
            for k in range(x0s.shape[0])]  # fmt: skip


def compare_replays(
    result: Any,
    controllers: Mapping[str, Any],
    *,
    frame_dt: float = DEFAULT_FRAME_DT,
    max_cells: int | None = DEFAULT_MAX_CELLS,
    torque_limit: float | None = None,
    workers: int | None = None,
) -> Mapping[str, Replays]:
    """Replays of a grid comparison's cells, one :class:`Replays` per controller.

    Parameters
    ----------
    result : CompareResult
        From :func:`~acrobot.analysis.compare.compare_grid` (``result.grid`` set).
    controllers : mapping name -> controller
        The controllers it compared (same names).
    frame_dt, max_cells, workers
        As for :func:`basin_replays`.
    torque_limit : float, optional
        The comparison's torque clip [N m].

    Returns
    -------
    dict name -> Replays
    """
    if result.grid is None:
        raise ValueError("the comparison was not made on a grid: no cells to replay")
    missing = [n for n in result.names if n not in controllers]
    if missing:
        raise ValueError(f"no controller given for {', '.join(missing)}")
    shape = (len(result.grid["theta_p_deg"]), len(result.grid["theta_a_deg"]))
    keep = subset_rows(shape, max_cells)
    return {name: replay_rows(result.params, controllers[name], result.x0s, result.t_final,
                              result.dt, rows=keep, frame_dt=frame_dt,
                              torque_limit=torque_limit, workers=workers)
            for name in result.names}  # fmt: skip
