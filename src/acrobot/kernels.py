r"""Compiled closed-loop kernels: many RK4 runs at once, one per row.

The compiled engine of both :func:`acrobot.simulate` (``engine="compiled"``, one row) and
:func:`acrobot.batch.simulate_many` (many rows in parallel). It sits in the simulate/batch
layer below both: it imports the model and the controllers only, ``simulate`` imports it and
:mod:`acrobot.batch` imports ``simulate`` and it (so the dependencies point one way;
:mod:`acrobot.batch.kernels` re-exports it under its former name).

One row is exactly the scheme of :func:`acrobot.simulate.simulate` with ``method="rk4"``,
``zoh=True``, through the same compiled step, so that both give the same floating-point
results:

- sample times ``t_k = k dt`` (``np.arange(n + 1) * dt``), ``n = round(t_final / dt)``;
- the torque ``τk`` is evaluated once per step at ``(t_k, x_k)``, clipped to ``[-L, L]`` with
  ``L`` the tighter of the run's torque limit and the controller's own, and held over the
  step (zero-order hold);
- the push force at the tip is held over each step like the torque, on for the steps with
  ``t_start <= t_k < t_end`` (exact for a window on the step grid);
- ``x_{k+1}`` from ``x_k`` by the one RK4 step :func:`acrobot.integrate.rk4_hold_step` of
  eq. (1)–(3);
- a row whose new state fails :func:`acrobot.integrate.state_ok` (non-finite, or a joint rate
  above the runaway bound) stops there and is flagged; the others are unaffected.

The kernels also track, without storing the trajectory, what the analysis needs: the last
sample index outside the convergence box of :class:`acrobot.criteria.ConvergenceCriterion`,
the largest applied ``|τa|`` and the range of the unwrapped elbow angle ``θa``.

Adding a controller kind
------------------------
numba cannot call through a Python dict of functions in nopython mode, so dispatch is an
``if``/``elif`` chain in :func:`_control`, **the one place that lists the kinds**. (A user's
own controller needs no kind: :class:`~acrobot.controllers.Compiled`, below.) To add a
built-in kind (say 3, a new baseline):

1. write its torque as a scalar ``@jit`` function ``_ctrl_xxx(data, t, thp, tha, dthp, dtha)
   -> τa`` [N m] that unpacks its parameters from the float64 vector ``data`` (below, next to
   the others; it should call the controller's own compiled core so there is one source of
   its equations);
2. add the branch ``elif kind == 3: return _ctrl_xxx(data, t, thp, tha, dthp, dtha)`` to
   :func:`_control`;
3. add ``3: ("xxx", _ctrl_xxx)`` to :data:`CONTROL_KINDS` (and the name to
   :data:`acrobot.controllers.base.KIND_NAMES`);
4. give the controller a ``kernel_spec()`` returning ``KernelSpec(kind=3, data=...)``.

``tests/test_batch.py`` checks that every registered kind dispatches through :func:`_control`
to its own function, and that every kind named in ``KIND_NAMES`` is registered. A controller
whose kind is not registered still runs, through the Python path (:func:`controller_spec`
returns None for it). The first call after an edit of any compiled source of the package
recompiles the kernel (a few seconds; :mod:`acrobot._jit` stamps the cache); later processes
load it from the numba cache.

The alternative design, one kernel generated per kind by a closure factory, compiles less
per kind but cannot be cached reliably by numba (closures are keyed by their pickled cells);
a single cached kernel costs one well-predicted branch per step on a loop-invariant kind.

A user's function (kind 7)
--------------------------
A :class:`~acrobot.controllers.Compiled` controller is a user's ``@numba.njit`` function,
unknown when the kernels were compiled. Kind 7 calls it through its native entry address,
carried as a number in the controller's packed ``data`` row (layout at
:func:`_ctrl_compiled`), with numba's own calling convention (:func:`_call_user`), so that

- the one cached kernel serves every user function: nothing of the engine is compiled for a
  new function, in this process or the next (the function itself compiles once, or comes
  from numba's cache next to the user's module with ``cache=True``);
- an exception raised in the function comes back as a status, not as an unwinding through
  the parallel kernel nor as a message printed by a C wrapper: the row gets a NaN torque and
  stops as diverged, the first failure's time and state are recorded in ``data``, and
  :func:`raise_failures` (called after each kernel) re-evaluates the function there in
  Python and raises one :class:`~acrobot.controllers.ControllerError` naming the
  controller; a non-finite torque likewise;
- a batch may mix any number of user functions with the built-in kinds.

Its cost is one indirect, not inlined, call per step: ``bench/bench_user.py`` measures a
user copy of LQR within a few per cent of the built-in LQR kind. numba's first-class
function types (``numba.types.FunctionType``) would be the same indirect call, but through
the C wrapper of the function (an exception there is printed, needs the GIL inside a
parallel region, and the torque returned is meaningless) and with the kernel typed on the
number of user functions; a kernel specialised per user function (closure factory) would
inline the call but compile the whole engine (about 25 s) for every new function and needs
a cache keyed by the user's code (see the benchmark's ``--cold``).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator

import numba
import numpy as np
from numba import njit, prange, types
from numba.extending import intrinsic

from ._jit import jit
from .controllers.base import Saturated
from .controllers.com_sip import _comsip
from .controllers.compiled import KIND_COMPILED, Compiled, ControllerError, _signature
from .controllers.energy import _kernel as _ctrl_energy_lqr
from .controllers.lqr import _lqr
from .controllers.pfl import _kernel as _ctrl_ncpfl
from .controllers.spong import _kernel as _ctrl_spong
from .controllers.switching import _kernel as _ctrl_comsip_then_lqr
from .integrate import rk4_hold_step, state_ok

__all__ = [
    "CONTROL_KINDS",
    "KIND_PASSIVE",
    "KIND_COMPILED",
    "controller_spec",
    "raise_failures",
    "empty_outputs",
    "run_rows",
    "simulate_row",
]

#: Kind of the passive plant (no controller, τa = 0).
KIND_PASSIVE = 0


# ------------------------------------------------------------------ controller kinds
@jit
def _ctrl_passive(data, t, thp, tha, dthp, dtha):
    """Kind 0: no controller, ``τa = 0``."""
    return 0.0


@jit
def _ctrl_comsip(data, t, thp, tha, dthp, dtha):
    """Kind 1, :class:`~acrobot.controllers.ComSip`, eq. (6)–(28). ``data`` =
    ``[p (9), Kpθ, Kdθ, Kpr, Kdr, variant code, θdes, rdes]``."""
    return _comsip(
        data[0:9],
        data[9],
        data[10],
        data[11],
        data[12],
        int(data[13]),
        data[14],
        data[15],
        thp,
        tha,
        dthp,
        dtha,
    )[0]


@jit
def _ctrl_lqr(data, t, thp, tha, dthp, dtha):
    """Kind 2, :class:`~acrobot.controllers.LQR`: ``τa = -K x̃``. ``data`` = ``K (4)``."""
    return _lqr(data[0:4], thp, tha, dthp, dtha)


# Kind 7, a user's function (:class:`~acrobot.controllers.Compiled`). Its packed ``data`` row:
_C_ADDR = 0  # native entry address of the user's compiled function (exact in a float64)
_C_LEN = 1  # length of the user's data
_C_CODE = 2  # failure record, written by the kernel: 0 none, 1 non-finite torque, 2 raised
_C_T = 3  # ... the time [s] and
_C_X = 4  # ... the state (4) at the first failure
_C_DATA = 8  # the user's data from here on

_USER_ARGS = _signature().args


@intrinsic
def _call_user(typingctx, addr, data, t, thp, tha, dthp, dtha):
    """Call the compiled function at native address ``addr`` with numba's own calling
    convention (the one every ``@njit`` function is compiled for, which returns a status
    instead of unwinding): ``(τa, ok)``, ``ok`` False if the function raised (then τa is
    meaningless). Nothing of the function is known at compile time, so the kernel that calls
    it is compiled, and cached, once for every user function."""
    if data != _USER_ARGS[0]:
        return None
    sig = types.Tuple((types.float64, types.boolean))(
        types.int64, data, types.float64, types.float64, types.float64, types.float64,
        types.float64,
    )  # fmt: skip

    def codegen(context, builder, signature, args):
        argtys = list(_USER_ARGS)
        fnty = context.call_conv.get_function_type(types.float64, argtys)
        ptr = builder.inttoptr(args[0], fnty.as_pointer())
        status, res = context.call_conv.call_function(
            builder, ptr, types.float64, argtys, list(args[1:])
        )
        return context.make_tuple(builder, signature.return_type, [res, status.is_ok])

    return sig, codegen


@jit
def _ctrl_compiled(data, t, thp, tha, dthp, dtha):
    """Kind 7, :class:`~acrobot.controllers.Compiled`: the user's function through its
    address. A non-finite torque or an exception gives NaN (the row then stops as diverged)
    and, the first time, the failure record in ``data`` (layout above;
    :func:`raise_failures` turns it into the error)."""
    n = int(data[_C_LEN])
    r = _call_user(int(data[_C_ADDR]), data[_C_DATA : _C_DATA + n], t, thp, tha, dthp, dtha)
    u = r[0]
    if r[1] and math.isfinite(u):
        return u
    if data[_C_CODE] == 0.0:  # racing rows may both write: raise_failures re-checks
        data[_C_CODE] = 1.0 if r[1] else 2.0
        data[_C_T] = t
        data[_C_X] = thp
        data[_C_X + 1] = tha
        data[_C_X + 2] = dthp
        data[_C_X + 3] = dtha
    return math.nan


#: The registry: kind -> (name, compiled scalar torque ``(data, t, θp, θa, θ̇p, θ̇a) -> τa``).
#: Every entry must also have its branch in :func:`_control` (module docstring).
CONTROL_KINDS = {
    KIND_PASSIVE: ("passive", _ctrl_passive),
    1: ("comsip", _ctrl_comsip),
    2: ("lqr", _ctrl_lqr),
    3: ("spong", _ctrl_spong),
    4: ("ncpfl", _ctrl_ncpfl),
    5: ("comsip_then_lqr", _ctrl_comsip_then_lqr),
    6: ("energy_lqr", _ctrl_energy_lqr),
    KIND_COMPILED: ("compiled", _ctrl_compiled),
}


@jit
def _control(kind, data, t, thp, tha, dthp, dtha):
    """Torque [N m] of controller ``kind`` with parameters ``data`` at ``(t, x)``.

    The one place that lists the kinds of :data:`CONTROL_KINDS`. An unknown kind gives NaN,
    which flags the row as diverged (the Python side rejects unknown kinds before that).
    """
    if kind == 1:
        return _ctrl_comsip(data, t, thp, tha, dthp, dtha)
    elif kind == 2:
        return _ctrl_lqr(data, t, thp, tha, dthp, dtha)
    elif kind == 3:
        return _ctrl_spong(data, t, thp, tha, dthp, dtha)
    elif kind == 4:
        return _ctrl_ncpfl(data, t, thp, tha, dthp, dtha)
    elif kind == 5:
        return _ctrl_comsip_then_lqr(data, t, thp, tha, dthp, dtha)
    elif kind == 6:
        return _ctrl_energy_lqr(data, t, thp, tha, dthp, dtha)
    elif kind == KIND_COMPILED:
        return _ctrl_compiled(data, t, thp, tha, dthp, dtha)
    elif kind == KIND_PASSIVE:
        return _ctrl_passive(data, t, thp, tha, dthp, dtha)
    return math.nan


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
    xrec[j, 0] = thp
    xrec[j, 1] = tha
    xrec[j, 2] = dthp
    xrec[j, 3] = dtha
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


@jit
def _row(
    p, kind, data, lim, push, x0, n, dt, runaway, ang_tol, rate_tol, rec_every, xrec, urec, xf
):
    """Integrate one row for ``n`` steps; see the module docstring.

    Writes the last state into ``xf`` (4,) and, when ``rec_every > 0``, every
    ``rec_every``-th sample into ``xrec`` (n_rec, 4) and its torque into ``urec`` (n_rec,)
    (NaN after a divergence). Returns ``(k_fail, last_out, umax, tha_min, tha_max)``:
    ``k_fail`` the sample index of the first bad state (-1 if none), ``last_out`` the last
    sample index outside the convergence box (-1 if none).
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
    for k in range(n):
        tk = k * dt
        if not _inside(thp, tha, dthp, dtha, ang_tol, rate_tol):
            last_out = k
        u = _clip(_control(kind, data, tk, thp, tha, dthp, dtha), lim)
        if abs(u) > umax:
            umax = abs(u)
        if k == rec_next:
            j = _record(xrec, urec, j, thp, tha, dthp, dtha, u)
            rec_next += rec_every
        # the push, like the torque, is held over the step: on when t_on <= t_k < t_off
        fx, fy = (fx_on, fy_on) if t_on <= tk and tk < t_off else (0.0, 0.0)
        thp, tha, dthp, dtha = rk4_hold_step(p, thp, tha, dthp, dtha, 0.0, u, fx, fy, dt)
        if not state_ok(thp, tha, dthp, dtha, runaway):
            k_fail = k + 1
            break
        if tha < amin:
            amin = tha
        elif tha > amax:
            amax = tha
    if k_fail < 0:
        if not _inside(thp, tha, dthp, dtha, ang_tol, rate_tol):
            last_out = n
        u = _clip(_control(kind, data, n * dt, thp, tha, dthp, dtha), lim)
        if abs(u) > umax:
            umax = abs(u)
        if n == rec_next:
            j = _record(xrec, urec, j, thp, tha, dthp, dtha, u)
    _nan_from(xrec, urec, j)
    xf[0] = thp
    xf[1] = tha
    xf[2] = dthp
    xf[3] = dtha
    return k_fail, last_out, umax, amin, amax


@njit(parallel=True, cache=True, fastmath=False, error_model="numpy")
def _batch_kernel(
    p_rows,
    p_idx,
    kinds,
    data,
    lims,
    c_idx,
    pushes,
    q_idx,
    x0s,
    n,
    dt,
    runaway,
    ang_tol,
    rate_tol,
    rec_every,
    xrec,
    urec,
    xf,
    k_fail,
    last_out,
    umax,
    tha_min,
    tha_max,
):
    """Run every row of ``x0s`` (N, 4) in parallel (``prange``); row ``i`` uses the plant
    ``p_rows[p_idx[i]]``, the controller ``(kinds, data, lims)[c_idx[i]]`` and the push
    ``pushes[q_idx[i]]`` = ``(Fx, Fy, t_start, t_end)``. Outputs are written in place."""
    for i in prange(x0s.shape[0]):
        c = c_idx[i]
        r = _row(
            p_rows[p_idx[i]],
            kinds[c],
            data[c],
            lims[c],
            pushes[q_idx[i]],
            x0s[i],
            n,
            dt,
            runaway,
            ang_tol,
            rate_tol,
            rec_every,
            xrec[i],
            urec[i],
            xf[i],
        )
        k_fail[i] = r[0]
        last_out[i] = r[1]
        umax[i] = r[2]
        tha_min[i] = r[3]
        tha_max[i] = r[4]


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


def controller_spec(controller) -> tuple[int, np.ndarray, float] | None:
    """``(kind, data, limit)`` of a controller the kernels can run, else ``None``.

    ``None`` (no controller) is the passive kind 0. A controller qualifies when its
    ``kernel_spec()`` names a kind of :data:`CONTROL_KINDS`; a :class:`Saturated` around a
    controller without one does not.
    """
    if controller is None:
        return KIND_PASSIVE, np.zeros(1), math.inf
    get = getattr(controller, "kernel_spec", None)
    if get is None:
        return None
    try:
        spec = get()
    except AttributeError:  # e.g. Saturated around a plain callable
        if isinstance(controller, Saturated):
            return None
        raise
    kind = int(spec.kind)
    if kind not in CONTROL_KINDS:
        return None
    data = np.ascontiguousarray(spec.data, dtype=np.float64).ravel()
    if kind == KIND_COMPILED:
        return _compiled_spec(controller, spec, data)
    return kind, data, float(spec.limit)


class _CompiledSpec(tuple):
    """``(kind, data, limit)`` of a user's function, with the :class:`Compiled` that explains
    its failures (``.controller``)."""

    controller: Compiled


def _compiled_spec(controller, spec, data: np.ndarray) -> _CompiledSpec:
    """The packed ``(KIND_COMPILED, data, limit)`` of a user's function (layout at
    :func:`_ctrl_compiled`): its native address, the data length, an empty failure record, the
    data."""
    inner = controller
    while isinstance(inner, Saturated):
        inner = inner.inner
    user = inner if isinstance(inner, Compiled) else Compiled(spec.function, data)
    fn = spec.function
    if user.function is not fn:
        user = Compiled(fn, data, name=user.name)
    cres = fn.overloads.get(_USER_ARGS)
    if cres is None:  # Compiled compiles it; a hand-made KernelSpec may not have
        user = Compiled(fn, data, name=user.name)
        cres = fn.overloads[_USER_ARGS]
    addr = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
    if not 0 < addr < 2**53:  # user-space addresses are below 2**47 on every 64-bit OS
        raise ControllerError(f"controller {user.name!r}: unusable function address {addr:#x}")
    packed = np.zeros(_C_DATA + data.size)
    packed[_C_ADDR] = float(addr)
    packed[_C_LEN] = float(data.size)
    packed[_C_DATA:] = data
    out = _CompiledSpec((KIND_COMPILED, packed, float(spec.limit)))
    out.controller = user
    return out


def raise_failures(specs: list, data: np.ndarray) -> None:
    """After a kernel ran the controllers ``specs`` packed into ``data`` (:func:`pack_specs`):
    raise the :class:`ControllerError` of the first user function that failed in it (a
    non-finite torque or an exception; the message names the controller, the time, the state
    and the exception). A no-op for the built-in kinds.

    Raises
    ------
    ControllerError
    """
    for i, s in enumerate(specs):
        if s[0] == KIND_COMPILED and data[i, _C_CODE] != 0.0:
            t = float(data[i, _C_T])
            x = data[i, _C_X : _C_X + 4].copy()
            raise s.controller.diagnose(t, x)


def pack_specs(
    specs: list[tuple[int, np.ndarray, float]], torque_limit: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The kernels' controller arrays from :func:`controller_spec` tuples: ``kinds`` (C,)
    int64, ``data`` (C, m) float64 (each row zero-padded to the longest) and ``lims`` (C,)
    [N m], each controller's limit combined with the run-wide ``torque_limit``."""
    m = max(s[1].size for s in specs)
    kinds = np.array([s[0] for s in specs], dtype=np.int64)
    data = np.zeros((len(specs), m))
    for i, s in enumerate(specs):
        data[i, : s[1].size] = s[1]
    lims = np.array([min(s[2], torque_limit) for s in specs], dtype=np.float64)
    return kinds, data, lims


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
    specs: list[tuple[int, np.ndarray, float]],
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
) -> dict[str, np.ndarray]:
    """Run the compiled kernel on rows ``x0s`` (N, 4); the low-level entry point.

    Parameters
    ----------
    p_rows : ndarray, shape (P, 9)
        Plant parameter vectors (``AcrobotParams.as_array``); row ``i`` uses ``p_idx[i]``.
    specs : list of (kind, data, limit)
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

    Returns
    -------
    dict
        ``out``, filled.
    """
    kinds, data, lims = pack_specs(specs, torque_limit)
    if out is None:
        out = empty_outputs(x0s.shape[0], n // rec_every + 1 if rec_every > 0 else 0)
    _batch_kernel(
        np.ascontiguousarray(p_rows, dtype=np.float64),
        np.ascontiguousarray(p_idx, dtype=np.int64),
        kinds,
        data,
        lims,
        np.ascontiguousarray(c_idx, dtype=np.int64),
        np.ascontiguousarray(pushes, dtype=np.float64),
        np.ascontiguousarray(q_idx, dtype=np.int64),
        np.ascontiguousarray(x0s, dtype=np.float64),
        int(n),
        float(dt),
        float(runaway),
        float(ang_tol),
        float(rate_tol),
        int(rec_every),
        out["x"],
        out["u"],
        out["x_final"],
        out["k_fail"],
        out["last_out"],
        out["max_abs_torque"],
        out["tha_min"],
        out["tha_max"],
    )
    raise_failures(specs, data)
    return out


def simulate_row(
    p: np.ndarray,
    spec: tuple[int, np.ndarray, float],
    x0: np.ndarray,
    n: int,
    dt: float,
    push,
    torque_limit: float,
    runaway: float,
) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """One full trajectory by the batch kernel (the compiled engine of ``simulate``).

    Parameters
    ----------
    p : ndarray, shape (9,)
        Plant parameters (``AcrobotParams.as_array``).
    spec : (kind, data, limit)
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
    return out["x"][0], out["u"][0], int(out["k_fail"][0]), out["x_final"][0]
