r"""Compiled kernel of the robustness benchmark: the batch scheme with an imperfect loop.

One row is the scheme of :mod:`acrobot.kernels` (classical RK4, step ``dt``, samples
``t_k = k dt``, everything the controller decides held over the step) with, at each step
``k``, in this order:

1. measurement: the state of sample ``max(k − d, 0)`` (a delay of ``d`` steps; before the
   first ``d`` steps the controller sees the initial state), plus the pre-drawn velocity
   noise ``(ν_p,k, ν_a,k)`` [rad/s] on ``(θ̇p, θ̇a)`` (angles are measured exactly);
2. command: ``τcmd = clip(ctrl(t_k, x_meas), L)`` through ``acrobot.kernels.control_torque``;
3. actuator: the response lag ``τ ← τ + κ (τcmd − τ)`` (``τ = 0`` before the first step;
   ``κ = 1`` is the ideal actuator and is applied as ``τ = τcmd`` exactly, ``κ > 1``
   overshoots), then the pre-drawn torque noise ``ε_k`` [N m] is added and the result is
   clipped again to ``[−L, L]`` (the motor's limit): ``u_k = clip(τ + ε_k, L)``;
4. disturbance: Gaussian pulses in time, ``a exp(−(t_k − μ)² / (2 σ²))`` on one of four
   channels, 0: a generalised torque on the **passive** joint, 1: on the elbow (added after
   the actuator, not clipped), 2, 3: a tip force ``Fx``, ``Fy`` [N]; evaluated at ``t_k``
   and held over the step like the torque;
5. the RK4 step :func:`acrobot.integrate.rk4_hold_step` of eq. (1)–(3) with the plant's own
   parameters (per row: a model mismatch) and friction; its
   :func:`acrobot.dynamics.accel_tq_jit` adds the passive-joint torque to the passive row of
   ``M q̈ = (τp, τa) + Jᵀ F − b``; a divergence is :func:`acrobot.integrate.state_ok` failing.

With no delay, no noise, ``κ = 1`` and no pulse, a row does the operations of the batch
kernel in the same order: its states equal :func:`acrobot.batch.simulate_many`'s
(``tests/test_robustness.py``). All random draws come from the caller (pre-generated with
NumPy, so a seed decides them, whatever the thread schedule). Besides the final state, the
kernel tracks the largest wrapped angle ``max_k max(|θp|, |θa|)`` (what "held" is decided
on, see :mod:`acrobot.analysis.robustness`), the last sample outside the convergence box,
the largest applied ``|u|`` and ``Σ u² dt``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .._jit import jit
from ..integrate import rk4_hold_step, state_ok
from ..kernels import (
    ControllerRow,
    clip_torque,
    control_torque,
    in_box,
    kernel_rows,
    nan_fill_from,
    put_state,
    raise_failures,
    record_sample,
    step_args,
    store_row,
    unpack_table,
    worker_threads,
)
from .pulses import CHANNELS, pulses_at
from .simd.perturbed import fast_rows, run_fast

__all__ = ["CHANNELS", "PERTURBED_OUTPUTS", "run_perturbed"]

#: Per-row outputs of :func:`run_perturbed` besides the final state and the recording.
PERTURBED_OUTPUTS = ("k_fail", "last_out", "max_abs_torque", "max_dev", "effort")


@jit
def _perturbed_row(
    p,
    kind,
    data,
    lim,
    period,
    state,
    x0,
    n,
    dt,
    runaway,
    ang_tol,
    rate_tol,
    delay,
    lag,
    vnoise,
    tnoise,
    pulses,
    rec_every,
    xrec,
    urec,
    xf,
):
    """One row (module docstring). ``vnoise`` (nv, 2) and ``tnoise`` (nt,) are read at step
    ``k`` when longer than 1 (a length-1 array means none). The command is computed every
    ``period`` steps with the row's controller ``state`` (updated in place) and held in
    between. Returns ``(k_fail, last_out, umax, max_dev, effort)``."""
    thp = x0[0]
    tha = x0[1]
    dthp = x0[2]
    dtha = x0[3]
    hist = np.empty((delay + 1, 4))  # ring buffer of the last delay + 1 samples
    for j in range(delay + 1):
        put_state(hist[j], thp, tha, dthp, dtha)
    use_v = vnoise.shape[0] > 1
    use_t = tnoise.shape[0] > 1
    has_pulses = pulses.shape[0] > 0
    last_out = -1
    k_fail = -1
    umax = 0.0
    effort = 0.0
    dev = max(abs(math.pi - (math.pi - thp) % (2.0 * math.pi)),
              abs(math.pi - (math.pi - tha) % (2.0 * math.pi)))  # fmt: skip
    tau = 0.0  # actuator state
    cmd = 0.0
    k_next = 0  # the next control update
    rec_next = 0 if rec_every > 0 else -1
    jrec = 0
    for k in range(n + 1):
        tk = k * dt
        if not in_box(thp, tha, dthp, dtha, ang_tol, rate_tol):
            last_out = k
        # 1. measurement: delayed, noisy rates
        put_state(hist[k % (delay + 1)], thp, tha, dthp, dtha)
        if k >= delay:  # sample k - delay, written delay steps ago, not yet overwritten
            old = (k - delay) % (delay + 1)
            mp_ = hist[old, 0]
            ma_ = hist[old, 1]
            mdp = hist[old, 2]
            mda = hist[old, 3]
        else:  # sample 0
            mp_ = x0[0]
            ma_ = x0[1]
            mdp = x0[2]
            mda = x0[3]
        if use_v:
            mdp = mdp + vnoise[k, 0]
            mda = mda + vnoise[k, 1]
        # 2. command, 3. actuator
        if k == k_next:
            cmd = clip_torque(control_torque(kind, data, state, tk, mp_, ma_, mdp, mda), lim)
            k_next += period
        if lag == 1.0:
            tau = cmd
        else:
            tau = tau + lag * (cmd - tau)
        eps = tnoise[k] if use_t else 0.0
        u = clip_torque(tau + eps, lim)  # the motor's limit on what is applied
        if abs(u) > umax:
            umax = abs(u)
        if k == rec_next:
            jrec = record_sample(xrec, urec, jrec, thp, tha, dthp, dtha, u)
            rec_next += rec_every
        if k == n:
            break
        # 4. disturbance, held over the step
        if has_pulses:
            tp, ta, fx, fy = pulses_at(pulses, tk)
        else:
            tp, ta, fx, fy = 0.0, 0.0, 0.0, 0.0
        ua = u + ta
        # 5. RK4 step of the plant, eq. (1)-(3)
        thp, tha, dthp, dtha = rk4_hold_step(p, thp, tha, dthp, dtha, tp, ua, fx, fy, dt)
        if not state_ok(thp, tha, dthp, dtha, runaway):
            k_fail = k + 1
            break
        effort += u * u * dt
        d = max(abs(math.pi - (math.pi - thp) % (2.0 * math.pi)),
                abs(math.pi - (math.pi - tha) % (2.0 * math.pi)))  # fmt: skip
        if d > dev:
            dev = d
    nan_fill_from(xrec, urec, jrec)
    put_state(xf, thp, tha, dthp, dtha)
    return k_fail, last_out, umax, dev, effort


@njit(parallel=True, cache=True, fastmath=False, error_model="numpy")
def _perturbed_kernel(
    p_rows,
    p_idx,
    kinds,
    data,
    lims,
    periods,
    c_idx,
    x0s,
    states,
    n,
    dt,
    runaway,
    ang_tol,
    rate_tol,
    delays,
    lags,
    vnoise,
    v_idx,
    tnoise,
    t_idx,
    pulses,
    q_idx,
    rec_every,
    xrec,
    urec,
    xf,
    out,
):
    """Every row of ``x0s`` (N, 4) in parallel. Row ``i``: plant ``p_rows[p_idx[i]]``,
    controller ``c_idx[i]`` with the state ``states[i]``, delay ``delays[i]`` steps, lag
    ``lags[i]``, velocity noise ``vnoise[v_idx[i]]`` (·, 2), torque noise
    ``tnoise[t_idx[i]]``, pulses
    ``pulses[q_idx[i]]`` (m, 4). ``out`` (N, 5) receives :data:`PERTURBED_OUTPUTS`."""
    for i in prange(x0s.shape[0]):
        c = c_idx[i]
        r = _perturbed_row(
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
            delays[i],
            lags[i],
            vnoise[v_idx[i]],
            tnoise[t_idx[i]],
            pulses[q_idx[i]],
            rec_every,
            xrec[i],
            urec[i],
            xf[i],
        )
        store_row(out[i], r)


# --------------------------------------------------------------------- Python side
def _index(value, rows: int, what: str) -> np.ndarray:
    if value is None:
        return np.zeros(rows, dtype=np.int64)
    idx = np.asarray(value, dtype=np.int64).ravel()
    if idx.shape != (rows,):
        raise ValueError(f"{what}: need one index per row ({rows}), got shape {idx.shape}")
    return idx


def run_perturbed(
    p_rows: np.ndarray,
    specs: list[ControllerRow],
    x0s: np.ndarray,
    n: int,
    dt: float,
    *,
    p_idx: np.ndarray | None = None,
    c_idx: np.ndarray | None = None,
    delays: np.ndarray | int = 0,
    lags: np.ndarray | float = 1.0,
    vnoise: np.ndarray | None = None,
    v_idx: np.ndarray | None = None,
    tnoise: np.ndarray | None = None,
    t_idx: np.ndarray | None = None,
    pulses: np.ndarray | None = None,
    q_idx: np.ndarray | None = None,
    runaway: float = 1e5,
    ang_tol: float = 0.0,
    rate_tol: float = 0.0,
    torque_limit: float = math.inf,
    record_every: int = 0,
    workers: int | None = None,
    precision: str = "exact",
) -> dict[str, np.ndarray]:
    """Run the perturbed-loop kernel on rows ``x0s`` (N, 4).

    Parameters
    ----------
    p_rows : ndarray, shape (P, 13)
        Plant vectors (``AcrobotParams.plant_array``); row ``i`` uses ``p_idx[i]`` (default 0).
    specs : list of ControllerRow
        Controllers (:func:`acrobot.kernels.controller_spec`); row ``i`` uses
        ``c_idx[i]`` (default 0).
    x0s : ndarray, shape (N, 4)
        True initial states [rad, rad/s].
    n, dt : int, float
        Steps and step [s].
    delays : int or ndarray (N,) of int
        Measurement delay [steps], >= 0.
    lags : float or ndarray (N,)
        Actuator response ``κ`` of ``τ ← τ + κ (τcmd − τ)``, > 0 (1: ideal).
    vnoise : ndarray, shape (V, n + 1, 2), optional
        Velocity measurement noise [rad/s] added at each sample; row ``i`` uses
        ``vnoise[v_idx[i]]``. Default: none.
    tnoise : ndarray, shape (T, n + 1), optional
        Torque noise [N m]; row ``i`` uses ``tnoise[t_idx[i]]``. Default: none.
    pulses : ndarray, shape (Q, m, 4), optional
        Gaussian pulses ``(μ [s], σ [s], amplitude, channel)`` (:data:`CHANNELS`); row ``i``
        uses ``pulses[q_idx[i]]``. Default: none.
    runaway : float
        Joint-rate bound [rad/s] of a divergence.
    ang_tol, rate_tol : float
        Convergence box [rad, rad/s] for ``last_out``.
    torque_limit : float
        Run-wide torque limit [N m] (``inf``: none), combined with each controller's.
    record_every : int
        Record every ``record_every``-th sample of the true state and the applied torque
        (0: nothing).
    workers : int, optional
        numba threads (default all).
    precision : {"exact", "fast"}
        ``"exact"`` (default): this module's scalar kernel. ``"fast"``: the SIMD kernel of
        :mod:`acrobot.batch.simd.perturbed` (equal to rounding; rows of a controller kind
        without a lane form run here); no recording.

    Returns
    -------
    dict
        ``x_final`` (N, 4); ``k_fail`` (first bad sample or -1), ``last_out``,
        ``max_abs_torque`` [N m], ``max_dev`` (largest wrapped ``max(|θp|, |θa|)`` [rad]),
        ``effort`` [N² m² s], shape (N,); ``x`` (N, n_rec, 4) and ``u`` (N, n_rec) when
        recording; ``controller_state`` (N, s), each row's controller state at the end, when
        a controller is stateful.

    Raises
    ------
    ValueError
        Negative delays, non-positive lags, mis-shaped noise or pulse arrays or indices,
        an unknown ``precision``, recording with ``precision="fast"``.
    """
    if precision not in ("exact", "fast"):
        raise ValueError(f"precision must be 'exact' or 'fast', got {precision!r}")
    if precision == "fast" and int(record_every) > 0:
        raise ValueError("precision='fast' records nothing: use record_every=0")
    x0s = np.ascontiguousarray(x0s, dtype=np.float64)
    rows = x0s.shape[0]
    n = int(n)
    delays, lags, vnoise, tnoise, pulses = _perturbations(rows, n, delays, lags, vnoise,
                                                          tnoise, pulses)  # fmt: skip
    p_idx = _index(p_idx, rows, "p_idx")
    c_idx = _index(c_idx, rows, "c_idx")
    v_idx = _index(v_idx, rows, "v_idx")
    t_idx = _index(t_idx, rows, "t_idx")
    q_idx = _index(q_idx, rows, "q_idx")
    for idx, top, what in ((p_idx, len(p_rows), "p_idx"), (c_idx, len(specs), "c_idx"),
                           (v_idx, vnoise.shape[0], "v_idx"), (t_idx, tnoise.shape[0], "t_idx"),
                           (q_idx, pulses.shape[0], "q_idx")):  # fmt: skip
        if rows and (idx.min() < 0 or idx.max() >= top):
            raise ValueError(f"{what} out of range [0, {top})")
    args = (p_rows, specs, x0s, n, dt, p_idx, c_idx, delays, lags, vnoise, v_idx, tnoise,
            t_idx, pulses, q_idx, runaway, ang_tol, rate_tol, torque_limit)  # fmt: skip
    if precision == "fast":
        return _run_fast(*args, workers)
    return _run_exact(*args, int(record_every), workers)


def _perturbations(rows: int, n: int, delays, lags, vnoise, tnoise, pulses):
    """:func:`run_perturbed`'s perturbation arguments checked and made contiguous:
    ``(delays, lags, vnoise, tnoise, pulses)``, per-row delays and lags of length ``rows``,
    an empty noise or pulse array for ``None``."""
    delays = np.broadcast_to(np.asarray(delays, dtype=np.int64), (rows,)).copy()
    lags = np.broadcast_to(np.asarray(lags, dtype=np.float64), (rows,)).copy()
    if np.any(delays < 0):
        raise ValueError("delays must be >= 0 steps")
    if not np.all(lags > 0) or not np.all(np.isfinite(lags)):
        raise ValueError("lags must be positive and finite")
    if vnoise is None:
        vnoise = np.zeros((1, 1, 2))
    vnoise = np.ascontiguousarray(vnoise, dtype=np.float64)
    if vnoise.ndim != 3 or vnoise.shape[2] != 2 or vnoise.shape[1] not in (1, n + 1):
        raise ValueError(f"vnoise must have shape (V, {n + 1}, 2), got {vnoise.shape}")
    if tnoise is None:
        tnoise = np.zeros((1, 1))
    tnoise = np.ascontiguousarray(tnoise, dtype=np.float64)
    if tnoise.ndim != 2 or tnoise.shape[1] not in (1, n + 1):
        raise ValueError(f"tnoise must have shape (T, {n + 1}), got {tnoise.shape}")
    if pulses is None:
        pulses = np.zeros((1, 0, 4))
    pulses = np.ascontiguousarray(pulses, dtype=np.float64)
    if pulses.ndim != 3 or pulses.shape[2] != 4:
        raise ValueError(f"pulses must have shape (Q, m, 4), got {pulses.shape}")
    if pulses.size and not np.all(pulses[:, :, 1] > 0):
        raise ValueError("pulse widths sigma must be positive")
    return delays, lags, vnoise, tnoise, pulses


def _run_exact(p_rows, specs, x0s, n, dt, p_idx, c_idx, delays, lags, vnoise, v_idx, tnoise,
               t_idx, pulses, q_idx, runaway, ang_tol, rate_tol, torque_limit, rec,
               workers) -> dict[str, np.ndarray]:  # fmt: skip
    """:func:`run_perturbed` with ``precision="exact"`` (validated arguments): this module's
    scalar kernel, recording every ``rec``-th sample (0: none)."""
    rows = x0s.shape[0]
    args = kernel_rows(p_rows, p_idx, specs, c_idx, x0s, torque_limit)
    n_rec = n // rec + 1 if rec > 0 else 0
    xrec = np.empty((rows, n_rec, 4))
    urec = np.empty((rows, n_rec))
    xf = np.empty((rows, 4))
    out = np.empty((rows, len(PERTURBED_OUTPUTS)))
    with worker_threads(rows, workers):
        _perturbed_kernel(*args, *step_args(n, dt, runaway, ang_tol, rate_tol), delays, lags,
                          vnoise, v_idx, tnoise, t_idx, pulses, q_idx, rec, xrec, urec, xf,
                          out)  # fmt: skip
    raise_failures(specs, args.data)  # a user function's non-finite torque or exception
    res: dict[str, np.ndarray] = {"x_final": xf, **unpack_table(out, PERTURBED_OUTPUTS)}
    if args.states.shape[1] > 0:
        res["controller_state"] = args.states
    if rec > 0:
        res["x"] = xrec
        res["u"] = urec
    return res


def _run_fast(p_rows, specs, x0s, n, dt, p_idx, c_idx, delays, lags, vnoise, v_idx, tnoise,
              t_idx, pulses, q_idx, runaway, ang_tol, rate_tol, torque_limit,
              workers) -> dict[str, np.ndarray]:  # fmt: skip
    """:func:`run_perturbed` with ``precision="fast"`` (validated arguments): the rows of a
    kind with a lane form on the SIMD kernel, the others on the exact one."""
    fast = fast_rows(specs, c_idx)
    res = {"x_final": np.empty((x0s.shape[0], 4))}
    for name in PERTURBED_OUTPUTS:
        res[name] = np.empty(x0s.shape[0], dtype=np.int64 if name[0] in "kl" else np.float64)
    for mask, prec in ((fast, "fast"), (~fast, "exact")):
        i = np.flatnonzero(mask)
        if not i.size:
            continue
        if prec == "fast":
            sub = run_fast(p_rows, specs, x0s[i], n, dt, p_idx[i], c_idx[i], delays[i],
                           lags[i], vnoise, v_idx[i], tnoise, t_idx[i], pulses, q_idx[i],
                           runaway, ang_tol, rate_tol, torque_limit, workers)  # fmt: skip
        else:
            sub = run_perturbed(p_rows, specs, x0s[i], n, dt, p_idx=p_idx[i], c_idx=c_idx[i],
                                delays=delays[i], lags=lags[i], vnoise=vnoise, v_idx=v_idx[i],
                                tnoise=tnoise, t_idx=t_idx[i], pulses=pulses, q_idx=q_idx[i],
                                runaway=runaway, ang_tol=ang_tol, rate_tol=rate_tol,
                                torque_limit=torque_limit, workers=workers)  # fmt: skip
        if "controller_state" in sub:  # stateful rows: on the exact kernel (the others: s0 = 0)
            width = sub["controller_state"].shape[1]
            res.setdefault("controller_state", np.zeros((x0s.shape[0], width)))
        for name in res:
            if name in sub:
                res[name][i] = sub[name]
    return res
