r"""Outcomes of closed-loop runs judged over a window of samples, singly and on basin grids.

Whether a run "balances" is judged over a *window* of samples (every RK4 sample in it), by
:data:`CRITERIA`: the project's joint criterion (:class:`~acrobot.criteria.ConvergenceCriterion`,
2° and 0.05 rad/s) and a loose one (5°, 0.2 rad/s); a CoM criterion
(θs within 2° of upright and rs within 2 cm of r_des); and the CoM angle alone (θs within 2°
or 5°, rs free: the CoM is balanced while the body may fold or the elbow spin).

- :func:`window_flags`: every criterion over windows of samples, and window statistics.
- :func:`tail_pass`: continue runs from their state at a horizon T and judge ``[T, T + hold]``
  (the closed loop is autonomous, so this is the same trajectory): it keeps the stored maps of
  :mod:`acrobot.analysis.basin` usable as they are.
- :func:`judged_basin`: a basin map and the judgement of the window after its horizon
  (:class:`BasinRun`); :func:`outcome_categories`, :func:`sub_run`, :func:`mirror_check`.
- :func:`run_summary`: convergence, the window criteria and what one trajectory does at its end.

Analysis only: every function returns data; the stores a basin map may use are paths chosen by
the caller.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._jit import jit
from ..com import sip_jit
from ..controllers.base import Controller
from ..controllers.com_sip import ComSip
from ..criteria import ConvergenceCriterion
from ..grids import Torus, axis_values
from ..params import AcrobotParams
from ..records import Record
from ..simulate import Trajectory
from .basin import basin_dataset, basin_sweep, run_basin

__all__ = [
    "RunSummary",
    "CRITERIA",
    "CRITERION_LABELS",
    "BasinRun",
    "judged_basin",
    "mirror_check",
    "outcome_categories",
    "polar",
    "run_summary",
    "sub_run",
    "tail_pass",
    "trajectory_flags",
    "window_flags",
]

#: Window criteria: name -> (one-line description, kind, angle bound [deg], second bound).
#: "joint": both wrapped joint angles below the angle bound and both joint rates below the
#: second bound [rad/s] (the box of ConvergenceCriterion); "com": ``|θs|`` below the angle
#: bound and ``|rs - r_des|`` below the second bound [m]; "angle": ``|θs|`` below the angle
#: bound only.
CRITERIA: dict[str, tuple[str, str, float, float]] = {
    "joint_2": ("joint: |θp|,|θa| < 2°, |θ̇p|,|θ̇a| < 0.05 rad/s", "joint", 2.0, 0.05),
    "joint_5": ("joint, loose: |θp|,|θa| < 5°, |θ̇p|,|θ̇a| < 0.2 rad/s", "joint", 5.0, 0.2),
    "com_2": ("CoM: |θs| < 2° and |rs − r_des| < 2 cm", "com", 2.0, 0.02),
    "ths_2": ("CoM angle: |θs| < 2° (rs free)", "angle", 2.0, math.nan),
    "ths_5": ("CoM angle: |θs| < 5° (rs free)", "angle", 5.0, math.nan),
}
#: Short labels of the criteria (table columns, legends).
CRITERION_LABELS = {
    "joint_2": "joint 2°",
    "joint_5": "joint 5°",
    "com_2": "CoM 2°/2 cm",
    "ths_2": "θs 2°",
    "ths_5": "θs 5°",
}
_TWO_PI = 2.0 * math.pi
#: Rows recorded at once by :func:`tail_pass` (memory: rows × (hold/dt + 1) × 40 bytes).
_TAIL_BLOCK = 512


@jit
def _polar_rows(p, x):
    """θs [rad] and rs [m] of each row of ``x`` (shape (m, 4)), eq. (10)-(15)."""
    m = x.shape[0]
    ths = np.empty(m)
    rs = np.empty(m)
    for i in range(m):
        s = sip_jit(p, x[i, 0], x[i, 1], x[i, 2], x[i, 3])  # (10)-(17)
        ths[i] = s[0]
        rs[i] = s[1]
    return ths, rs


def polar(params: AcrobotParams, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """θs, rs of states of shape (..., 4) (NaN rows give NaN)."""
    flat = np.ascontiguousarray(np.asarray(x, dtype=float).reshape(-1, 4))
    ths, rs = _polar_rows(params.as_array(), flat)
    shape = np.shape(x)[:-1]
    return ths.reshape(shape), rs.reshape(shape)


def window_flags(params: AcrobotParams, x: np.ndarray, r_des: float) -> Mapping[str, np.ndarray]:
    """Every criterion of :data:`CRITERIA` over windows of samples, and window statistics.

    Parameters
    ----------
    params : AcrobotParams
        The plant (for θs and rs).
    x : ndarray, shape (..., n, 4)
        The samples of each window [rad, rad/s]; a non-finite sample fails every criterion.
    r_des : float
        Desired CoM radius [m].

    Returns
    -------
    mapping
        For each criterion name a bool array of shape (...) (True: inside at every sample);
        ``spin`` (θa swept more than 2π within the window), ``ths_max`` (largest ``|θs|``
        [rad]), ``rs_min``, ``rs_max`` [m], ``tha_min``, ``tha_max`` [rad] (unwrapped),
        ``rate_max`` (largest joint rate [rad/s]), arrays of shape (...).
    """
    x = np.asarray(x, dtype=float)
    ths, rs = polar(params, x)
    finite = np.all(np.isfinite(x), axis=(-1, -2))
    out: dict[str, np.ndarray] = {}
    for name, (_, kind, ang, second) in CRITERIA.items():
        if kind == "joint":
            inside = ConvergenceCriterion(ang, second).inside(x)
        elif kind == "com":
            inside = (np.abs(ths) < math.radians(ang)) & (np.abs(rs - r_des) < second)
        else:
            inside = np.abs(ths) < math.radians(ang)
        out[name] = np.all(inside, axis=-1) & finite
    with np.errstate(invalid="ignore"):
        tha = x[..., 1]
        out["tha_min"] = np.min(tha, axis=-1)
        out["tha_max"] = np.max(tha, axis=-1)
        out["spin"] = (out["tha_max"] - out["tha_min"] > _TWO_PI) & finite
        out["ths_max"] = np.max(np.abs(ths), axis=-1)
        out["rs_min"] = np.min(rs, axis=-1)
        out["rs_max"] = np.max(rs, axis=-1)
        out["rate_max"] = np.max(np.abs(x[..., 2:]), axis=(-1, -2))
    return out


def tail_pass(
    params: AcrobotParams,
    controller: Controller | None,
    x_start: np.ndarray,
    valid: np.ndarray,
    hold: float,
    dt: float,
    r_des: float,
    workers: int | None = None,
) -> Mapping[str, np.ndarray]:
    """Continue each run from ``x_start`` for ``hold`` seconds and judge that window.

    The closed loop is autonomous (no push, a time-invariant controller), so continuing from
    the state at T gives exactly the samples of ``[T, T + hold]`` of a longer run.

    Parameters
    ----------
    params : AcrobotParams
    controller : Controller with ``kernel_spec``
    x_start : ndarray, shape (N, 4)
        States at T [rad, rad/s].
    valid : ndarray of bool, shape (N,)
        Rows to continue (others, e.g. diverged runs, fail every criterion).
    hold, dt : float
        Window length and RK4 step [s].
    r_des : float
        Desired CoM radius [m].
    workers : int, optional
        numba threads.

    Returns
    -------
    mapping
        :func:`window_flags` of every row (NaN statistics for the rows not continued), and
        ``diverged`` (the continuation diverged).
    """
    from ..batch import simulate_many

    x_start = np.asarray(x_start, dtype=float)
    n = x_start.shape[0]
    ok = np.asarray(valid, dtype=bool) & np.all(np.isfinite(x_start), axis=1)
    out: dict[str, np.ndarray] = {name: np.zeros(n, dtype=bool) for name in CRITERIA}
    for k in ("spin", "diverged"):
        out[k] = np.zeros(n, dtype=bool)
    for k in ("ths_max", "rs_min", "rs_max", "tha_min", "tha_max", "rate_max"):
        out[k] = np.full(n, np.nan)
    rows = np.flatnonzero(ok)
    for b0 in range(0, rows.size, _TAIL_BLOCK):
        idx = rows[b0 : b0 + _TAIL_BLOCK]
        res = simulate_many(
            params, controller, x_start[idx], hold, dt, record_every=1, workers=workers
        )
        assert res.x is not None  # recorded
        flags = window_flags(params, res.x, r_des)
        for k, v in flags.items():
            out[k][idx] = v
        out["diverged"][idx] = res.diverged
    return out


def trajectory_flags(traj: Trajectory, hold: float, r_des: float) -> Mapping[str, bool | float]:
    """:func:`window_flags` over the last ``hold`` seconds of a trajectory (scalars)."""
    sel = traj.t >= traj.t[-1] - hold - 1e-9
    flags = window_flags(traj.params, traj.x[sel][None], r_des)
    return {k: (bool(v[0]) if v.dtype == bool else float(v[0])) for k, v in flags.items()}


@dataclass(repr=False)
class BasinRun(Record):
    """A basin map (xarray Dataset of :func:`~acrobot.analysis.basin.basin_map`) and the
    :func:`tail_pass` judgement of the window that follows its horizon, shaped like the grid
    ``(velocity, theta_p, theta_a)``."""

    ds: Any
    tail: dict[str, np.ndarray]
    label: str

    def fraction(self, name: str, velocity: int | None = None) -> float:
        """Fraction of the grid (or of one velocity slice) where ``name`` holds."""
        a = self.tail[name] if name in self.tail else np.asarray(self.ds[name].values)
        if velocity is not None:
            a = a[velocity]
        return float(np.mean(a))


def judged_basin(
    params: AcrobotParams,
    ctrl: ComSip,
    label: str,
    thp_deg: Torus | tuple[float, float, int],
    tha_deg: Torus | tuple[float, float, int],
    rates: Sequence[Sequence[float]],
    t_final: float,
    dt: float,
    hold: float,
    *,
    store: Callable[[str], Path | None] | None = None,
    chunk_rows: int | None = None,
    workers: int | None = None,
    precision: str = "exact",
) -> BasinRun:
    """One basin map and the :func:`tail_pass` judgement of the window after its horizon.

    Parameters
    ----------
    params : AcrobotParams
    ctrl : Controller with ``kernel_spec`` and ``r_des`` (a ComSip)
    label : str
        Name of the run (kept in :class:`BasinRun`).
    thp_deg, tha_deg : Torus or (lo, hi, n)
        Grid axes [deg] (:func:`~acrobot.analysis.basin.basin_sweep`: ``(lo, hi, n)`` both
        ends included, a :class:`~acrobot.grids.Torus` half-open).
    rates : sequence of (θ̇p, θ̇a)
        Velocity slices [rad/s].
    t_final, dt, hold : float
        Horizon T, RK4 step and judging window [s].
    store : callable ``config_hash -> path or None``, optional
        Where to keep the resumable Zarr store of this sweep (None: in memory).
    chunk_rows, workers : int, optional
        Rows per chunk, numba threads.
    precision : {"exact", "fast"}
        Kernel of the map (:func:`~acrobot.batch.simulate_many`); the window judgement runs
        on the exact kernel from the map's final states.

    Returns
    -------
    BasinRun
    """
    sweep = basin_sweep(params, ctrl, thp_deg=thp_deg, tha_deg=tha_deg, rates=rates,
                        t_final=t_final, dt=dt, precision=precision)  # fmt: skip
    path = None if store is None else store(sweep.config_hash)
    result = run_basin(sweep, store=path, chunk_rows=chunk_rows, progress=False, workers=workers)
    ds = basin_dataset(sweep, result.data)
    shape = ds["converged"].shape
    x_end = np.asarray(ds["x_final"].values).reshape(-1, 4)
    valid = ~np.asarray(ds["diverged"].values).reshape(-1)
    tail = tail_pass(params, ctrl, x_end, valid, hold, dt, ctrl.r_des, workers)  # type: ignore[arg-type]  # r_des is a float after __post_init__
    tail = {k: v.reshape(shape) for k, v in tail.items()}
    return BasinRun(ds=ds, tail=tail, label=label)


def outcome_categories(run: BasinRun) -> np.ndarray:
    """Per grid point: 0 diverged, 1 joint 2°, 2 CoM 2°/2 cm, 3 θs 2° only, 4 none."""
    t = run.tail
    div = np.asarray(run.ds["diverged"].values) | t["diverged"]
    cat = np.full(div.shape, 4, dtype=int)
    cat[t["ths_2"]] = 3
    cat[t["com_2"]] = 2
    cat[t["joint_2"]] = 1
    cat[div] = 0
    return cat


@dataclass(frozen=True, repr=False)
class RunSummary(Record):
    """What :func:`run_summary` reports of one run.

    Attributes
    ----------
    converged : bool
        The project's criterion (:class:`~acrobot.criteria.ConvergenceCriterion`).
    settle : float
        Its settle time [s].
    converged5 : bool
        Joint box 5°, 0.2 rad/s.
    settle5 : float
        Its settle time [s].
    window : Mapping[str, bool | float]
        :func:`trajectory_flags` over the last ``hold`` seconds.
    ths_min, ths_max : float
        Range of θs over the last ``last`` seconds [rad].
    rs_min, rs_max : float
        Range of rs [m].
    rs_mean : float
        Mean rs [m].
    tha_min, tha_max : float
        Range of θa (unwrapped) [rad].
    thp_min, thp_max : float
        Range of θp [rad].
    rate_max : float
        Largest joint rate [rad/s].
    tha_turns : float
        Turns swept by θa over the run.
    helicopter : bool
        θa swept more than a turn.
    tau_peak : float
        Peak |τa| [N m].
    tau_first : float
        Peak |τa| over the first 2 s [N m].
    tau_last : float
        Peak |τa| over the last 2 s [N m].
    t_tha_pos : float
        First time θa > 0 [s] (NaN if never).
    t_thp_neg : float
        First time θp < 0 [s] (NaN if never).
    last : float
        The span of the ranges [s].
    """

    converged: bool
    settle: float
    converged5: bool
    settle5: float
    window: Mapping[str, bool | float]
    ths_min: float
    ths_max: float
    rs_min: float
    rs_max: float
    rs_mean: float
    tha_min: float
    tha_max: float
    thp_min: float
    thp_max: float
    rate_max: float
    tha_turns: float
    helicopter: bool
    tau_peak: float
    tau_first: float
    tau_last: float
    t_tha_pos: float
    t_thp_neg: float
    last: float


def run_summary(traj: Trajectory, r_des: float, hold: float, last: float) -> RunSummary:
    """Convergence, the window criteria and what the run does over its last seconds.

    ``r_des`` [m] is the CoM criterion's radius, ``hold`` [s] the window of the criteria at
    the end of the run, ``last`` [s] the span of the ranges (``*_min``, ``*_max``, ``rs_mean``,
    ``rate_max``). ``tau_first``/``tau_last``: peak torque over the first and last 2 s;
    ``t_tha_pos``/``t_thp_neg``: first time θa > 0, θp < 0 (NaN if never).
    """
    t, x = traj.t, traj.x
    crit = ConvergenceCriterion()
    conv, settle = crit.evaluate(t, x)
    conv5, settle5 = ConvergenceCriterion(5.0, 0.2).evaluate(t, x)
    sel = t >= t[-1] - last - 1e-9
    sip = traj.sip
    u = np.asarray(traj.u)
    first = t <= t[0] + 2.0 + 1e-9
    end = t >= t[-1] - 2.0 - 1e-9
    th_a_pos = np.flatnonzero(x[:, 1] > 0)
    th_p_neg = np.flatnonzero(x[:, 0] < 0)
    return RunSummary(
        converged=conv,
        settle=settle,
        converged5=conv5,
        settle5=settle5,
        window=trajectory_flags(traj, hold, r_des),
        ths_min=float(np.min(sip[sel, 0])),
        ths_max=float(np.max(sip[sel, 0])),
        rs_min=float(np.min(sip[sel, 1])),
        rs_max=float(np.max(sip[sel, 1])),
        rs_mean=float(np.mean(sip[sel, 1])),
        tha_min=float(np.min(x[sel, 1])),
        tha_max=float(np.max(x[sel, 1])),
        thp_min=float(np.min(x[sel, 0])),
        thp_max=float(np.max(x[sel, 0])),
        rate_max=float(np.max(np.abs(x[sel, 2:]))),
        tha_turns=float(np.ptp(x[:, 1]) / _TWO_PI),
        helicopter=bool(np.ptp(x[:, 1]) > _TWO_PI),
        tau_peak=float(np.max(np.abs(u))),
        tau_first=float(np.max(np.abs(u[first]))),
        tau_last=float(np.max(np.abs(u[end]))),
        t_tha_pos=float(t[th_a_pos[0]]) if th_a_pos.size else math.nan,
        t_thp_neg=float(t[th_p_neg[0]]) if th_p_neg.size else math.nan,
        last=last,
    )


def mirror_check(
    params: AcrobotParams,
    ctrl: ComSip,
    n: int,
    velocity: Sequence[float],
    t_final: float,
    dt: float,
    hold: float,
    workers: int | None = None,
) -> tuple[int, int]:
    """States (of an ``n``² angle grid at ``velocity``) whose run from −x0 meets exactly the
    criteria of the run from x0, and the number of states."""
    from ..batch import simulate_many

    th = np.radians(np.linspace(-180.0, 180.0, n, endpoint=False))
    v = np.asarray(velocity, dtype=float)
    x0 = np.array([[a, b, v[0], v[1]] for a in th for b in th])
    flags = []
    for x in (x0, -x0):
        res = simulate_many(params, ctrl, x, t_final, dt, workers=workers)
        flags.append(
            tail_pass(params, ctrl, res.x_final, ~res.diverged, hold, dt, ctrl.r_des, workers)  # type: ignore[arg-type]  # r_des is a float after __post_init__
        )
    same = np.ones(x0.shape[0], dtype=bool)
    for name in (*CRITERIA, "spin", "diverged"):
        same &= flags[0][name] == flags[1][name]
    return int(same.sum()), int(x0.shape[0])


def sub_run(run: BasinRun, step: int, axis: Torus | tuple[float, float, int]) -> BasinRun | None:
    """Every ``step``-th grid point of an at-rest run, if they are exactly ``axis``'s points
    (:func:`acrobot.grids.axis_values`)."""
    want = axis_values(axis, "axis")
    have = np.asarray(run.ds["theta_p"].values)[::step]
    if have.shape != want.shape or not np.array_equal(have, want):
        return None
    sl = {"theta_p": slice(None, None, step), "theta_a": slice(None, None, step)}
    ds = run.ds.isel(**sl)
    tail = {k: v[:, ::step, ::step] for k, v in run.tail.items()}
    return BasinRun(ds=ds, tail=tail, label=run.label + "-sub")
