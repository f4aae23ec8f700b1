"""The Python side of the kernels: the arrays a kernel reads and writes, its threads, and the
two entry points :func:`run_rows` (many rows) and :func:`simulate_row` (one trajectory)."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from typing import NamedTuple

import numba
import numpy as np

from .kinds import initial_states, pack_specs
from .row import ROW_OUTPUTS, _batch_kernel
from .spec import ControllerRow
from .user import raise_failures


# --------------------------------------------------------------------- Python side
def empty_outputs(rows: int, n_rec: int) -> dict[str, np.ndarray]:
    """Output arrays of the kernel for ``rows`` rows and ``n_rec`` recorded samples:
    ``x_final`` (rows, 4), ``k_fail`` (rows,) sample index of the first bad state or -1,
    ``last_out`` (rows,) last sample index outside the convergence box or -1,
    ``max_abs_torque``, ``tha_min``, ``tha_max`` (rows,), ``x`` (rows, n_rec, 4), ``u``
    (rows, n_rec)."""
    return {
        "x": np.empty((rows, n_rec, 4)),
        "u": np.empty((rows, n_rec)),
        "x_final": np.empty((rows, 4)),
        "k_fail": np.empty(rows, dtype=np.int64),
        "last_out": np.empty(rows, dtype=np.int64),
        "max_abs_torque": np.empty(rows),
        "tha_min": np.empty(rows),
        "tha_max": np.empty(rows),
    }


#: Per-row outputs that are sample indices: int64 in the results, floats in a kernel's table.
SAMPLE_INDEX_OUTPUTS = ("k_fail", "last_out", "k_stop")
#: Outputs that take more than one column of a kernel's table, and how many.
_WIDTHS = {"x_final": 4}


class KernelRows(NamedTuple):
    """The leading arguments every row kernel of the package takes, in its order, as the
    kernels want them (C-contiguous float64 and int64): plant rows, the plant of each row,
    the packed controllers (:func:`pack_specs`) and the controller of each row, the
    initial states and each row's controller state. ``kernel(*rows, ...)`` passes them."""

    p_rows: np.ndarray  # (P, 13) plant vectors
    p_idx: np.ndarray  # (N,) int64
    kinds: np.ndarray  # (C,) int64
    data: np.ndarray  # (C, m) controller data
    lims: np.ndarray  # (C,) [N m] torque limits
    periods: np.ndarray  # (C,) int64 control periods [steps]
    c_idx: np.ndarray  # (N,) int64
    x0s: np.ndarray  # (N, 4) [rad, rad/s]
    states: np.ndarray  # (N, s) each row's controller state, updated in place


def kernel_rows(
    p_rows: np.ndarray,
    p_idx: np.ndarray,
    specs: list[ControllerRow],
    c_idx: np.ndarray,
    x0s: np.ndarray,
    torque_limit: float,
    states: np.ndarray | None = None,
) -> KernelRows:
    """The :class:`KernelRows` of rows ``x0s`` (N, 4) with plants ``p_rows[p_idx]`` and the
    controllers ``specs[c_idx]`` (:func:`controller_spec` rows, each limit combined with the
    run-wide ``torque_limit`` [N m]). ``states`` (N, s): the rows' controller states to
    continue from (a C-contiguous float64 array is used in place); default each row's
    ``state0`` (:func:`initial_states`)."""
    packed = pack_specs(specs, torque_limit)
    c_idx = np.ascontiguousarray(c_idx, dtype=np.int64)
    if states is None:
        states = initial_states(specs, c_idx)
    return KernelRows(
        np.ascontiguousarray(p_rows, dtype=np.float64),
        np.ascontiguousarray(p_idx, dtype=np.int64),
        packed.kinds,
        packed.data,
        packed.lims,
        packed.periods,
        c_idx,
        np.ascontiguousarray(x0s, dtype=np.float64),
        np.ascontiguousarray(states, dtype=np.float64),
    )


def step_args(
    n: int, dt: float, runaway: float, ang_tol: float, rate_tol: float
) -> tuple[int, float, float, float, float]:
    """The step arguments every row kernel takes after its rows, typed as compiled: steps,
    step [s], runaway rate [rad/s], convergence box [rad, rad/s]."""
    return int(n), float(dt), float(runaway), float(ang_tol), float(rate_tol)


def unpack_table(
    table: np.ndarray,
    names: tuple[str, ...],
    into: dict[str, np.ndarray] | None = None,
    rows: np.ndarray | slice = slice(None),
) -> dict[str, np.ndarray]:
    """The columns of a kernel's per-row float table (N, ·) by name, in order: one column a
    name (``x_final``: four), the sample indices (:data:`SAMPLE_INDEX_OUTPUTS`) as int64.

    Without ``into``, new arrays; with it, written into ``into[name][rows]`` in place.
    """
    out = {} if into is None else into
    j = 0
    for name in names:
        w = _WIDTHS.get(name, 1)
        col = table[:, j] if w == 1 else table[:, j : j + w]
        j += w
        col = col.astype(np.int64) if name in SAMPLE_INDEX_OUTPUTS else col.copy()
        if into is None:
            out[name] = col
        else:
            out[name][rows] = col
    return out


@contextlib.contextmanager
def worker_threads(rows: int, workers: int | None) -> Iterator[None]:
    """Run a parallel kernel over ``rows`` rows on ``workers`` numba threads (default all, at
    most one per row) in dynamic chunks of about an eighth of a thread's share (rows that
    diverge early end early); the previous thread count is restored afterwards."""
    previous = numba.get_num_threads()
    top = numba.config.NUMBA_NUM_THREADS if workers is None else int(workers)
    numba.set_num_threads(max(1, min(top, rows)))
    try:
        with numba.parallel_chunksize(max(1, rows // (8 * top))):
            yield
    finally:
        numba.set_num_threads(previous)


def run_rows(
    p_rows: np.ndarray,
    p_idx: np.ndarray,
    specs: list[ControllerRow],
    c_idx: np.ndarray,
    pushes: np.ndarray,
    q_idx: np.ndarray,
    x0s: np.ndarray,
    n: int,
    dt: float,
    runaway: float,
    ang_tol: float,
    rate_tol: float,
    rec_every: int,
    torque_limit: float,
    out: dict[str, np.ndarray] | None = None,
    states: np.ndarray | None = None,
    end: bool = True,
) -> dict[str, np.ndarray]:
    """Run the compiled kernel on rows ``x0s`` (N, 4); the low-level entry point.

    Parameters
    ----------
    p_rows : ndarray, shape (P, 9)
        Plant parameter vectors (``AcrobotParams.as_array``); row ``i`` uses ``p_idx[i]``.
    specs : list of ControllerRow
        Controllers (:func:`controller_spec`); row ``i`` uses ``c_idx[i]``.
    pushes : ndarray, shape (Q, 4)
        ``(Fx, Fy, t_start, t_end)`` [N, N, s, s] (``inf, inf`` window for none); row ``i``
        uses ``q_idx[i]``.
    n, dt : int, float
        Steps and step [s].
    runaway : float
        Joint-rate bound [rad/s] beyond which a row counts as diverged.
    ang_tol, rate_tol : float
        Convergence box [rad, rad/s].
    rec_every : int
        Record every ``rec_every``-th sample (0: record nothing).
    torque_limit : float
        Run-wide torque limit [N m] (``inf`` for none), combined with each controller's.
    out : dict, optional
        Arrays of :func:`empty_outputs` (C-contiguous, N rows) to write into.
    states : ndarray, shape (N, s), optional
        The rows' controller states to start from (default each controller's ``state0``).
    end : bool
        False for a time block of a longer run: the last sample is the next block's first
        (neither checked nor a control update here).

    Returns
    -------
    dict
        ``out``, filled, with ``controller_state`` (N, s): each row's controller state at
        the end.
    """
    rows = kernel_rows(p_rows, p_idx, specs, c_idx, x0s, torque_limit, states)
    if out is None:
        out = empty_outputs(x0s.shape[0], n // rec_every + 1 if rec_every > 0 else 0)
    table = np.empty((x0s.shape[0], len(ROW_OUTPUTS)))
    _batch_kernel(
        *rows,
        np.ascontiguousarray(pushes, dtype=np.float64),
        np.ascontiguousarray(q_idx, dtype=np.int64),
        *step_args(n, dt, runaway, ang_tol, rate_tol),
        int(rec_every),
        bool(end),
        out["x"],
        out["u"],
        out["x_final"],
        table,
    )
    unpack_table(table, ROW_OUTPUTS, into=out)
    out["controller_state"] = rows.states
    raise_failures(specs, rows.data)
    return out


def simulate_row(
    p: np.ndarray,
    spec: ControllerRow,
    x0: np.ndarray,
    n: int,
    dt: float,
    push,
    torque_limit: float,
    runaway: float,
) -> tuple[np.ndarray, np.ndarray, int, np.ndarray, np.ndarray]:
    """One full trajectory by the batch kernel (the compiled engine of ``simulate``).

    Parameters
    ----------
    p : ndarray, shape (9,)
        Plant parameters (``AcrobotParams.as_array``).
    spec : ControllerRow
        From :func:`controller_spec`.
    x0 : ndarray, shape (4,)
        Initial state [rad, rad/s].
    n, dt : int, float
        Steps and step [s].
    push : Push or None
        Tip force over a window.
    torque_limit : float
        Torque limit [N m] (``inf`` for none).
    runaway : float
        Joint-rate bound [rad/s].

    Returns
    -------
    x : ndarray, shape (n + 1, 4)
        States (NaN after a divergence).
    u : ndarray, shape (n + 1,)
        Torque applied from each sample [N m].
    k_fail : int
        Sample index of the first non-finite or runaway state, -1 if none.
    x_last : ndarray, shape (4,)
        Last state computed (the bad one if ``k_fail >= 0``).
    state : ndarray, shape (s,)
        The controller's state at the end (empty for a stateless one).
    """
    q = (
        (0.0, 0.0, math.inf, math.inf)
        if push is None
        else (push.fx, push.fy, push.t_start, push.t_end)
    )
    zero = np.zeros(1, dtype=np.int64)
    previous = numba.get_num_threads()
    numba.set_num_threads(1)  # one row: waking a second thread only costs time
    try:
        out = run_rows(
            np.asarray(p, dtype=np.float64)[None, :],
            zero,
            [spec],
            zero,
            np.array([q], dtype=np.float64),
            zero,
            np.asarray(x0, dtype=np.float64)[None, :],
            n,
            dt,
            runaway,
            0.0,
            0.0,
            1,
            torque_limit,
        )
    finally:
        numba.set_num_threads(previous)
    state = out["controller_state"][0]
    return out["x"][0], out["u"][0], int(out["k_fail"][0]), out["x_final"][0], state
