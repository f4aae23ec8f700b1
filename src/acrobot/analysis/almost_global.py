r"""What a design achieves over the whole state space: maps, failure kinds, torque, MuJoCo.

The target of almost-global balance is every initial state except a set of measure zero
(Sontag; Bhat and Bernstein 2000: no continuous feedback makes upright globally stable on the
torus, so some equilibria and their separatrices must remain). :func:`verify_design` measures
a design on the sets that the almost-global-balance issue names:

- the ``n × n`` torus of ``(θp, θa)`` at rest (``−180° + 360° k/n``, end excluded);
- velocity slices: the same torus with ``(θ̇p, θ̇a)`` fixed, e.g. (1, 0), (3, 0), (0, 1),
  (0, 3) rad/s;
- random 4-D states: angles uniform on the torus, rates uniform in ``[−r, r]``;

and reports per set the converged fraction, settle times (median, p90), the peak torque, and
**every failing state by kind** (:func:`failure_kind`):

- ``diverged``: the state became non-finite or a rate ran away;
- ``not settled``: the final state is inside the criterion's box (or its rates are small
  and the angles within 10° of upright) but the box has not been held for ``hold`` s: it
  was still arriving when the run ended;
- ``equilibrium``: the last ``hold`` seconds are at rest away from upright (rates below the
  criterion's rate bound at every recorded sample): the closed loop sits at another
  equilibrium (e.g. hanging straight, or a "hunched" posture);
- ``limit cycle``: anything else, the state keeps moving (a periodic or chaotic motion that
  did not reach the catch region within the run).

:func:`mujoco_agreement` replays states under MuJoCo's integrator and compares outcomes.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..batch import simulate_many
from ..controllers.base import Controller
from ..criteria import ConvergenceCriterion
from ..params import AcrobotParams
from ..records import Record

__all__ = [
    "FAILURE_KINDS",
    "SetResult",
    "torus_states",
    "random_states",
    "failure_kind",
    "evaluate_set",
    "verify_design",
    "spot_check",
    "mujoco_agreement",
    "MujocoAgreement",
]

#: The kinds of failure :func:`failure_kind` assigns, in report order.
FAILURE_KINDS: tuple[str, ...] = ("diverged", "not settled", "equilibrium", "limit cycle")
#: Sampling interval of the recorded tail used to classify failures [s].
_RECORD_S = 0.05
_NEAR_DEG = 10.0


#: Rates (θ̇p, θ̇a) of the four velocity slices of a verification [rad/s].
SLICE_RATES: tuple[tuple[float, float], ...] = ((1.0, 0.0), (3.0, 0.0), (0.0, 1.0), (0.0, 3.0))


def torus_states(n: int, rates: Sequence[float] | np.ndarray = (0.0, 0.0)) -> np.ndarray:
    """The ``n × n`` torus of ``(θp, θa)`` at ``−180° + 360° k/n`` (θp slowest, computed in
    degrees and converted, so that every design set and verification of the project has the
    same states bit for bit) with the given rates [rad/s]; shape (n², 4).

    The basin maps' :func:`acrobot.grids.torus` axis (``linspace(..., endpoint=False)``) is
    the same angles but not always the same bits: the two roundings differ in the last bit
    for some ``n`` (10 of the 73 angles at ``n = 73``; none at 24, 36 or 37)."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    ang = np.radians(-180.0 + 360.0 * np.arange(n) / n)
    tp, ta = np.meshgrid(ang, ang, indexing="ij")
    x = np.zeros((n * n, 4))
    x[:, 0], x[:, 1] = tp.ravel(), ta.ravel()
    x[:, 2], x[:, 3] = float(rates[0]), float(rates[1])
    return x


def random_states(n: int, rate_max: float = 3.0, seed: int = 0) -> np.ndarray:
    """``n`` states: angles uniform in [−π, π), rates uniform in [−rate_max, rate_max]
    [rad/s]; seeded (``numpy.random.default_rng(seed)``); shape (n, 4)."""
    rng = np.random.default_rng(seed)
    x = np.empty((n, 4))
    x[:, :2] = rng.uniform(-math.pi, math.pi, (n, 2))
    x[:, 2:] = rng.uniform(-rate_max, rate_max, (n, 2))
    return x


def failure_kind(
    converged: np.ndarray,
    diverged: np.ndarray,
    x_final: np.ndarray,
    tail: np.ndarray,
    criterion: ConvergenceCriterion,
) -> np.ndarray:
    """The kind of each row (module docstring): ``""`` for a converged row, else one of
    :data:`FAILURE_KINDS`.

    Parameters
    ----------
    converged, diverged : ndarray of bool, shape (N,)
    x_final : ndarray, shape (N, 4)
    tail : ndarray, shape (N, K, 4)
        Recorded states over the last ``hold`` seconds.
    criterion : ConvergenceCriterion

    Returns
    -------
    ndarray of str, shape (N,)
    """
    n = len(converged)
    kind = np.full(n, "", dtype=object)
    wrapped = np.pi - np.mod(np.pi - x_final[:, :2], 2 * np.pi)
    slow = np.all(np.abs(x_final[:, 2:]) < 10 * criterion.rate_tol, axis=1)
    near = np.all(np.abs(wrapped) < math.radians(_NEAR_DEG), axis=1) & slow
    at_rest = np.all(np.nan_to_num(np.abs(tail[..., 2:]), nan=np.inf) < criterion.rate_tol,
                     axis=(1, 2))  # fmt: skip
    for i in range(n):
        if converged[i]:
            continue
        if diverged[i]:
            kind[i] = "diverged"
        elif criterion.inside(x_final[i]) or near[i]:
            kind[i] = "not settled"
        elif at_rest[i]:
            kind[i] = "equilibrium"
        else:
            kind[i] = "limit cycle"
    return kind.astype(str)


@dataclass(repr=False)
class SetResult(Record):
    """What a design achieved on one set of initial states.

    Attributes
    ----------
    name : str
        The set, e.g. ``"torus 73² at rest"``.
    x0s : ndarray, shape (N, 4)
        The initial states [rad, rad/s].
    converged : ndarray of bool, shape (N,)
    settle_time : ndarray, shape (N,)
        [s], NaN where not converged.
    max_abs_torque : ndarray, shape (N,)
        [N m].
    kind : ndarray of str, shape (N,)
        Failure kind (``""`` when converged).
    helicopter : ndarray of bool, shape (N,), optional
        Whether the elbow's range ``max θa − min θa`` exceeded 2π (a helicopter phase).
    theta_a_range : ndarray, shape (N,), optional
        The elbow's range ``max θa − min θa`` [rad].
    """

    name: str
    x0s: np.ndarray
    converged: np.ndarray
    settle_time: np.ndarray
    max_abs_torque: np.ndarray
    kind: np.ndarray
    helicopter: np.ndarray | None = None
    theta_a_range: np.ndarray | None = None

    #: The arrays of :meth:`arrays` (per-row outcomes, the names of the committed files:
    #: ``docs/reproduction/planning/data/*.npz``, where ``kind`` is written ``kinds``).
    ARRAYS = ("converged", "helicopter", "theta_a_range", "settle_time", "max_abs_torque",
              "kinds")  # fmt: skip

    def arrays(self) -> dict[str, np.ndarray]:
        """Every row's outcome by the names of :data:`ARRAYS` (for an NPZ file; the states
        ``x0s`` are not included: they are the set's, e.g. :func:`torus_states`)."""
        if self.helicopter is None or self.theta_a_range is None:
            raise ValueError(f"{self.name}: no elbow range recorded (evaluate_set records it)")
        return {"converged": self.converged, "helicopter": self.helicopter,
                "theta_a_range": self.theta_a_range, "settle_time": self.settle_time,
                "max_abs_torque": self.max_abs_torque, "kinds": self.kind.astype(str)}  # fmt: skip

    @classmethod
    def from_arrays(cls, name: str, x0s: np.ndarray, arrays) -> SetResult:
        """The inverse of :meth:`arrays`: a set's result from its per-row outcomes (a mapping
        with the keys of :data:`ARRAYS`, e.g. an open NPZ file) and its states (N, 4)."""
        a = {k: np.asarray(arrays[k]) for k in cls.ARRAYS}
        x0s = np.asarray(x0s, dtype=float)
        if x0s.shape != (len(a["converged"]), 4):
            raise ValueError(f"{name}: {len(a['converged'])} outcomes for states of shape "
                             f"{x0s.shape}")  # fmt: skip
        return cls(name, x0s, a["converged"].astype(bool), a["settle_time"],
                   a["max_abs_torque"], a["kinds"].astype(str), a["helicopter"].astype(bool),
                   a["theta_a_range"])  # fmt: skip

    def travel(self) -> dict[str, Any]:
        """Converged without a helicopter phase (fraction), and the elbow's range of the
        converged runs, median and p90 [rad] (NaN when none converged)."""
        if self.helicopter is None or self.theta_a_range is None:
            raise ValueError(f"{self.name}: no elbow range recorded (evaluate_set records it)")
        c = self.converged
        span = self.theta_a_range[c]
        return {
            "no_helicopter": float(np.mean(c & ~self.helicopter)),
            "range_median": float(np.median(span)) if span.size else math.nan,
            "range_p90": float(np.percentile(span, 90)) if span.size else math.nan,
        }

    @property
    def fraction(self) -> float:
        """Converged fraction."""
        return float(np.mean(self.converged))

    def row(self) -> dict[str, Any]:
        """Fraction, settle median and p90 [s], peak torque [N m], failures per kind: one
        row of :meth:`Verification.rows`."""
        st = self.settle_time[self.converged]
        return {
            "set": self.name,
            "n": int(self.converged.size),
            "fraction": self.fraction,
            "settle_median": float(np.median(st)) if st.size else math.nan,
            "settle_p90": float(np.percentile(st, 90)) if st.size else math.nan,
            "peak_torque": float(np.nanmax(self.max_abs_torque)),
            **{k: int(np.sum(self.kind == k)) for k in FAILURE_KINDS},
        }

    def _summary_lines(self) -> list[str]:
        r = self.row()
        fails = ", ".join(f"{k} {r[k]}" for k in FAILURE_KINDS if r[k])
        return [
            f"{r['set']}: converged {int(self.converged.sum())}/{r['n']} ({r['fraction']:.1%})",
            f"settle median {r['settle_median']:.3g} s, p90 {r['settle_p90']:.3g} s; peak |τa| "
            f"{r['peak_torque']:.4g} N m",
            f"failures: {fails or 'none'}",
        ]

    def _table_rows(self) -> tuple[list[str], list[list[Any]]]:
        r = self.row()
        return list(r), [list(r.values())]

    def failures(self) -> list[dict[str, Any]]:
        """Every failing initial state with its kind (angles in degrees, rates in rad/s)."""
        out = []
        for i in np.flatnonzero(~self.converged):
            x = self.x0s[i]
            out.append({
                "thp_deg": float(np.degrees(x[0])),
                "tha_deg": float(np.degrees(x[1])),
                "dthp": float(x[2]),
                "dtha": float(x[3]),
                "kind": str(self.kind[i]),
            })  # fmt: skip
        return out


def evaluate_set(
    name: str,
    params: AcrobotParams,
    controller: Controller | None,
    x0s: np.ndarray,
    t_final: float = 30.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    torque_limit: float | None = None,
    block: int = 4096,
    precision: str = "exact",
    stop: Any = None,
) -> SetResult:
    """Run ``controller`` from every row of ``x0s`` (N, 4) [rad, rad/s] and classify the
    failures.

    The recorded tail (every 50 ms over the last ``hold`` s) is kept only for the block
    being run, so memory stays bounded. ``precision`` and ``stop`` are those of
    :func:`~acrobot.batch.simulate_many`: ``"fast"`` runs the SIMD kernel, and a
    :class:`~acrobot.batch.StopCertificate` (:func:`acrobot.analysis.roa.stop_certificate`)
    stops the rows that enter its certified region with the outcome and settle time of the
    full run (a stopped row has converged: its tail is not needed).
    """
    crit = ConvergenceCriterion() if criterion is None else criterion
    rec = max(1, int(round(_RECORD_S / dt)))
    n_tail = max(1, int(round(crit.hold / (rec * dt))))
    parts = []
    for s in range(0, len(x0s), block):
        r = simulate_many(params, controller, x0s[s : s + block], t_final, dt=dt,
                          criterion=crit, torque_limit=torque_limit, record_every=rec,
                          precision=precision, stop=stop)  # fmt: skip
        assert r.x is not None  # recorded (record_every above)
        kind = failure_kind(r.converged, r.diverged, r.x_final, r.x[:, -n_tail:], crit)
        parts.append((r.converged, r.settle_time, r.max_abs_torque, kind, r.helicopter,
                      r.theta_a_range))  # fmt: skip
    return SetResult(name, np.asarray(x0s, dtype=float),
                     *(np.concatenate([p[k] for p in parts]) for k in range(6)))  # fmt: skip


@dataclass(repr=False)
class Verification(Record):
    """Outcome of :func:`verify_design`: one :class:`SetResult` per set, and the settings."""

    sets: list[SetResult]
    info: dict[str, Any] = field(default_factory=dict)

    def rows(self) -> list[dict[str, Any]]:
        """:meth:`SetResult.row` of every set."""
        return [s.row() for s in self.sets]

    def _summary_lines(self) -> list[str]:
        return [f"{s.name}: {s.fraction:.1%} of {s.converged.size}" for s in self.sets]

    def _table_rows(self) -> tuple[list[str], list[list[Any]]]:
        rows = self.rows()
        head = list(rows[0]) if rows else ["set"]
        return head, [list(r.values()) for r in rows]


def verify_design(
    params: AcrobotParams,
    controller: Controller | None,
    *,
    torque_limit: float | None = None,
    n_torus: int = 73,
    rates: Sequence[tuple[float, float]] = SLICE_RATES,
    n_slice: int | None = None,
    n_random: int = 2000,
    rate_max: float = 3.0,
    seed: int = 0,
    t_final: float = 30.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    precision: str = "exact",
    stop: Any = None,
    torus_precision: str | None = None,
) -> Verification:
    """A design on the torus at rest, the velocity slices and random 4-D states.

    Parameters
    ----------
    params : AcrobotParams
    controller : Controller
        E.g. :attr:`acrobot.design.Design.controller`.
    torque_limit : float, optional
        [N m]; the run-wide clip (a saturated controller clips itself as well).
    n_torus, n_slice : int
        Points per angle of the torus at rest and of each slice (``n_slice`` defaults to
        ``n_torus``).
    rates : sequence of (θ̇p, θ̇a)
        Rates of the velocity slices [rad/s] (the name of the velocity pairs everywhere:
        ``basin_map(rates=...)``, ``compare_grid(rates=...)``).
    n_random, rate_max, seed : int, float, int
        The random 4-D set.
    t_final, dt : float
        [s].
    criterion : ConvergenceCriterion, optional
    precision : {"exact", "fast"}
    stop : StopCertificate, optional
        The kernel and early stopping (:func:`evaluate_set`).
    torus_precision : {"exact", "fast"}, optional
        The kernel of the torus at rest alone (default: ``precision``; early stopping only
        on the fast one), e.g. the exact kernel for the headline set and the SIMD kernel with
        early stopping for the others.

    Returns
    -------
    Verification
    """
    n_slice = n_torus if n_slice is None else n_slice
    kw: dict[str, Any] = dict(t_final=t_final, dt=dt, criterion=criterion,
                              torque_limit=torque_limit, precision=precision,
                              stop=stop)  # fmt: skip
    tp = precision if torus_precision is None else torus_precision
    kw_torus: dict[str, Any] = dict(kw, precision=tp, stop=stop if tp == "fast" else None)
    sets = [evaluate_set(f"torus {n_torus}² at rest", params, controller,
                         torus_states(n_torus), **kw_torus)]  # fmt: skip
    for rp, ra in rates:
        name = f"slice {n_slice}², (θ̇p, θ̇a) = ({rp:g}, {ra:g}) rad/s"
        x0 = torus_states(n_slice, (rp, ra))
        sets.append(evaluate_set(name, params, controller, x0, **kw))
    if n_random:
        name = f"random 4-D ({n_random}, |θ̇| ≤ {rate_max:g} rad/s)"
        x0 = random_states(n_random, rate_max, seed)
        sets.append(evaluate_set(name, params, controller, x0, **kw))
    return Verification(sets, {"n_torus": n_torus, "n_slice": n_slice, "n_random": n_random,
                               "rate_max": rate_max, "seed": seed, "t_final": t_final,
                               "dt": dt, "torque_limit": torque_limit,
                               "precision": precision, "torus_precision": tp,
                               "stopped": stop is not None})  # fmt: skip


def spot_check(
    params: AcrobotParams,
    controller: Controller | None,
    sets: Sequence[SetResult],
    n: int,
    *,
    seed: int = 0,
    t_final: float = 30.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    torque_limit: float | None = None,
) -> tuple[int, int]:
    """Rerun ``n`` rows drawn (seeded, without replacement) from the states of ``sets`` on
    the exact kernel, without early stopping, and compare each row's outcome (converged, and
    the failure's kind).

    Returns
    -------
    (int, int)
        Rows whose outcome is identical, rows checked.
    """
    x0 = np.concatenate([s.x0s for s in sets])
    conv = np.concatenate([s.converged for s in sets])
    kind = np.concatenate([s.kind for s in sets])
    if len(x0) == 0 or n <= 0:
        return 0, 0
    pick = np.sort(np.random.default_rng(seed).choice(len(x0), min(n, len(x0)), replace=False))
    exact = evaluate_set("spot check", params, controller, x0[pick], t_final, dt,
                         criterion=criterion, torque_limit=torque_limit)  # fmt: skip
    same = (exact.converged == conv[pick]) & (exact.kind == kind[pick])
    return int(same.sum()), int(pick.size)


@dataclass(frozen=True, repr=False)
class MujocoAgreement(Record):
    """Outcomes in this package's RK4 and under MuJoCo (:func:`mujoco_agreement`).

    Attributes
    ----------
    ours, mujoco : ndarray of bool, shape (N,)
        Converged per row.
    agree : float
        Fraction of rows with the same outcome.
    disagree : ndarray of int
        Rows with different outcomes.
    """

    ours: np.ndarray
    mujoco: np.ndarray
    agree: float
    disagree: np.ndarray


#: Rows below which :func:`mujoco_agreement` runs MuJoCo in its own process only.
_MUJOCO_ROWS_PER_PROCESS = 32


def _mujoco_converged(x0s: np.ndarray, args: tuple) -> np.ndarray:
    """Whether each row of ``x0s`` converges under MuJoCo (``args``: params, controller,
    t_final, dt, torque_limit, criterion); module level, so a process pool can run it."""
    from ..mujoco import simulate as mj_simulate

    params, controller, t_final, dt, torque_limit, crit = args
    out = np.zeros(len(x0s), dtype=bool)
    for i, x in enumerate(x0s):
        tr = mj_simulate(params, controller, x, t_final, dt=dt, torque_limit=torque_limit)
        out[i] = crit.evaluate(tr.t, tr.x)[0]
    return out


def mujoco_agreement(
    params: AcrobotParams,
    controller: Controller | None,
    x0s: np.ndarray,
    *,
    t_final: float = 30.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    torque_limit: float | None = None,
) -> MujocoAgreement:
    """Outcome (converged or not) of each row of ``x0s`` (N, 4) in this package's RK4 and under
    MuJoCo's integrator (:func:`acrobot.mujoco.simulate`, same step and hold); the MuJoCo rows
    in one process per core when there are many (each row alone: the same outcome)."""
    crit = ConvergenceCriterion() if criterion is None else criterion
    ours = simulate_many(params, controller, x0s, t_final, dt=dt, criterion=crit,
                         torque_limit=torque_limit).converged  # fmt: skip
    x0s = np.asarray(x0s, dtype=float)
    args = (params, controller, t_final, dt, torque_limit, crit)
    workers = min(os.cpu_count() or 1, len(x0s) // _MUJOCO_ROWS_PER_PROCESS)
    if workers > 1:  # MuJoCo steps one row at a time in Python: a process per core
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        parts = np.array_split(x0s, workers)
        ctx = multiprocessing.get_context("spawn")  # no fork of numba's worker threads
        with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
            theirs = np.concatenate(list(pool.map(_mujoco_converged, parts, [args] * workers)))
    else:
        theirs = _mujoco_converged(x0s, args)
    agree = ours == theirs
    return MujocoAgreement(ours=ours, mujoco=theirs, agree=float(agree.mean()),
                           disagree=np.flatnonzero(~agree))  # fmt: skip
