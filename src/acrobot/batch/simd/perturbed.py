r"""The SIMD form of the perturbed-loop and metrics kernels (``precision="fast"``).

:mod:`acrobot.batch.perturbed` (the robustness benchmark: measurement delay, velocity and
torque noise, actuator lag, Gaussian pulses on the joints or the tip) and
:mod:`acrobot.batch.metrics` (the comparison's effort, energy and smoothness) each run one
row at a time with libm's trigonometry. This module runs both loops on the lane machinery
of :mod:`acrobot.batch.simd` (:data:`~acrobot.batch.simd.block.LANES` rows per block in
structure-of-arrays form, polynomial ``sincos``, the lane forms of eq. (1)–(3) and of every
built-in controller kind, lanes refilled as rows finish), with every accumulator of both:
one kernel, since a comparison run is a perturbed run with no perturbation.

Per step ``k`` of a lane, in the order of :mod:`acrobot.batch.perturbed`:

1. the true state's trigonometry and the convergence box (``last_out``);
2. measurement: the state of sample ``max(k − d, 0)`` from the lane's ring buffer (the
   delay ``d`` of its row), plus the row's velocity noise at ``k``; its trigonometry (the
   true state's when the block has no delay);
3. command ``clip(ctrl(x_meas), L)`` (:func:`acrobot.batch.simd.block._lanes_control`), the lag
   ``τ ← τ + κ (τcmd − τ)`` (``κ = 1``: ``τ = τcmd``), the torque noise, ``u = clip(τ + ε,
   L)``; the peak ``|u|`` and Welford's update of ``std(Δu)``;
4. the pulses at ``t_k`` (:func:`acrobot.batch.pulses.pulses_at` in a scalar loop over
   the lanes, libm's ``exp`` included, only in blocks that have pulses);
5. the RK4 step with the passive-joint torque, the elbow torque ``u + τa,pulse`` and the tip
   force held (:func:`acrobot.batch.simd.lanes._accel_tq`), the divergence test, then on a good
   step ``Σ u² dt``, ``Σ |u Δθa|``, the θa range and the largest wrapped angle.

The gathers (ring buffer, noise) are scalar loops; the stages, the controller and the
accumulators are the vectorised lane loops. Results equal the exact kernels' to rounding
(``tests/test_simd_perturbed.py``: ≤ 1e-12 relative after a second, the same robustness
outcomes); a row whose outcome is chaotic may differ, as for ``simulate_many``.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit, prange

from ...integrate import rk4_point, rk4_update
from ...kernels import ControllerRow, pack_specs, worker_threads
from .._fastmath import FASTMATH, sincos, vjit, wrap
from ..pulses import pulses_at
from .block import (
    _ALIVE,
    _AMAX,
    _AMIN,
    _C1,
    _CA,
    _DTHA,
    _DTHP,
    _K,
    _KFAIL,
    _LAST,
    _NSLOT,
    _ROW,
    _S1,
    _SA,
    _THA,
    _THP,
    _U,
    _UMAX,
    CHUNK_ROWS,
    LANES,
    _hold_restore,
    _hold_save,
    _lanes_control,
    _lanes_trig_box,
    _load,
    controller_lanes,
)
from .kinds import lane_rows
from .lanes import _accel_tq

__all__ = ["FAST_OUTPUTS", "fast_rows", "run_fast"]

#: Per-row outputs of :func:`run_fast` besides ``x_final``, in the columns of its result.
FAST_OUTPUTS = ("k_fail", "last_out", "max_abs_torque", "tha_min", "tha_max", "effort",
                "energy", "smoothness", "max_dev")  # fmt: skip

# slots after those of acrobot.batch.simd, each LANES doubles
(_TAU, _TP, _TA, _FX, _FY, _EFF, _ENE, _DN, _DMEAN, _DM2, _UPREV, _DEV, _LAG, _EPS, _DELAY,
 _VP, _VA) = ((_NSLOT + i) * LANES for i in range(17))  # fmt: skip
_NSLOT_P = _NSLOT + 17


@vjit
def _stage_tq(pp, thp, tha, dthp, dtha, tp, tau, fx, fy):
    """One RK4 stage's accelerations with the passive-joint torque ``tp``."""
    s1, c1 = sincos(thp)
    sa, ca = sincos(tha)
    return _accel_tq(pp, s1, c1, sa, ca, dthp, dtha, tp, tau, fx, fy)


@vjit
def _lanes_actuator(s, m, lim):
    """The lag, the torque noise and the motor's clip of every lane (``m[_U]``: the clipped
    command), the peak ``|u|`` and Welford's update of ``std(Δu)`` from the second sample."""
    for j in range(LANES):
        cmd = m[_U + j]
        lag = s[_LAG + j]
        tau = cmd if lag == 1.0 else s[_TAU + j] + lag * (cmd - s[_TAU + j])
        s[_TAU + j] = tau
        u = tau + s[_EPS + j]
        u = lim if u > lim else (-lim if u < -lim else u)  # kernels._clip: NaN stays NaN
        s[_U + j] = u
        alive = s[_ALIVE + j] > 0.0
        au = abs(u)
        s[_UMAX + j] = au if (alive & (au > s[_UMAX + j])) else s[_UMAX + j]
        d = u - s[_UPREV + j]
        dn = s[_DN + j] + 1.0
        delta = d - s[_DMEAN + j]
        mean = s[_DMEAN + j] + delta / dn
        m2 = s[_DM2 + j] + delta * (d - mean)
        upd = alive & (s[_K + j] > 0.5)
        s[_DN + j] = dn if upd else s[_DN + j]
        s[_DMEAN + j] = mean if upd else s[_DMEAN + j]
        s[_DM2 + j] = m2 if upd else s[_DM2 + j]
        s[_UPREV + j] = u if alive else s[_UPREV + j]


@vjit
def _lanes_rk4_tq(s, pp, h, runaway):
    """One RK4 step with the inputs held (``_TP``, ``_U + _TA``, ``_FX``, ``_FY``) for every
    alive lane (:func:`acrobot.integrate.rk4_hold_step`, :func:`acrobot.integrate.state_ok`),
    then the accumulators of a good step."""
    hh = 0.5 * h
    for j in range(LANES):
        kf = s[_K + j]
        thp = s[_THP + j]
        tha = s[_THA + j]
        dthp = s[_DTHP + j]
        dtha = s[_DTHA + j]
        u = s[_U + j]
        tp = s[_TP + j]
        ua = u + s[_TA + j]
        fx = s[_FX + j]
        fy = s[_FY + j]
        a1p, a1a = _accel_tq(pp, s[_S1 + j], s[_C1 + j], s[_SA + j], s[_CA + j],
                             dthp, dtha, tp, ua, fx, fy)  # (1)-(3), stage 1  # fmt: skip
        y0, y1, y2, y3 = rk4_point(thp, tha, dthp, dtha, hh, dthp, dtha, a1p, a1a)
        a2p, a2a = _stage_tq(pp, y0, y1, y2, y3, tp, ua, fx, fy)  # (1)-(3), stage 2
        z0, z1, z2, z3 = rk4_point(thp, tha, dthp, dtha, hh, y2, y3, a2p, a2a)
        a3p, a3a = _stage_tq(pp, z0, z1, z2, z3, tp, ua, fx, fy)  # (1)-(3), stage 3
        w0, w1, w2, w3 = rk4_point(thp, tha, dthp, dtha, h, z2, z3, a3p, a3a)
        a4p, a4a = _stage_tq(pp, w0, w1, w2, w3, tp, ua, fx, fy)  # (1)-(3), stage 4
        nthp = rk4_update(thp, h, dthp, y2, z2, w2)
        ntha = rk4_update(tha, h, dtha, y3, z3, w3)
        ndthp = rk4_update(dthp, h, a1p, a2p, a3p, a4p)
        ndtha = rk4_update(dtha, h, a1a, a2a, a3a, a4a)
        ok = (
            (abs(nthp) < math.inf)
            & (abs(ntha) < math.inf)
            & (abs(ndthp) <= runaway)
            & (abs(ndtha) <= runaway)
        )  # integrate.state_ok
        alive = s[_ALIVE + j] > 0.0
        s[_THP + j] = nthp if alive else thp  # a dead row keeps its first bad state
        s[_THA + j] = ntha if alive else tha
        s[_DTHP + j] = ndthp if alive else dthp
        s[_DTHA + j] = ndtha if alive else dtha
        good = alive & ok
        s[_AMIN + j] = ntha if (good & (ntha < s[_AMIN + j])) else s[_AMIN + j]
        s[_AMAX + j] = ntha if (good & (ntha > s[_AMAX + j])) else s[_AMAX + j]
        s[_EFF + j] = s[_EFF + j] + u * u * h if good else s[_EFF + j]  # ∫ τa² dt
        s[_ENE + j] = s[_ENE + j] + abs(u * (ntha - tha)) if good else s[_ENE + j]
        dev = max(abs(wrap(nthp)), abs(wrap(ntha)))
        s[_DEV + j] = dev if (good & (dev > s[_DEV + j])) else s[_DEV + j]
        s[_KFAIL + j] = kf + 1.0 if (alive & (not ok)) else s[_KFAIL + j]
        s[_K + j] = kf + 1.0 if alive else kf
        s[_ALIVE + j] = 1.0 if good else 0.0


@vjit
def _load_row(s, hist, j, x0s, r, delays, lags):
    """Put row ``r`` into lane ``j`` at sample 0 (:func:`acrobot.batch.simd.block._load`), with
    its delay, its lag, empty accumulators and a ring buffer full of the initial state."""
    _load(s, j, x0s, r)
    for i in range(_NSLOT, _NSLOT_P):
        s[i * LANES + j] = 0.0
    s[_LAG + j] = lags[r]
    s[_DELAY + j] = float(delays[r])
    s[_DEV + j] = max(abs(wrap(x0s[r, 0])), abs(wrap(x0s[r, 1])))
    for i in range(hist.shape[1]):
        for c in range(4):
            hist[j, i, c] = x0s[r, c]


@njit(cache=True, fastmath=set(FASTMATH), error_model="numpy", boundscheck=False)
def perturbed_block(
    p, kind, cdata, lim, period, x0s, start, end, n, dt, runaway, ang_tol, rate_tol, delays,
    lags, vnoise, v_idx, tnoise, t_idx, pulses, q_idx, dmax, res,
):  # fmt: skip
    """Rows ``start:end`` of ``x0s`` (N, 4) (module docstring) through :data:`LANES` lanes,
    refilled as rows finish; the command is computed every ``period`` steps and held in
    between (the actuator, the noise and the pulses run at every step). Per row ``r``: delay
    ``delays[r]`` [steps] (at most ``dmax``), lag ``lags[r]``, velocity noise
    ``vnoise[v_idx[r]]`` (n + 1, 2), torque noise ``tnoise[t_idx[r]]`` (n + 1,), pulses
    ``pulses[q_idx[r]]`` (m, 4); a noise array of one sample means none. ``res`` (N, 13)
    receives ``x_final (4)`` and :data:`FAST_OUTPUTS`."""
    s = np.zeros(_NSLOT_P * LANES)
    m = np.zeros(_NSLOT_P * LANES)  # the measured state, for the controller
    hist = np.zeros((LANES, dmax + 1, 4))
    use_v = vnoise.shape[1] > 1
    use_t = tnoise.shape[1] > 1
    use_q = pulses.shape[1] > 0
    pp = (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12])
    cp, g4, literal, th_des, r_des, k4, sm, thr, q = controller_lanes(kind, cdata)
    nf = float(n)
    pf = float(period)
    nxt = start
    for j in range(LANES):
        if nxt < end:
            _load_row(s, hist, j, x0s, nxt, delays, lags)
            nxt += 1
        else:
            s[_ROW + j] = -1.0  # idle lane (not alive)
    active = min(end - start, LANES)
    while active > 0:
        _lanes_trig_box(s, ang_tol, rate_tol)
        for j in range(LANES):  # measurement: delayed, noisy rates (gathers)
            r = int(s[_ROW + j])
            if r < 0:
                continue
            k = int(s[_K + j])
            d = int(s[_DELAY + j])
            slot = k % (d + 1)
            hist[j, slot, 0] = s[_THP + j]
            hist[j, slot, 1] = s[_THA + j]
            hist[j, slot, 2] = s[_DTHP + j]
            hist[j, slot, 3] = s[_DTHA + j]
            old = (k - d) % (d + 1) if k >= d else slot  # before d steps: the initial state
            m[_THP + j] = hist[j, old, 0] if k >= d else x0s[r, 0]
            m[_THA + j] = hist[j, old, 1] if k >= d else x0s[r, 1]
            m[_DTHP + j] = hist[j, old, 2] if k >= d else x0s[r, 2]
            m[_DTHA + j] = hist[j, old, 3] if k >= d else x0s[r, 3]
            if use_v:
                m[_DTHP + j] += vnoise[v_idx[r], k, 0]
                m[_DTHA + j] += vnoise[v_idx[r], k, 1]
            s[_EPS + j] = tnoise[t_idx[r], k] if use_t else 0.0
        if dmax == 0:  # angles measured exactly, without delay: the true state's trigonometry
            for j in range(LANES):
                m[_S1 + j] = s[_S1 + j]
                m[_C1 + j] = s[_C1 + j]
                m[_SA + j] = s[_SA + j]
                m[_CA + j] = s[_CA + j]
        else:
            for j in range(LANES):
                s1, c1 = sincos(m[_THP + j])
                sa, ca = sincos(m[_THA + j])
                m[_S1 + j] = s1
                m[_C1 + j] = c1
                m[_SA + j] = sa
                m[_CA + j] = ca
        if period > 1:
            _hold_save(m)
        _lanes_control(m, kind, cp, g4, literal, th_des, r_des, k4, sm, thr, q, lim)
        if period > 1:
            _hold_restore(m, s, pf)
        _lanes_actuator(s, m, lim)
        for j in range(LANES):  # a lane at its last sample is done after its box and torque
            if s[_K + j] >= nf:
                s[_ALIVE + j] = 0.0
        if use_q:
            for j in range(LANES):
                r = int(s[_ROW + j])
                if r >= 0 and s[_ALIVE + j] > 0.0:
                    tp, ta, fx, fy = pulses_at(pulses[q_idx[r]], s[_K + j] * dt)
                    s[_TP + j] = tp
                    s[_TA + j] = ta
                    s[_FX + j] = fx
                    s[_FY + j] = fy
        _lanes_rk4_tq(s, pp, dt, runaway)
        for j in range(LANES):
            r = int(s[_ROW + j])
            if r >= 0 and s[_ALIVE + j] == 0.0:
                res[r, 0] = s[_THP + j]
                res[r, 1] = s[_THA + j]
                res[r, 2] = s[_DTHP + j]
                res[r, 3] = s[_DTHA + j]
                res[r, 4] = s[_KFAIL + j]
                res[r, 5] = s[_LAST + j]
                res[r, 6] = s[_UMAX + j]
                res[r, 7] = s[_AMIN + j]
                res[r, 8] = s[_AMAX + j]
                res[r, 9] = s[_EFF + j]
                res[r, 10] = s[_ENE + j]
                dn = s[_DN + j]
                res[r, 11] = math.sqrt(s[_DM2 + j] / dn) if dn > 0.0 else math.nan
                res[r, 12] = s[_DEV + j]
                if nxt < end:
                    _load_row(s, hist, j, x0s, nxt, delays, lags)
                    nxt += 1
                else:
                    s[_ROW + j] = -1.0
                    active -= 1


@njit(parallel=True, cache=True, error_model="numpy", boundscheck=False)
def _fast_kernel(
    p_rows, b_p, kinds, data, lims, periods, b_c, starts, ends, x0s, n, dt, runaway, ang_tol,
    rate_tol, delays, lags, vnoise, v_idx, tnoise, t_idx, pulses, q_idx, dmaxs, res,
):  # fmt: skip
    """All chunks in parallel: chunk ``b`` (rows ``starts[b]:ends[b]``) has plant
    ``p_rows[b_p[b]]``, controller ``[b_c[b]]`` and longest delay ``dmaxs[b]``."""
    for b in prange(starts.shape[0]):
        c = b_c[b]
        perturbed_block(
            p_rows[b_p[b]], kinds[c], data[c], lims[c], periods[c], x0s, starts[b], ends[b], n, dt,
            runaway, ang_tol, rate_tol, delays, lags, vnoise, v_idx, tnoise, t_idx, pulses,
            q_idx, dmaxs[b], res,
        )  # fmt: skip


# --------------------------------------------------------------------- Python side
def fast_rows(specs: list, c_idx: np.ndarray) -> np.ndarray:
    """Which rows (bool, shape (N,)) have a stateless controller kind with a lane form
    (:func:`acrobot.batch.simd.kinds.lane_rows`); the others run on the exact kernel."""
    return lane_rows(specs, c_idx)


def run_fast(
    p_rows: np.ndarray,
    specs: list[ControllerRow],
    x0s: np.ndarray,
    n: int,
    dt: float,
    p_idx: np.ndarray,
    c_idx: np.ndarray,
    delays: np.ndarray,
    lags: np.ndarray,
    vnoise: np.ndarray,
    v_idx: np.ndarray,
    tnoise: np.ndarray,
    t_idx: np.ndarray,
    pulses: np.ndarray,
    q_idx: np.ndarray,
    runaway: float,
    ang_tol: float,
    rate_tol: float,
    torque_limit: float,
    workers: int | None,
) -> dict[str, np.ndarray]:
    """Rows ``x0s`` (N, 4) on the SIMD kernel, every controller kind in
    :data:`~acrobot.batch.simd.SIMD_KINDS` (:func:`fast_rows`). Arguments as validated by
    :func:`acrobot.batch.perturbed.run_perturbed` (per-row indices of shape (N,), ``delays``
    int64, ``lags`` float64, ``vnoise`` (V, n + 1 or 1, 2), ``tnoise`` (T, n + 1 or 1),
    ``pulses`` (Q, m, 4)).

    Returns
    -------
    dict
        ``x_final`` (N, 4) and every name of :data:`FAST_OUTPUTS` (N,) (``k_fail`` and
        ``last_out`` int64).
    """
    rows = x0s.shape[0]
    packed = pack_specs(specs, torque_limit)
    key = np.stack([p_idx, c_idx], axis=1)
    order = np.lexsort(key.T[::-1])
    key = key[order]
    g0 = np.flatnonzero(np.r_[True, np.any(key[1:] != key[:-1], axis=1)])
    g1 = np.r_[g0[1:], rows]
    top = numba.config.NUMBA_NUM_THREADS if workers is None else int(workers)
    size = int(min(CHUNK_ROWS, max(LANES, -(-rows // (8 * top)))))
    bounds = [(a, min(a + size, e)) for g, e in zip(g0, g1, strict=True) for a in range(g, e, size)]
    starts = np.array([b[0] for b in bounds], dtype=np.int64)
    ends = np.array([b[1] for b in bounds], dtype=np.int64)
    d_sorted = np.ascontiguousarray(delays[order], dtype=np.int64)
    dmaxs = np.array([int(d_sorted[a:b].max()) for a, b in bounds], dtype=np.int64)
    res = np.empty((rows, 4 + len(FAST_OUTPUTS)))
    with worker_threads(len(bounds), workers), numba.parallel_chunksize(1):
        _fast_kernel(
            np.ascontiguousarray(p_rows, dtype=np.float64), np.ascontiguousarray(key[starts, 0]),
            packed.kinds, packed.data, packed.lims, packed.periods,
            np.ascontiguousarray(key[starts, 1]), starts, ends,
            np.ascontiguousarray(x0s[order], dtype=np.float64), int(n), float(dt),
            float(runaway), float(ang_tol), float(rate_tol), d_sorted,
            np.ascontiguousarray(lags[order], dtype=np.float64), vnoise,
            np.ascontiguousarray(v_idx[order]), tnoise, np.ascontiguousarray(t_idx[order]),
            pulses, np.ascontiguousarray(q_idx[order]), dmaxs, res,
        )  # fmt: skip
    back = np.empty_like(res)
    back[order] = res
    out: dict[str, np.ndarray] = {"x_final": back[:, :4].copy()}
    for j, name in enumerate(FAST_OUTPUTS):
        col = back[:, 4 + j]
        out[name] = col.astype(np.int64) if name in ("k_fail", "last_out") else col.copy()
    return out
