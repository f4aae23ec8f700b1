r"""Compiled kernel of the side-by-side comparison: the batch scheme plus cost accumulators.

One row is the scheme of :mod:`acrobot.kernels` (and so of :func:`acrobot.simulate`,
``method="rk4"``, zero-order hold), the same operations in the same order through the same
compiled cores (``acrobot.kernels.control_torque`` for the controller,
:func:`acrobot.integrate.rk4_hold_step` for the RK4 step of eq. (1)–(3) and
:func:`acrobot.integrate.state_ok` for a divergence): its states equal
:func:`acrobot.batch.simulate_many`'s bit for bit (``tests/test_compare.py``). Instead of a
trajectory it accumulates, with ``u_k`` the torque applied over step ``k`` (held, ZOH) and
``n`` steps:

- effort ``Σ_{k<n} u_k² dt`` [N² m² s]: ``∫ τa² dt``, exact for the held torque;
- energy ``Σ_{k<n} |u_k (θa,k+1 − θa,k)|`` [J]: ``∫ |τa θ̇a| dt`` with the torque held over
  the step (exact unless θ̇a changes sign inside a step: an O(dt²) difference per step);
- smoothness: the population standard deviation (``np.std``, ddof = 0) of the ``n``
  differences ``Δτ_k = u_{k+1} − u_k`` of the sampled torques ``u_0 … u_n`` (``u_n`` is the
  controller's output at the last sample, as in :attr:`acrobot.Trajectory.u`), by Welford's
  update [N m];
- what the batch kernel tracks: the first bad sample, the last sample outside the
  convergence box, the largest ``|τa|`` (every sample, the last included) and the range of
  the unwrapped ``θa``.

A row that diverges stops there; its accumulators cover the steps taken before.

Cache freshness: :mod:`acrobot._jit` stamps the numba cache of every compiled function of
the package with all its compiled sources.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .._jit import jit
from ..integrate import rk4_hold_step, state_ok
from ..kernels import (
    ControllerRow,
    kernel_rows,
    put_state,
    raise_failures,
    sample_step,
    step_args,
    store_row,
    unpack_table,
    widen_range,
    worker_threads,
)
from .simd.perturbed import fast_rows, run_fast

__all__ = ["METRIC_NAMES", "run_metrics"]

#: Per-row outputs of :func:`run_metrics` besides the final state.
METRIC_NAMES = (
    "k_fail",
    "last_out",
    "max_abs_torque",
    "tha_min",
    "tha_max",
    "effort",
    "energy",
    "smoothness",
)


# ------------------------------------------------------------------------- one row
@jit
def _welford(d, count, mean, m2):
    """Welford's update of the count, mean and sum of squared deviations with the value
    ``d``: ``(count, mean, m2)``."""
    count += 1
    delta = d - mean
    mean += delta / count
    m2 += delta * (d - mean)
    return count, mean, m2


@njit(cache=True, fastmath=False, error_model="numpy")
def _metrics_row(p, kind, data, lim, period, state, x0, n, dt, runaway, ang_tol, rate_tol, xf):
    """Integrate one row for ``n`` steps (module docstring), the controller run every
    ``period`` steps with the row's ``state``; writes the last state into ``xf`` (4,).
    Returns ``(k_fail, last_out, umax, tha_min, tha_max, effort, energy, smoothness)``."""
    thp = x0[0]
    tha = x0[1]
    dthp = x0[2]
    dtha = x0[3]
    last_out = -1
    k_fail = -1
    umax = 0.0
    amin = tha
    amax = tha
    effort = 0.0
    energy = 0.0
    d_n = 0  # Welford over Δτ
    d_mean = 0.0
    d_m2 = 0.0
    u_prev = 0.0
    u = 0.0
    k_next = 0
    for k in range(n):
        tk = k * dt
        u, last_out, umax, k_next = sample_step(kind, data, state, lim, k, tk, thp, tha, dthp,
                                            dtha, ang_tol, rate_tol, last_out, umax, u,
                                            k_next, period)  # fmt: skip
        if k > 0:
            d_n, d_mean, d_m2 = _welford(u - u_prev, d_n, d_mean, d_m2)
        u_prev = u
        tha_k = tha
        # the RK4 step of eq. (1)-(3), no tip force in a comparison run
        thp, tha, dthp, dtha = rk4_hold_step(p, thp, tha, dthp, dtha, 0.0, u, 0.0, 0.0, dt)
        if not state_ok(thp, tha, dthp, dtha, runaway):
            k_fail = k + 1
            break
        effort += u * u * dt  # ∫ τa² dt over the step (held torque)
        energy += abs(u * (tha - tha_k))  # ∫ |τa θ̇a| dt over the step
        amin, amax = widen_range(tha, amin, amax)
    if k_fail < 0:
        u, last_out, umax, k_next = sample_step(kind, data, state, lim, n, n * dt, thp, tha, dthp,
                                            dtha, ang_tol, rate_tol, last_out, umax, u,
                                            k_next, period)  # fmt: skip
        d_n, d_mean, d_m2 = _welford(u - u_prev, d_n, d_mean, d_m2)
    put_state(xf, thp, tha, dthp, dtha)
    smooth = math.sqrt(d_m2 / d_n) if d_n > 0 else math.nan
    return k_fail, last_out, umax, amin, amax, effort, energy, smooth


@njit(parallel=True, cache=True, fastmath=False, error_model="numpy")
def _metrics_kernel(p_rows, p_idx, kinds, data, lims, periods, c_idx, x0s, states, n, dt,
                    runaway, ang_tol, rate_tol, xf, out):  # fmt: skip
    """Every row of ``x0s`` (N, 4) in parallel; row ``i`` uses the plant ``p_rows[p_idx[i]]``
    and the controller ``(kinds, data, lims, periods)[c_idx[i]]`` with the state
    ``states[i]``. ``out`` (N, 8) receives the values of :data:`METRIC_NAMES` (integers as
    floats)."""
    for i in prange(x0s.shape[0]):
        c = c_idx[i]
        r = _metrics_row(
            p_rows[p_idx[i]],
            kinds[c],
            data[c],
            lims[c],
            periods[c],
            states[i],
            x0s[i],
            n,
            dt,
            runaway,
            ang_tol,
            rate_tol,
            xf[i],
        )
        store_row(out[i], r)


# --------------------------------------------------------------------- Python side
def run_metrics(
    p_rows: np.ndarray,
    p_idx: np.ndarray,
    specs: list[ControllerRow],
    c_idx: np.ndarray,
    x0s: np.ndarray,
    n: int,
    dt: float,
    runaway: float,
    ang_tol: float,
    rate_tol: float,
    torque_limit: float = math.inf,
    workers: int | None = None,
    precision: str = "exact",
) -> dict[str, np.ndarray]:
    """Run the metrics kernel on rows ``x0s`` (N, 4).

    Parameters
    ----------
    p_rows : ndarray, shape (P, 13)
        Plant parameter vectors (``AcrobotParams.plant_array``); row ``i`` uses ``p_idx[i]``.
    specs : list of ControllerRow
        Controllers (:func:`acrobot.kernels.controller_spec`); row ``i`` uses
        ``c_idx[i]``.
    x0s : ndarray, shape (N, 4)
        Initial states [rad, rad/s].
    n, dt : int, float
        Steps and step [s].
    runaway : float
        Joint-rate bound [rad/s] beyond which a row counts as diverged.
    ang_tol, rate_tol : float
        Convergence box [rad, rad/s].
    torque_limit : float
        Run-wide torque limit [N m] (``inf`` for none), combined with each controller's.
    workers : int, optional
        numba threads (default all).
    precision : {"exact", "fast"}
        ``"exact"`` (default): this module's scalar kernel. ``"fast"``: the SIMD kernel of
        :mod:`acrobot.batch.simd.perturbed` with no perturbation (equal to rounding; rows of
        a controller kind without a lane form run here).

    Returns
    -------
    dict
        ``x_final`` (N, 4) and, shape (N,), ``k_fail`` (sample index of the first bad state
        or -1), ``last_out`` (last sample index outside the box or -1), ``max_abs_torque``
        [N m], ``tha_min``, ``tha_max`` [rad], ``effort`` [N² m² s], ``energy`` [J],
        ``smoothness`` [N m] (module docstring).
    """
    if precision not in ("exact", "fast"):
        raise ValueError(f"precision must be 'exact' or 'fast', got {precision!r}")
    rows = x0s.shape[0]
    if precision == "fast":
        fast = fast_rows(specs, c_idx)
        res: dict[str, np.ndarray] = {"x_final": np.empty((rows, 4))}
        res.update({k: np.empty(rows, dtype=np.int64 if k[0] in "kl" else np.float64)
                    for k in METRIC_NAMES})  # fmt: skip
        i = np.flatnonzero(fast)
        if i.size:
            z = np.zeros(i.size, dtype=np.int64)
            sub = run_fast(p_rows, specs, np.ascontiguousarray(x0s[i], dtype=np.float64), n,
                           dt, np.asarray(p_idx)[i], np.asarray(c_idx)[i], z, np.ones(i.size),
                           np.zeros((1, 1, 2)), z, np.zeros((1, 1)), z, np.zeros((1, 0, 4)),
                           z, runaway, ang_tol, rate_tol, torque_limit, workers)  # fmt: skip
            for k in res:
                res[k][i] = sub[k]
        j = np.flatnonzero(~fast)
        if j.size:
            sub = run_metrics(p_rows, np.asarray(p_idx)[j], specs, np.asarray(c_idx)[j], x0s[j],
                              n, dt, runaway, ang_tol, rate_tol, torque_limit, workers)  # fmt: skip
            if "controller_state" in sub:  # stateful rows run here (the others: s0 = 0)
                res["controller_state"] = np.zeros((rows, sub["controller_state"].shape[1]))
            for k in res:
                res[k][j] = sub[k]
        return res
    args = kernel_rows(p_rows, p_idx, specs, c_idx, x0s, torque_limit)
    xf = np.empty((rows, 4))
    out = np.empty((rows, len(METRIC_NAMES)))
    with worker_threads(rows, workers):
        _metrics_kernel(*args, *step_args(n, dt, runaway, ang_tol, rate_tol), xf, out)
    raise_failures(specs, args.data)  # a user function's non-finite torque or exception
    res = {"x_final": xf, **unpack_table(out, METRIC_NAMES)}
    if args.states.shape[1] > 0:
        res["controller_state"] = args.states
    return res
