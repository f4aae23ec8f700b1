"""Many closed-loop runs at once: :func:`simulate_many` returns a :class:`BatchResult`.

Each row is the reference scheme of :func:`acrobot.simulate.simulate` (``method="rk4"``,
zero-order hold), run by the compiled kernels of :mod:`acrobot.kernels` in parallel over
rows when the controller is built in (it has a ``kernel_spec()``: :class:`ComSip` in both
variants, :class:`LQR`, :class:`Saturated` around them, a user's numba function wrapped in
:class:`~acrobot.controllers.Compiled`, or ``None`` for the passive plant).
Any other callable runs row by row through :func:`simulate` itself (same results, Python
speed).

Per row, without storing the trajectory, the run reports its final state, whether and when it
converged (:class:`~acrobot.criteria.ConvergenceCriterion`, evaluated on every sample exactly
as :meth:`~acrobot.criteria.ConvergenceCriterion.evaluate` does), the largest applied torque,
whether it diverged (non-finite state or a joint rate above
:data:`acrobot.simulate.RUNAWAY_RATE`; the row stops there, the others are unaffected), and
whether it "helicoptered" (the unwrapped elbow angle θa swept a range wider than 2π).

The compiled work is cut into blocks of about :data:`BLOCK_STEPS` trajectory-steps
(:func:`plan_blocks`): whole runs in row blocks, or, for a few very long runs, consecutive
stretches of time that continue from the states where the previous block stopped. Each
compiled call thus returns within a fraction of a second, and Ctrl-C (which Python raises
only between two calls into compiled code) stops a batch promptly. The results are the same
bits whatever the blocks (``tests/test_blocks.py``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numba
import numpy as np

from ..controllers.base import Kind
from ..criteria import ConvergenceCriterion
from ..kernels import controller_spec, empty_outputs, initial_states, run_rows
from ..params import AcrobotParams
from ..records import Record
from ..simulate import RUNAWAY_RATE, Push, SimulationError, simulate
from .simd import StopCertificate
from .simd import run_rows as run_fast

__all__ = ["BatchResult", "simulate_many", "plan_blocks", "BLOCK_ROWS", "BLOCK_STEPS",
           "TIME_INVARIANT_KINDS"]  # fmt: skip

#: Rows handed to the kernel per call at most: bounds the working memory of a huge batch.
BLOCK_ROWS = 16384
#: Trajectory-steps per compiled call (about 0.1-0.4 s of work on one or two cores): Python
#: raises KeyboardInterrupt between two calls, so Ctrl-C is honoured within that time.
BLOCK_STEPS = 1 << 19
#: Controller kinds (:data:`acrobot.kernels.CONTROL_KINDS`) whose torque does not
#: depend on ``t``: runs of them may be split in time (``tests/test_batch.py`` checks that
#: every kind listed here gives the same torque at any ``t``). A new kind that reads ``t``
#: stays out of this set and is run in whole trajectories.
TIME_INVARIANT_KINDS = frozenset(int(k) for k in (Kind.PASSIVE, Kind.COMSIP, Kind.LQR, Kind.SPONG,
                                                  Kind.NCPFL, Kind.COMSIP_THEN_LQR,
                                                  Kind.ENERGY_LQR))  # fmt: skip


@dataclass(repr=False)
class BatchResult(Record):
    """Outcome of :func:`simulate_many`, one entry per row of ``x0s``.

    Attributes
    ----------
    x_final : ndarray, shape (N, 4)
        State at ``t_final`` [rad, rad/s]; for a diverged row, the first bad state.
    converged : ndarray of bool, shape (N,)
        Inside the criterion's box over the whole last ``hold`` seconds.
    settle_time : ndarray, shape (N,)
        First sample time [s] after which the row stays inside the box; NaN if not converged.
    max_abs_torque : ndarray, shape (N,)
        Largest ``|τa|`` [N m] applied (after the limits), over every sample including the
        last; for a diverged row, over the samples before it diverged (NaN on the Python
        path, which keeps no trajectory of a failed run; likewise ``theta_a_range``).
    diverged : ndarray of bool, shape (N,)
        The state became non-finite or a joint rate exceeded ``RUNAWAY_RATE``.
    t_diverged : ndarray, shape (N,)
        Sample time [s] of the first bad state; NaN for rows that did not diverge.
    helicopter : ndarray of bool, shape (N,)
        The unwrapped elbow angle θa covered a range ``max - min > 2π`` [rad].
    theta_a_range : ndarray, shape (N,)
        That range ``max θa - min θa`` [rad].
    controller_state : ndarray, shape (N, s), or None
        Each row's controller state at the end of its run (a stateful compiled controller,
        :mod:`acrobot.controllers.compiled`); None when every controller is stateless.
    x : ndarray, shape (N, n_rec, 4), or None
        Recorded states (``record_every`` set), NaN after a divergence.
    u : ndarray, shape (N, n_rec), or None
        Torque applied from each recorded sample [N m].
    t : ndarray, shape (n_rec,), or None
        Times of the recorded samples [s] (as :attr:`acrobot.simulate.Trajectory.t`).
    t_final, dt : float
        Duration actually simulated (``n dt``) and step [s].
    criterion : ConvergenceCriterion
    info : dict
        ``engine`` ("compiled" or "python"), ``workers``, ``elapsed`` [s] of the integration,
        ``steps`` (N n, trajectory-steps requested).
    """

    x_final: np.ndarray
    converged: np.ndarray
    settle_time: np.ndarray
    max_abs_torque: np.ndarray
    diverged: np.ndarray
    t_diverged: np.ndarray
    helicopter: np.ndarray
    theta_a_range: np.ndarray
    t_final: float
    dt: float
    criterion: ConvergenceCriterion
    x: np.ndarray | None = None
    u: np.ndarray | None = None
    t: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)
    controller_state: np.ndarray | None = None

    def __len__(self) -> int:
        return self.x_final.shape[0]

    def _summary_lines(self) -> list[str]:
        n = len(self)
        conv = self.converged
        st = self.settle_time[conv]
        eng = self.info.get("engine", "")
        settle = (f"settle median {np.median(st):.3g} s, max {np.max(st):.3g} s"
                  if st.size else "no row settled")  # fmt: skip
        tq = self.max_abs_torque[np.isfinite(self.max_abs_torque)]
        peak = float(tq.max()) if tq.size else math.nan
        return [
            f"{n} rows, t_final {self.t_final:g} s, dt {self.dt:g} s" + (f", {eng}" if eng else ""),
            f"converged {int(conv.sum())}/{n} ({conv.mean() if n else 0.0:.1%}), diverged "
            f"{int(self.diverged.sum())}, helicopter {int(self.helicopter.sum())}",
            f"{settle}; peak |τa| {peak:.4g} N m",
        ]

    @property
    def steps_per_second(self) -> float:
        """Trajectory-steps integrated per second of wall time [1/s]."""
        return self.info["steps"] / self.info["elapsed"]


# ---------------------------------------------------------------------- input handling
def _as_rows(value, n_rows: int, what: str, single) -> tuple[list, np.ndarray]:
    """One value for every row, or a sequence of ``n_rows`` values: (unique list, index)."""
    if single(value):
        return [value], np.zeros(n_rows, dtype=np.int64)
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence | np.ndarray):
        raise ValueError(f"{what}: expected one value or a sequence of {n_rows}, got {value!r}")
    vals = list(value)
    if len(vals) != n_rows:
        raise ValueError(f"{what}: need one for every row ({n_rows}), got {len(vals)}")
    return vals, np.arange(n_rows, dtype=np.int64)


def _is_single_push(push) -> bool:
    if push is None or isinstance(push, Push):
        return True
    try:
        vals = list(push)
    except TypeError:
        msg = f"push must be a Push, (Fx, Fy, t_start, t_end) or None, got {push!r}"
        raise ValueError(msg) from None
    return len(vals) == 4 and all(
        isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
        for v in vals
    )


def _push_row(push) -> list[float]:
    push = Push.coerce(push)
    if push is None:
        return [0.0, 0.0, math.inf, math.inf]  # never active
    return [push.fx, push.fy, push.t_start, push.t_end]


def _check_x0s(x0s) -> np.ndarray:
    try:
        x = np.array(x0s, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"x0s must be numbers of shape (N, 4): {e}") from None
    if x.ndim != 2 or x.shape[1] != 4 or x.shape[0] < 1:
        raise ValueError(f"x0s must have shape (N, 4) with N >= 1, got {x.shape}")
    bad = ~np.all(np.isfinite(x), axis=1)
    if bad.any():
        raise ValueError(f"x0s must be finite; row {int(np.flatnonzero(bad)[0])} is not")
    return x


def _check_workers(workers) -> int:
    top = numba.config.NUMBA_NUM_THREADS
    if workers is None:
        return top
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)):
        raise ValueError(f"workers must be an integer, got {workers!r}")
    if not 1 <= int(workers) <= top:
        raise ValueError(f"workers must be between 1 and {top}, got {workers}")
    return int(workers)


# ------------------------------------------------------------------------ public API
def simulate_many(
    params: AcrobotParams | Sequence[AcrobotParams],
    controller,
    x0s: np.ndarray,
    t_final: float,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    record_every: int | None = None,
    push: Push | tuple | Sequence | None = None,
    torque_limit: float | None = None,
    workers: int | None = None,
    precision: str = "exact",
    stop: StopCertificate | None = None,
) -> BatchResult:
    """Simulate the closed loop from every row of ``x0s``.

    Row ``i`` gives the same states as ``simulate(params, controller, x0s[i], t_final, dt,
    method="rk4", push=push, torque_limit=torque_limit)`` (tested to 1e-10).

    Parameters
    ----------
    params : AcrobotParams or sequence of N AcrobotParams
        The plant, for all rows or one per row.
    controller : Controller, None, or sequence of N of them
        Elbow torque ``(t, x) -> τa`` [N m]; ``None`` for the passive plant. Built-in
        controllers (with ``kernel_spec()``) run compiled; other callables run through
        :func:`simulate` row by row.
    x0s : array_like, shape (N, 4)
        Initial states (θp, θa, θ̇p, θ̇a) [rad, rad/s].
    t_final : float
        Duration [s]; ``n = round(t_final / dt)`` steps are taken.
    dt : float
        RK4 step [s].
    criterion : ConvergenceCriterion, optional
        Convergence box; default ``ConvergenceCriterion()``.
    record_every : int, optional
        Keep every ``record_every``-th sample (``x``, ``u``, ``t`` of the result); by
        default nothing is recorded. Memory: ``N (n / record_every + 1) 40`` bytes.
    push : Push, (Fx, Fy, t_start, t_end), None, or sequence of N of them
        Force at the tip [N] over ``[t_start, t_end)`` [s].
    torque_limit : float, optional
        Clip every torque to ``[-limit, limit]`` [N m] (together with a
        :class:`~acrobot.controllers.Saturated` limit, the tighter wins).
    workers : int, optional
        Threads (``numba.set_num_threads``); default all of numba's.
    precision : {"exact", "fast"}
        ``"exact"`` (default): the scalar kernel, bit-identical to ``simulate``. ``"fast"``:
        the SIMD kernel of :mod:`acrobot.batch.simd`, 7-10x faster (8 rows per vector
        instruction, polynomial trigonometry ≤ 2 ulp; states equal to rounding, ≤ 1e-12
        relative per step, so a chaotic row's outcome may differ). Every built-in kind has
        a lane form; Python-path controllers are unaffected. ``info["precision"]`` says
        which ran.
    stop : StopCertificate, optional
        Only with ``precision="fast"``: rows that enter its certified region with its catch
        controller in charge (an LQR, or a switching controller whose LQR region contains
        it), after any push, stop there with the outcome and settle time of the full run
        (:class:`acrobot.batch.StopCertificate`); ``info["t_stopped"]`` (N,) is the time
        each stopped [s] (NaN: ran to the end or diverged), their ``x_final``,
        ``max_abs_torque`` and ``theta_a_range`` are those up to the stop.

    Returns
    -------
    BatchResult

    Raises
    ------
    ValueError
        Bad arguments: ``x0s`` not of shape (N, 4) or not finite, non-positive ``t_final``,
        ``dt``, ``torque_limit`` or ``record_every``, mismatched per-row sequences, an
        unknown ``precision``, ``stop`` without ``precision="fast"``.
    """
    x0s = _check_x0s(x0s)
    rows = x0s.shape[0]
    t_final = float(t_final)
    dt = float(dt)
    if not (math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be positive, got {t_final}")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be positive, got {dt}")
    n = int(round(t_final / dt))
    if n < 1:
        raise ValueError(f"t_final = {t_final} is shorter than one step dt = {dt}")
    if torque_limit is not None and not (float(torque_limit) > 0):
        raise ValueError(f"torque limit must be positive, got {torque_limit}")
    lim = math.inf if torque_limit is None else float(torque_limit)
    if record_every is not None:
        if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)):
            raise ValueError(f"record_every must be a positive integer, got {record_every!r}")
        if record_every < 1:
            raise ValueError(f"record_every must be a positive integer, got {record_every}")
    rec = 0 if record_every is None else int(record_every)
    crit = ConvergenceCriterion() if criterion is None else criterion
    if not isinstance(crit, ConvergenceCriterion):
        raise ValueError(f"criterion must be a ConvergenceCriterion, got {criterion!r}")
    n_threads = _check_workers(workers)
    if precision not in ("exact", "fast"):
        raise ValueError(f"precision must be 'exact' or 'fast', got {precision!r}")
    if stop is not None and (precision != "fast" or not isinstance(stop, StopCertificate)):
        raise ValueError("stop needs precision='fast' and a StopCertificate")

    plants, p_idx = _as_rows(params, rows, "params", lambda v: isinstance(v, AcrobotParams))
    for pl in plants:
        if not isinstance(pl, AcrobotParams):
            raise ValueError(f"params must be AcrobotParams, got {pl!r}")
    ctrls, c_idx = _as_rows(controller, rows, "controller", lambda v: v is None or callable(v))
    push_list, q_idx = _as_rows(push, rows, "push", _is_single_push)
    pushes = np.array([_push_row(q) for q in push_list], dtype=np.float64)

    specs = [controller_spec(c) for c in ctrls]
    t0 = time.perf_counter()
    if all(s is not None for s in specs):
        engine = "compiled"
        p_rows = np.array([pl.plant_array() for pl in plants])
        run = partial(run_fast, certificate=stop) if precision == "fast" else run_rows
        out = _run_compiled(
            p_rows, p_idx, specs, c_idx, pushes, q_idx, x0s, n, dt, crit, rec, lim, n_threads, run
        )
    else:
        engine = "python"
        out = _run_python(
            plants, p_idx, ctrls, c_idx, push_list, q_idx, x0s, t_final, dt, crit, rec, torque_limit
        )
    elapsed = time.perf_counter() - t0

    t = np.arange(n + 1) * dt
    res = _assemble(out, t, n, dt, crit, rec, rows, engine, n_threads, elapsed)
    res.info["precision"] = precision if engine == "compiled" else "exact"
    if stop is not None:
        k_stop = out.get("k_stop", np.full(rows, -1))
        res.info["t_stopped"] = np.where(k_stop >= 0, k_stop * dt, np.nan)
    states = out.get("controller_state")
    if states is not None and states.shape[1] > 0:
        res.controller_state = states
    return res


def plan_blocks(rows: int, n: int, n_threads: int, rec: int, time_split: bool,
                period: int = 1) -> tuple[int, int]:  # fmt: skip
    """``(rows per block, steps per block)`` of a batch of ``rows`` runs of ``n`` steps.

    Every compiled call gets about :data:`BLOCK_STEPS` trajectory-steps (whole runs of
    ``n`` steps, at most :data:`BLOCK_ROWS` rows), so that it returns within a fraction of a
    second and Ctrl-C (raised by Python between two calls) is honoured promptly. When fewer
    whole runs than threads fit in that budget and ``time_split`` is allowed, runs are split
    in time instead: ``min(rows, n_threads)`` rows for ``BLOCK_STEPS / rows`` steps (a
    multiple of ``rec`` when recording, and of ``period``, the least common multiple of the
    control periods, so that every call starts at a control update) per call.
    """
    fit = BLOCK_STEPS // max(n, 1)  # whole runs within the budget (0: not even one)
    if fit >= min(rows, n_threads) or not time_split:
        return min(rows, BLOCK_ROWS, max(1, fit)), n
    r = max(1, min(rows, n_threads))
    m = max(1, BLOCK_STEPS // r)
    step = math.lcm(rec if rec > 0 else 1, int(period))
    m = max(step, m - m % step)
    return r, min(m, n)


def _time_invariant(specs, pushes, q_idx) -> bool:
    """Whether splitting the runs in time leaves their results unchanged: every controller
    kind ignores ``t`` and no push is ever on (the kernel's push window is in local time)."""
    if any(int(s[0]) not in TIME_INVARIANT_KINDS for s in specs):
        return False
    used = pushes[np.unique(q_idx)]
    return bool(np.all(used[:, 2] == math.inf))


def _run_compiled(
    p_rows, p_idx, specs, c_idx, pushes, q_idx, x0s, n, dt, crit, rec, lim, n_threads, run
) -> dict[str, np.ndarray]:
    rows = x0s.shape[0]
    previous = numba.get_num_threads()
    numba.set_num_threads(min(n_threads, rows))  # no idle threads to wake for a few rows
    out = empty_outputs(rows, n // rec + 1 if rec > 0 else 0)
    out["k_stop"] = np.full(rows, -1, dtype=np.int64)  # written by an early-stopping run
    out["controller_state"] = initial_states(specs, c_idx)  # carried across the time blocks
    # time blocks: the exact kernel only (the fast one's early stop needs whole runs)
    split = run is run_rows and _time_invariant(specs, pushes, q_idx)
    period = math.lcm(*(int(s.period) for s in specs))
    rb, m = plan_blocks(rows, n, min(n_threads, rows), rec, split, period)
    args = (run, p_rows, specs, pushes, dt, crit, rec, lim, n_threads)
    try:
        for b0 in range(0, rows, rb):
            b1 = min(rows, b0 + rb)
            block = {k: v[b0:b1] for k, v in out.items()}  # C-contiguous views
            sel = slice(b0, b1)
            if m >= n:
                _call(*args, p_idx[sel], c_idx[sel], q_idx[sel], x0s[sel], n, block)
            else:
                _time_blocks(*args, p_idx[sel], c_idx[sel], q_idx[sel], x0s[sel], n, m, block)
    finally:
        numba.set_num_threads(previous)
    return out


def _call(run, p_rows, specs, pushes, dt, crit, rec, lim, n_threads, p_idx, c_idx, q_idx, x0s,
          n, out, end=True) -> None:  # fmt: skip
    """One compiled call of ``run`` on rows ``x0s`` for ``n`` steps, into ``out``, the rows'
    controller states ``out["controller_state"]`` updated in place (``end`` False: a time
    block that is not the last, :func:`acrobot.kernels.run_rows`)."""
    states = out["controller_state"]
    extra = {} if end else {"end": False}
    # dynamic scheduling in small chunks: rows that diverge early end early
    with numba.parallel_chunksize(max(1, x0s.shape[0] // (8 * n_threads))):
        res = run(p_rows, p_idx, specs, c_idx, pushes, q_idx, x0s, n, dt, RUNAWAY_RATE,
                  crit.angle_tol, crit.rate_tol, rec, lim, out=out, states=states,
                  **extra)  # fmt: skip
    states[:] = res["controller_state"]  # the same array unless the kernel needed a copy


def _time_blocks(run, p_rows, specs, pushes, dt, crit, rec, lim, n_threads, p_idx, c_idx,
                 q_idx, x0s, n, m, out) -> None:  # fmt: skip
    """Rows ``x0s`` for ``n`` steps as consecutive compiled calls of ``m`` steps each.

    Each call starts from the states where the previous one ended (the same float64
    values: the same bits as one call) and the controller states where it left them, and
    its per-row summaries are merged: the last sample outside the box and a divergence
    shifted by the call's first step, the largest torque and the θa range over all calls
    (a call's last sample is the next one's first: only the last call samples its end, so
    that a stateful controller is updated there once). Rows that diverged take no part in
    later calls. Recording needs ``m`` to be a multiple of ``rec`` (the calls then record
    the same samples), a control period a multiple of it too (every call starts at an
    update); the caller (:func:`plan_blocks`) ensures both.
    """
    rows = x0s.shape[0]
    x = np.array(x0s, dtype=np.float64)
    out["k_fail"][:] = -1
    out["last_out"][:] = -1
    out["max_abs_torque"][:] = 0.0
    out["tha_min"][:] = x[:, 1]
    out["tha_max"][:] = x[:, 1]
    if rec:
        out["x"][:] = math.nan
        out["u"][:] = math.nan
    active = np.arange(rows)
    for k0 in range(0, n, m):
        if active.size == 0:
            break
        steps = min(m, n - k0)
        sub = empty_outputs(active.size, steps // rec + 1 if rec else 0)
        sub["controller_state"] = np.ascontiguousarray(out["controller_state"][active])
        _call(run, p_rows, specs, pushes, dt, crit, rec, lim, n_threads, p_idx[active],
              c_idx[active], q_idx[active], x[active], steps, sub,
              end=k0 + steps >= n)  # fmt: skip
        out["controller_state"][active] = sub["controller_state"]
        lo = sub["last_out"]
        seen = lo >= 0
        out["last_out"][active[seen]] = k0 + lo[seen]
        cur = out["max_abs_torque"][active]
        um = sub["max_abs_torque"]
        out["max_abs_torque"][active] = np.where(um > cur, um, cur)  # as the kernel compares
        out["tha_min"][active] = np.minimum(out["tha_min"][active], sub["tha_min"])
        out["tha_max"][active] = np.maximum(out["tha_max"][active], sub["tha_max"])
        if rec:
            j0 = k0 // rec
            j1 = j0 + sub["x"].shape[1]
            out["x"][active, j0:j1] = sub["x"]
            out["u"][active, j0:j1] = sub["u"]
        x[active] = sub["x_final"]
        failed = sub["k_fail"] >= 0
        out["k_fail"][active[failed]] = k0 + sub["k_fail"][failed]
        active = active[~failed]
    out["x_final"][:] = x


def _run_python(
    plants, p_idx, ctrls, c_idx, push_list, q_idx, x0s, t_final, dt, crit, rec, torque_limit
) -> dict[str, np.ndarray]:
    """Row by row through :func:`simulate`, returning what the kernel returns."""
    rows = x0s.shape[0]
    n = int(round(t_final / dt))
    n_rec = n // rec + 1 if rec > 0 else 0
    out = {
        "x": np.full((rows, n_rec, 4), np.nan),
        "u": np.full((rows, n_rec), np.nan),
        "x_final": np.empty((rows, 4)),
        "k_fail": np.full(rows, -1, dtype=np.int64),
        "last_out": np.full(rows, -1, dtype=np.int64),
        "max_abs_torque": np.full(rows, np.nan),
        "tha_min": np.zeros(rows),
        "tha_max": np.zeros(rows),
    }
    for i in range(rows):
        try:
            tr = simulate(
                plants[p_idx[i]],
                ctrls[c_idx[i]],
                x0s[i],
                t_final,
                dt,
                "rk4",
                push=push_list[q_idx[i]],
                torque_limit=torque_limit,
            )
        except SimulationError as e:
            out["x_final"][i] = e.x
            out["k_fail"][i] = int(round(e.t / dt))
            out["tha_min"][i] = out["tha_max"][i] = np.nan  # unknown without the trajectory
            continue
        state = getattr(ctrls[c_idx[i]], "state", None)  # a stateful Compiled's, at the end
        if isinstance(state, np.ndarray) and state.ndim == 1:
            if "controller_state" not in out:
                out["controller_state"] = np.zeros((rows, state.size))
            out["controller_state"][i, : state.size] = state
        out["x_final"][i] = tr.x[-1]
        outside = np.flatnonzero(~crit.inside(tr.x))
        out["last_out"][i] = outside[-1] if outside.size else -1
        out["max_abs_torque"][i] = np.max(np.abs(tr.u))
        out["tha_min"][i] = tr.x[:, 1].min()
        out["tha_max"][i] = tr.x[:, 1].max()
        if rec:
            out["x"][i] = tr.x[::rec]
            out["u"][i] = tr.u[::rec]
    return out


def _assemble(out, t, n, dt, crit, rec, rows, engine, n_threads, elapsed) -> BatchResult:
    """Turn kernel outputs into a :class:`BatchResult`; convergence exactly as
    :meth:`ConvergenceCriterion.evaluate` decides it from ``last_out``."""
    k_fail = out["k_fail"]
    diverged = k_fail >= 0
    last_out = out["last_out"]
    ok_end = ~diverged & (last_out != n)  # the last sample is inside the box
    settle_all = t[np.clip(last_out + 1, 0, n)]
    converged = ok_end & (t[-1] - settle_all >= crit.hold - 1e-12)  # as evaluate()
    settle = np.where(converged, settle_all, np.nan)
    t_div = np.where(diverged, t[np.clip(k_fail, 0, n)], np.nan)
    span = out["tha_max"] - out["tha_min"]
    return BatchResult(
        x_final=out["x_final"],
        converged=converged,
        settle_time=settle,
        max_abs_torque=out["max_abs_torque"],
        diverged=diverged,
        t_diverged=t_div,
        helicopter=~np.isnan(span) & (span > 2.0 * math.pi),
        theta_a_range=span,
        t_final=float(t[-1]),
        dt=dt,
        criterion=crit,
        x=out["x"] if rec else None,
        u=out["u"] if rec else None,
        t=t[::rec] if rec else None,
        info={"engine": engine, "workers": n_threads, "elapsed": elapsed, "steps": rows * n},
    )
