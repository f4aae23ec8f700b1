r"""The SIMD batch kernel: ``simulate_many(..., precision="fast")``.

The same scheme as :mod:`acrobot.kernels` (RK4 with the torque and the push held over
each step, eq. (1)–(3) for the stages, clipping to the tighter limit, the convergence box,
divergence, peak torque and the elbow-angle range), computed for a *block* of :data:`LANES`
rows at once in structure-of-arrays form so that LLVM compiles each step into packed AVX
instructions, one row per vector lane.

Why a second form of the model exists
--------------------------------------
The scalar cores (:func:`acrobot.dynamics._accel`, :func:`acrobot.controllers.com_sip._comsip`,
...) call libm's ``sin``/``cos``/``atan2``, which nothing can vectorise here (pip's llvmlite
has no SVML), and they recompute the trigonometry of the state in every sub-function. The
lane functions below are the *same formulas*, line for line with the same equation numbers,
taking the trigonometry as arguments: ``sin``/``cos`` of θp and θa once per RK4 stage by the
polynomial :func:`acrobot.batch._fastmath.sincos`, ``θp + θa`` by the angle-addition identity,
and ComSip's ``sin θs, cos θs`` as ``-xc/rs, yc/rs`` (``θs = -atan2(xc, yc)``). Results
differ from the exact kernel by rounding only (fused multiply-adds, ≤ 2 ulp trigonometry):
``tests/test_simd.py`` holds both to 1e-12 relative per step and to the same outcomes. The
default engine stays the bit-exact scalar kernel; this one is opt-in.

Loop shape (what makes LLVM vectorise, checked in the assembly by ``bench/bench_simd.py``
and ``tests/test_simd.py``): the state of a block lives in one scratch vector ``s`` with a
slot of :data:`LANES` doubles per quantity (one base pointer and compile-time offsets, so no
aliasing checks are needed); every step is a few innermost loops of fixed trip count
``LANES`` over the lanes whose bodies are fully inlined straight-line float code (selects,
no calls, no integer logic); each row's fate (alive, diverged at step k) is a float mask.

Controller kinds: every kind of :data:`acrobot.kernels.CONTROL_KINDS` has a lane form here
(:data:`SIMD_KINDS`: 0 passive, 1 ComSip, 2 LQR, 3 Spong swing-up, 4 non-collocated PFL,
5 ComSip then LQR, 6 Xin-Kaneda energy swing-up then LQR). A kind added later runs on the
exact kernel until it gets one; :func:`run_rows` splits the rows between the two kernels.
A switching controller computes both its laws in every lane and selects (no branches).

Rows are grouped by (plant, controller, push) and cut into chunks (one task of the parallel
loop each); a chunk runs through :data:`LANES` lanes, and a lane whose row has finished
(diverged, stopped early, or at ``t_final``) takes the chunk's next row, so that no lane
idles behind the slowest row of a block.

The package
-----------
:mod:`~acrobot.batch.simd.lanes` the lane forms of the model and the controllers;
:mod:`~acrobot.batch.simd.block` the block of lanes, its loops and the chunk kernels;
:mod:`~acrobot.batch.simd.stop` the early stop (:class:`StopCertificate`);
:mod:`~acrobot.batch.simd.asm` the vectorisation check; here, the Python side
(:func:`run_rows`).
"""

from __future__ import annotations

import numba
import numpy as np

from ... import kernels
from .asm import asm_census, block_asm
from .block import BLOCK_OUTPUTS, CHUNK_ROWS, LANES, STOP_LEN, _simd_kernel, block_kernel
from .kinds import SIMD_KINDS, lane_rows
from .stop import StopCertificate

__all__ = [
    "LANES",
    "CHUNK_ROWS",
    "STOP_LEN",
    "SIMD_KINDS",
    "StopCertificate",
    "asm_census",
    "block_asm",
    "block_kernel",
    "lane_rows",
    "run_rows",
]


def run_rows(
    p_rows: np.ndarray,
    p_idx: np.ndarray,
    specs: list[kernels.ControllerRow],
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
    certificate: StopCertificate | None = None,
    states: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """:func:`acrobot.kernels.run_rows` on the SIMD kernel: same arguments, same
    outputs (to rounding; module docstring). Rows whose controller kind is not in
    :data:`SIMD_KINDS` run on the exact kernel.

    With ``certificate``, rows that enter its region with its catch controller in charge
    stop there (:class:`StopCertificate`); ``out["k_stop"]`` (created if missing) receives
    the sample index where each row stopped, -1 for rows simulated to the end. The kinds
    with a lane form are stateless: a stateful controller's rows run on the exact kernel,
    with their ``states`` (``out["controller_state"]``, as there)."""
    rows = x0s.shape[0]
    if out is None:
        out = kernels.empty_outputs(rows, n // rec_every + 1 if rec_every > 0 else 0)
    if states is None:
        states = kernels.initial_states(specs, c_idx)
    out["controller_state"] = states
    if "k_stop" not in out:
        out["k_stop"] = np.empty(rows, dtype=np.int64)
    out["k_stop"][:] = -1
    p_idx = np.asarray(p_idx, dtype=np.int64)
    c_idx = np.asarray(c_idx, dtype=np.int64)
    q_idx = np.asarray(q_idx, dtype=np.int64)
    fast = lane_rows(specs, c_idx)
    slow = np.flatnonzero(~fast)
    if slow.size:
        sub = kernels.run_rows(
            p_rows, p_idx[slow], specs, c_idx[slow], pushes, q_idx[slow], x0s[slow], n, dt,
            runaway, ang_tol, rate_tol, rec_every, torque_limit, states=states[slow],
        )  # fmt: skip
        for key, v in sub.items():
            out[key][slow] = v
    idx = np.flatnonzero(fast)
    if idx.size:
        _run_fast(
            p_rows, p_idx, specs, c_idx, pushes, q_idx, x0s, idx, n, dt, runaway, ang_tol,
            rate_tol, rec_every, torque_limit, out, certificate,
        )  # fmt: skip
    return out


def _run_fast(
    p_rows, p_idx, specs, c_idx, pushes, q_idx, x0s, idx, n, dt, runaway, ang_tol, rate_tol,
    rec_every, torque_limit, out, certificate,
) -> None:  # fmt: skip
    """Sort rows ``idx`` by (plant, controller, push), cut each group into chunks of at most
    :data:`CHUNK_ROWS` rows (one task of the parallel loop each), run, scatter back."""
    key = np.stack([p_idx[idx], c_idx[idx], q_idx[idx]], axis=1)
    order = np.lexsort(key.T[::-1])
    idx = idx[order]
    key = key[order]
    g0 = np.flatnonzero(np.r_[True, np.any(key[1:] != key[:-1], axis=1)])
    g1 = np.r_[g0[1:], idx.size]
    # chunks small enough for both threads to share the work, large enough to refill lanes
    size = int(min(CHUNK_ROWS, max(LANES, -(-idx.size // (8 * numba.get_num_threads())))))
    bounds = [(a, min(a + size, e)) for g, e in zip(g0, g1, strict=True) for a in range(g, e, size)]
    starts = np.array([b[0] for b in bounds], dtype=np.int64)
    ends = np.array([b[1] for b in bounds], dtype=np.int64)
    b_key = key[starts]
    args = kernels.kernel_rows(p_rows, b_key[:, 0], specs, b_key[:, 1], x0s[idx], torque_limit)
    nb = starts.size
    n_rec = n // rec_every + 1 if rec_every > 0 else 0
    rows = idx.size
    xrec = np.full((rows, n_rec, 4), np.nan)
    urec = np.full((rows, n_rec), np.nan)
    res = np.empty((rows, 10))
    stops = np.zeros((nb, STOP_LEN))
    if certificate is not None:
        cache: dict[tuple[int, int, int], np.ndarray] = {}
        for b, (ip, ic, iq) in enumerate(b_key):
            k = (int(ip), int(ic), int(iq))
            if k not in cache:
                cache[k] = certificate.stop_vector(
                    p_rows[ip], specs[ic], args.lims[ic], pushes[iq], ang_tol, rate_tol
                )
            stops[b] = cache[k]
    with numba.parallel_chunksize(1):  # dynamic scheduling, one chunk of rows at a time
        _simd_kernel(
            *args,
            np.ascontiguousarray(pushes, dtype=np.float64),
            np.ascontiguousarray(b_key[:, 2]),
            starts,
            ends,
            *kernels.step_args(n, dt, runaway, ang_tol, rate_tol),
            int(rec_every),
            xrec,
            urec,
            res,
            stops,
        )
    kernels.unpack_table(res, BLOCK_OUTPUTS, into=out, rows=idx)
    if n_rec:
        out["x"][idx] = xrec
        out["u"][idx] = urec
