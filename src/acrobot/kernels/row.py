"""One row of the exact kernel, step by step (the scheme of :mod:`acrobot.kernels`), the
helpers every row kernel of the package shares (the convergence box, the clip, the
recording), and the parallel kernel over rows."""

from __future__ import annotations

import math

from numba import literal_unroll, njit, prange

from .._jit import jit
from ..integrate import rk4_hold_step, state_ok
from .kinds import _control


# ------------------------------------------------------------------------- one row
@jit
def _inside(thp, tha, dthp, dtha, ang_tol, rate_tol):
    """``ConvergenceCriterion.inside`` for one state (rates first: they usually fail)."""
    if not (abs(dthp) < rate_tol and abs(dtha) < rate_tol):
        return False
    wp = math.pi - (math.pi - thp) % (2.0 * math.pi)  # wrap to (-π, π], as np.mod does
    wa = math.pi - (math.pi - tha) % (2.0 * math.pi)
    return abs(wp) < ang_tol and abs(wa) < ang_tol


@jit
def _clip(u, lim):
    """Clip to ``[-lim, lim]``; NaN stays NaN (as ``min(max(u, -lim), lim)`` in Python)."""
    if u > lim:
        return lim
    if u < -lim:
        return -lim
    return u


@jit
def _record(xrec, urec, j, thp, tha, dthp, dtha, u):
    """Write the state and the torque of a sample into row ``j`` of ``xrec`` (n_rec, 4) and
    ``urec`` (n_rec,); returns ``j + 1``."""
    _put_state(xrec[j], thp, tha, dthp, dtha)
    urec[j] = u
    return j + 1


@jit
def _nan_from(xrec, urec, j):
    """NaN in the recording rows ``j`` onwards (the samples after a divergence)."""
    for jj in range(j, xrec.shape[0]):
        xrec[jj, 0] = math.nan
        xrec[jj, 1] = math.nan
        xrec[jj, 2] = math.nan
        xrec[jj, 3] = math.nan
        urec[jj] = math.nan


@jit(inline="always")  # inside the step loop, as the code it stands for (_jit.jit)
def _sample(kind, data, state, lim, k, t, thp, tha, dthp, dtha, ang_tol, rate_tol, last_out,
            umax, u, k_next, period):  # fmt: skip
    """What a row kernel does at sample ``k`` (time ``t`` [s]) of the state: the last sample
    outside the convergence box and, at a control update (``k == k_next``; the next one is
    then ``period`` steps later), the controller's torque clipped to ``lim`` [N m] (its
    ``state`` updated) and the peak ``|τa|``; between updates the torque ``u`` is held.
    Returns ``(u, last_out, umax, k_next)``."""
    if not _inside(thp, tha, dthp, dtha, ang_tol, rate_tol):
        last_out = k
    if period == 1 or k == k_next:  # period 1: a loop-invariant test LLVM unswitches
        u = _clip(_control(kind, data, state, t, thp, tha, dthp, dtha), lim)
        if abs(u) > umax:
            umax = abs(u)
        k_next += period
    return u, last_out, umax, k_next


@jit(inline="always")
def _widen(tha, amin, amax):
    """The range ``(amin, amax)`` of the unwrapped elbow angle [rad] with ``tha`` added."""
    if tha < amin:
        amin = tha
    elif tha > amax:
        amax = tha
    return amin, amax


@jit
def _put_state(dst, thp, tha, dthp, dtha):
    """Write a state into the vector ``dst`` (4,)."""
    dst[0] = thp
    dst[1] = tha
    dst[2] = dthp
    dst[3] = dtha


@jit
def _row(p, kind, data, lim, period, state, push, x0, n, dt, runaway, ang_tol, rate_tol,
         rec_every, end, xrec, urec, xf):  # fmt: skip
    """:func:`_row_loop`, specialised for period 1 (the hold test folds away)."""
    if period == 1:
        return _row_loop(p, kind, data, lim, 1, state, push, x0, n, dt, runaway, ang_tol,
                         rate_tol, rec_every, end, xrec, urec, xf)  # fmt: skip
    return _row_loop(p, kind, data, lim, period, state, push, x0, n, dt, runaway, ang_tol,
                     rate_tol, rec_every, end, xrec, urec, xf)  # fmt: skip


@jit(inline="always")
def _row_loop(p, kind, data, lim, period, state, push, x0, n, dt, runaway, ang_tol, rate_tol,
              rec_every, end, xrec, urec, xf):  # fmt: skip
    """Integrate one row for ``n`` steps; see the module docstring.

    Writes the last state into ``xf`` (4,) and, when ``rec_every > 0``, every
    ``rec_every``-th sample into ``xrec`` (n_rec, 4) and its torque into ``urec`` (n_rec,)
    (NaN after a divergence). The controller runs every ``period`` steps with the row's
    ``state`` (updated in place). ``end`` False: the last sample ``n`` is not this call's
    (the next time block of the run starts there), so it is neither checked nor a control
    update. Returns ``(k_fail, last_out, umax, tha_min, tha_max)``: ``k_fail`` the sample
    index of the first bad state (-1 if none), ``last_out`` the last sample index outside the
    convergence box (-1 if none).
    """
    thp = x0[0]
    tha = x0[1]
    dthp = x0[2]
    dtha = x0[3]
    fx_on = push[0]
    fy_on = push[1]
    t_on = push[2]
    t_off = push[3]
    last_out = -1
    k_fail = -1
    umax = 0.0
    amin = tha
    amax = tha
    rec_next = 0 if rec_every > 0 else -1
    j = 0
    u = 0.0
    k_next = 0
    for k in range(n):
        tk = k * dt
        u, last_out, umax, k_next = _sample(kind, data, state, lim, k, tk, thp, tha, dthp,
                                            dtha, ang_tol, rate_tol, last_out, umax, u,
                                            k_next, period)  # fmt: skip
        if k == rec_next:
            j = _record(xrec, urec, j, thp, tha, dthp, dtha, u)
            rec_next += rec_every
        # the push, like the torque, is held over the step: on when t_on <= t_k < t_off
        fx, fy = (fx_on, fy_on) if t_on <= tk and tk < t_off else (0.0, 0.0)
        thp, tha, dthp, dtha = rk4_hold_step(p, thp, tha, dthp, dtha, 0.0, u, fx, fy, dt)
        if not state_ok(thp, tha, dthp, dtha, runaway):
            k_fail = k + 1
            break
        amin, amax = _widen(tha, amin, amax)
    if k_fail < 0 and end:
        u, last_out, umax, k_next = _sample(kind, data, state, lim, n, n * dt, thp, tha, dthp,
                                            dtha, ang_tol, rate_tol, last_out, umax, u,
                                            k_next, period)  # fmt: skip
        if n == rec_next:
            j = _record(xrec, urec, j, thp, tha, dthp, dtha, u)
    _nan_from(xrec, urec, j)
    _put_state(xf, thp, tha, dthp, dtha)
    return k_fail, last_out, umax, amin, amax


@jit
def _store(dst, values):
    """Write the tuple ``values`` (a row function's result, integers and floats) into the
    float vector ``dst`` (a kernel's row of its per-row table): the one output packing of the
    row kernels (:func:`acrobot.kernels.unpack_table` reads it back by name)."""
    j = 0
    for v in literal_unroll(values):
        dst[j] = v
        j += 1


#: Columns of :func:`_batch_kernel`'s per-row table (what :func:`_row` returns).
ROW_OUTPUTS = ("k_fail", "last_out", "max_abs_torque", "tha_min", "tha_max")


@njit(parallel=True, cache=True, fastmath=False, error_model="numpy")
def _batch_kernel(p_rows, p_idx, kinds, data, lims, periods, c_idx, x0s, states, pushes, q_idx,
                  n, dt, runaway, ang_tol, rate_tol, rec_every, end, xrec, urec, xf,
                  table):  # fmt: skip
    """Run every row of ``x0s`` (N, 4) in parallel (``prange``); row ``i`` uses the plant
    ``p_rows[p_idx[i]]``, the controller ``(kinds, data, lims, periods)[c_idx[i]]`` with the
    state ``states[i]`` (updated in place) and the push ``pushes[q_idx[i]]`` = ``(Fx, Fy,
    t_start, t_end)``. Outputs are written in place: ``table`` (N, 5) receives
    :data:`ROW_OUTPUTS` (integers as floats)."""
    for i in prange(x0s.shape[0]):
        c = c_idx[i]
        r = _row(p_rows[p_idx[i]], kinds[c], data[c], lims[c], periods[c], states[i],
                 pushes[q_idx[i]], x0s[i], n, dt, runaway, ang_tol, rate_tol, rec_every, end,
                 xrec[i], urec[i], xf[i])  # fmt: skip
        _store(table[i], r)
