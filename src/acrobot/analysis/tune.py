r"""Controller design: a design set of initial states and a search over a family's parameters.

The paper leaves the "controller design problem" open (end of sec. III): choose the range of
initial joint states to design for, then the gains ``(Kpθ, Kdθ, Kpr, Kdr)`` of eq. (27)–(28)
that give the desired convergence over it. This module makes both steps explicit, for any
controller family of :data:`acrobot.controllers.registry.FAMILIES`:

- :func:`design_set`: the initial states, a grid, the whole torus, or a seeded uniform
  sample of a box.
- :func:`score`: what a design achieves on them; :attr:`Score.value` orders designs
  lexicographically, :attr:`Score.graded_value` adds the continuous companion
  (:func:`closeness`) that still ranks designs when none converges (section "Objective").
- :func:`evaluate`: one design through the batch engine (:func:`acrobot.batch.
  simulate_many`) under a torque limit, scored; :func:`evaluate_gains` for plain ComSip.
- :func:`tune_design`: an Optuna search (TPE or CMA-ES) that maximises that number, with the
  torque limit as a design constraint (saturation in the loop), resumable from an SQLite
  study and runnable in several processes; returns a :class:`TuneResult`.
  :func:`tune_gains` is the CoM-SIP gain search of the reproduction (lexicographic, TPE).

Objective
---------
Over the ``N`` design states, with ``k`` converged (:class:`~acrobot.criteria.
ConvergenceCriterion`), ``n = round(t_final / dt)`` steps per run, ``S`` the sum of the
settle times of the converged runs counted in steps, and ``τ`` the largest ``|τa|`` [N m] over
all runs::

    value = k/N − w1 · s − w2 · q,   s = S / (k n)  (mean settle / t_final; s = 1 if k = 0)
                                     q = τ / (τ + TORQUE_SCALE)    (in [0, 1), increasing)
    w1 = 1 / (2N),   w2 = w1 / (2 N n)

This is exactly lexicographic: more converged states first, then a lower mean settle time,
then a lower peak torque. Proof: two gain sets with different ``k`` differ by at least
``1/N`` in ``k/N`` while the penalties stay below ``w1 + w2 < 1/N``; with the same ``k``,
``s`` is a multiple of ``1/(k n)``, so two different mean settle times differ by at least
``w1/(k n) > w2 >= |w2 Δq|``. In floating point the torque term is resolved down to
differences in ``q`` of about ``1e-16 / w2`` (``2e-8`` for ``N = 49``, ``n = 20000``); the
ranking of the results (:attr:`Score.key`, :attr:`TuneResult.top`) uses the exact tuple
``(−k, mean settle, τ, trial number)`` and so never depends on that resolution.
TPE only ranks the values (its split into good and bad trials is by quantile), so their
scale is immaterial to the search.

That objective is flat when nothing converges (every trial scores ``−w1 − w2 q``), which is
what made the reproduction's first gain search blind. The **graded** objective (the default
of :func:`tune_design`) adds the closeness ``C`` of the rows that did not converge: per row,
the mean over samples every :data:`RECORD_EVERY_S` seconds of
``φ(x) = exp(−½ Σ_j (x̃_j/σ_j)²)`` (angles wrapped, ``σ`` = :data:`CLOSENESS_SCALE`), i.e.
a graded "time spent near upright"; ``C = 1`` when every row converged::

    graded value = k/N + (C − s)/(3N) − q/(12 N² n)

Ranking by :attr:`Score.graded_key` = ``(−k, s − C, τ)`` is exact; the value orders the
same way up to floating point: ``|C − s| < 1`` so one more converged row always wins.

Signs and samplers: a parameter on the "symlog" scale (the CoM-SIP gains, the kick) is one
continuous coordinate through zero, so TPE and CMA-ES both move across a sign change; the
sign pattern is a region of that coordinate, handled explicitly by ``ranges`` (a one-sided
range fixes a sign) rather than by a categorical parameter. CMA-ES starts at the reference
design's coordinates with ``σ0`` = :data:`CMAES_SIGMA0` (a factor of about 3).

Gain parametrisation
--------------------
Each gain is searched on one continuous "symmetric log" coordinate
``z = sign(K) log10(1 + |K| / K0)``, ``K0 = 1`` (in the gain's unit), uniform over
``[z(lo), z(hi)]`` of the gain's range ``(lo, hi)``. The signs are free (the paper's own
``Kdr`` is negative and nothing says which signs stabilise): a range across zero searches
both signs with equal weight on every decade of ``|K|`` above ``K0``, passing continuously
through zero so that TPE's kernels can move across a sign change; a one-sided range is
searched on a log-like scale too. Uniform sampling of ``K`` itself on ``(-2000, 2000)`` would
put 95 % of the samples at ``|K| > 100`` and almost never try small gains; a categorical sign
with a log-magnitude cannot represent zero or a range that is not symmetric.
The gains tried are rounded to :data:`SIGNIFICANT_DIGITS` significant digits, so that the
printed gains, passed to ``acrobot simulate --gains``, reproduce the scored runs exactly.

Reproducibility
---------------
The sampler is ``optuna.samplers.TPESampler`` (multivariate), re-created before every trial
with the seed ``SeedSequence([seed, worker, k])`` where ``k`` is the number of complete trials
in the study. TPE then depends only on the stored history and on the seed, never on the
state of a Python object, so in ONE process a study run with a budget of 5 and a study run
with a budget of 3 and then resumed to 5 contain the same trials, bit for bit (tested). Runs
in several processes (``processes > 1``) are not bit-reproducible: which trials are complete
when another one is sampled depends on timing. The batch engine itself is deterministic row
by row whatever its thread count.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..batch import simulate_many
from ..controllers import VARIANTS
from ..controllers import registry as _registry
from ..criteria import ConvergenceCriterion
from ..params import AcrobotParams

if TYPE_CHECKING:  # pragma: no cover
    import optuna

__all__ = [
    "GAIN_NAMES",
    "PAPER_GAINS",
    "DEFAULT_RANGE",
    "TORQUE_SCALE",
    "SIGNIFICANT_DIGITS",
    "TOP",
    "Score",
    "TuneResult",
    "design_set",
    "score",
    "evaluate_gains",
    "evaluate",
    "closeness",
    "tune_gains",
    "tune_design",
    "result_design",
    "SAMPLERS",
    "OBJECTIVES",
    "CLOSENESS_SCALE",
    "RECORD_EVERY_S",
    "to_search",
    "from_search",
]

#: Names of the four gains of eq. (27)–(28), in order, as Optuna parameter names.
GAIN_NAMES: tuple[str, str, str, str] = ("Kpt", "Kdt", "Kpr", "Kdr")
#: The paper's printed gains (Kpθ, Kdθ, Kpr, Kdr), sec. IV: the reference trial 0.
PAPER_GAINS: tuple[float, float, float, float] = (900.0, 900.0, 350.0, -900.0)
#: Default search range of every gain, in its own unit (N m/rad, N m s/rad, N/m, N s/m).
DEFAULT_RANGE: tuple[float, float] = (-2000.0, 2000.0)
#: Torque scale of the tie-breaking term ``q = τ / (τ + TORQUE_SCALE)`` [N m].
TORQUE_SCALE = 1000.0
#: Gains tried are rounded to this many significant digits.
SIGNIFICANT_DIGITS = 4
#: Rows of :attr:`TuneResult.top`.
TOP = 10
#: Random (startup) trials of TPE before it models the history, the reference included.
N_STARTUP = 10
#: Scale ``K0`` of the symmetric-log gain coordinate (unit of the gain).
_K0 = 1.0
#: Version of the objective and parametrisation, stored with a study.
_SCHEME = "symlog10(1+|K|/1), 4 significant digits; value = k/N - s/(2N) - q/(4N^2 n); v1"
_SCHEME_GRADED = "family search; value = k/N + (C - s)/(3N) - q/(12 N^2 n); v2"
#: Samplers of :func:`tune_design`.
SAMPLERS: tuple[str, ...] = ("tpe", "cmaes")
#: Objectives of :func:`tune_design` (module section "Objective").
OBJECTIVES: tuple[str, ...] = ("graded", "lexicographic")
#: ``σ`` of :func:`closeness` [rad, rad, rad/s, rad/s].
CLOSENESS_SCALE: tuple[float, float, float, float] = (
    math.radians(20.0),
    math.radians(20.0),
    2.0,
    2.0,
)
#: Initial step of CMA-ES in search coordinates (symlog/log10 units: 0.5 is a factor of
#: about 3 on a gain or a weight), so that it starts as a local search around the reference.
CMAES_SIGMA0 = 0.5
#: Sampling interval of the states that :func:`closeness` averages [s].
RECORD_EVERY_S = 0.05
#: Seconds SQLite waits for a lock held by another process.
_SQLITE_TIMEOUT = 60.0


# ----------------------------------------------------------------------------- design set
def _range(value: Sequence[float], what: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a pair (lo, hi), got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"{what} must be finite, got ({lo}, {hi})")
    if lo > hi:
        raise ValueError(f"{what}: lo must not exceed hi, got ({lo:g}, {hi:g})")
    return lo, hi


def design_set(
    kind: str = "grid",
    thp_deg: Sequence[float] = (-30.0, 30.0),
    tha_deg: Sequence[float] = (-30.0, 30.0),
    dthp: Sequence[float] = (0.0, 0.0),
    dtha: Sequence[float] = (0.0, 0.0),
    n: int = 7,
    seed: int = 0,
) -> np.ndarray:
    """Initial states to design the gains for.

    Parameters
    ----------
    kind : {"grid", "torus", "random"}
        ``"grid"``: ``n`` evenly spaced values (ends included) on every axis whose range has
        ``lo < hi``, all combinations, the other axes at their fixed value (default: an
        ``n x n`` grid of ``(θp, θa)`` at rest); rows ordered with θp slowest.
        ``"torus"``: the whole torus of ``(θp, θa)``, ``n x n`` points ``−180° + 360° k/n``
        (the end excluded: −180° and 180° are one angle), the rates at ``dthp[0]``,
        ``dtha[0]``; the angle ranges are ignored.
        ``"random"``: ``n`` states drawn uniformly from the box with
        ``numpy.random.default_rng(seed)``.
    thp_deg, tha_deg : (float, float)
        Ranges of the joint angles θp, θa [deg]; ``lo == hi`` fixes the value.
    dthp, dtha : (float, float)
        Ranges of the joint rates θ̇p, θ̇a [deg/s]; default at rest.
    n : int
        Points per varying axis (grid, at least 2) or number of states (random, at least 1).
    seed : int
        Seed of the random sample (unused by the grid).

    Returns
    -------
    ndarray, shape (N, 4)
        States (θp, θa, θ̇p, θ̇a) [rad, rad/s] (the convention of :mod:`acrobot.conventions`).

    Raises
    ------
    ValueError
        Unknown ``kind``, a range with ``lo > hi`` or not finite, ``n`` too small.
    """
    ranges = [
        _range(thp_deg, "thp range"),
        _range(tha_deg, "tha range"),
        _range(dthp, "dthp range"),
        _range(dtha, "dtha range"),
    ]
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise ValueError(f"n must be an integer, got {n!r}")
    if kind == "torus":
        from .almost_global import torus_states

        if n < 1:
            raise ValueError(f"a torus grid needs n >= 1 points per angle, got {n}")
        return torus_states(int(n), np.radians([ranges[2][0], ranges[3][0]]))
    if kind == "grid":
        if n < 2 and any(lo < hi for lo, hi in ranges):
            raise ValueError(f"a grid needs n >= 2 points per axis, got {n}")
        axes = [np.linspace(lo, hi, int(n)) if lo < hi else np.array([lo]) for lo, hi in ranges]
        mesh = np.meshgrid(*axes, indexing="ij")
        x_deg = np.stack([m.ravel() for m in mesh], axis=1)
    elif kind == "random":
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        if n < 1:
            raise ValueError(f"a random set needs n >= 1 states, got {n}")
        rng = np.random.default_rng(seed)
        lo = np.array([r[0] for r in ranges])
        hi = np.array([r[1] for r in ranges])
        x_deg = lo + (hi - lo) * rng.random((int(n), 4))
    else:
        raise ValueError(f"unknown design set kind {kind!r} (choose grid, torus or random)")
    return np.radians(x_deg)


# ------------------------------------------------------------------------------ objective
@dataclass(frozen=True)
class Score:
    """What one gain set achieves on a design set (see the module's "Objective").

    Attributes
    ----------
    n : int
        Number of design states N.
    converged : int
        Number k of them that converged.
    settle_steps : int
        Sum S of the settle times of the converged runs, in steps of ``dt``.
    steps : int
        Steps per run ``n = round(t_final / dt)``.
    mean_settle : float
        Mean settle time over the converged runs [s]; NaN if none converged.
    max_torque : float
        Largest ``|τa|`` over all runs [N m] (a diverged run counts its samples before it
        diverged); ``inf`` if unknown.
    diverged, helicopter : int
        Runs that diverged, runs whose elbow angle swept more than 2π.
    """

    n: int
    converged: int
    settle_steps: int
    steps: int
    mean_settle: float
    max_torque: float
    diverged: int = 0
    helicopter: int = 0
    closeness: float = 0.0

    @property
    def fraction(self) -> float:
        """Converged fraction k/N."""
        return self.converged / self.n

    @property
    def value(self) -> float:
        """The scalar objective (maximised): ``k/N − w1 s − w2 q``."""
        w1 = 1.0 / (2.0 * self.n)
        w2 = w1 / (2.0 * self.n * self.steps)
        s = 1.0 if self.converged == 0 else self.settle_steps / (self.converged * self.steps)
        tau = self.max_torque
        q = 1.0 if not math.isfinite(tau) else tau / (tau + TORQUE_SCALE)
        return self.fraction - w1 * s - w2 * q

    @property
    def graded_value(self) -> float:
        """The graded objective (maximised): ``k/N + (C − s)/(3N) − q/(12 N² n)``."""
        s = 1.0 if self.converged == 0 else self.settle_steps / (self.converged * self.steps)
        tau = self.max_torque
        q = 1.0 if not math.isfinite(tau) else tau / (tau + TORQUE_SCALE)
        return (
            self.fraction
            + (self.closeness - s) / (3.0 * self.n)
            - q / (12.0 * self.n**2 * self.steps)
        )

    @property
    def graded_key(self) -> tuple[int, float, float]:
        """Exact sort key of the graded objective (ascending is better): ``(−k, s − C, τ)``."""
        s = 1.0 if self.converged == 0 else self.settle_steps / (self.converged * self.steps)
        tau = self.max_torque if math.isfinite(self.max_torque) else math.inf
        return (-self.converged, s - self.closeness, tau)

    @property
    def key(self) -> tuple[int, float, float]:
        """Exact lexicographic sort key (ascending is better): ``(−k, mean settle, τ)``."""
        settle = math.inf if self.converged == 0 else self.settle_steps / self.converged
        tau = self.max_torque if math.isfinite(self.max_torque) else math.inf
        return (-self.converged, settle, tau)


def score(
    converged: np.ndarray,
    settle_time: np.ndarray,
    max_abs_torque: np.ndarray,
    t_final: float,
    dt: float,
    diverged: np.ndarray | None = None,
    helicopter: np.ndarray | None = None,
) -> Score:
    """Score per-row outcomes (as in a :class:`~acrobot.batch.BatchResult`).

    Parameters
    ----------
    converged : ndarray of bool, shape (N,)
    settle_time : ndarray, shape (N,)
        Settle time of each row [s] (a multiple of ``dt``; ignored where not converged).
    max_abs_torque : ndarray, shape (N,)
        Peak ``|τa|`` of each row [N m] (NaN entries are ignored).
    t_final, dt : float
        Duration and step of the runs [s].
    diverged, helicopter : ndarray of bool, shape (N,), optional
        Counted into the score for reporting; they do not enter the objective.

    Returns
    -------
    Score
    """
    conv = np.asarray(converged, dtype=bool)
    if conv.ndim != 1 or conv.size < 1:
        raise ValueError(f"converged must have shape (N,) with N >= 1, got {conv.shape}")
    settle = np.asarray(settle_time, dtype=float)
    tau = np.asarray(max_abs_torque, dtype=float)
    steps = int(round(t_final / dt))
    k = int(conv.sum())
    # settle times are sample times k dt: count them in whole steps, so S is exact
    settle_steps = int(np.rint(settle[conv] / dt).astype(np.int64).sum()) if k else 0
    finite = tau[np.isfinite(tau)]
    peak = float(finite.max()) if finite.size else math.inf
    return Score(
        n=int(conv.size),
        converged=k,
        settle_steps=settle_steps,
        steps=steps,
        mean_settle=settle_steps * dt / k if k else math.nan,
        max_torque=peak,
        diverged=0 if diverged is None else int(np.sum(diverged)),
        helicopter=0 if helicopter is None else int(np.sum(helicopter)),
    )


def closeness(x: np.ndarray, scale: Sequence[float] | None = None) -> np.ndarray:
    """Graded nearness of recorded states to upright, the continuous companion of the
    objective (module section "Objective"): per row, the mean over the samples of
    ``φ(x) = exp(−½ Σ_j (x̃_j / σ_j)²)``, angles wrapped.

    Parameters
    ----------
    x : ndarray, shape (N, K, 4)
        Recorded states of N rows [rad, rad/s]; NaN samples (after a divergence) count 0.
    scale : 4 floats, optional
        ``σ`` [rad, rad, rad/s, rad/s]; default :data:`CLOSENESS_SCALE`.

    Returns
    -------
    ndarray, shape (N,)
        In [0, 1]: 1 only for a row that sits exactly at upright at every sample.
    """
    sig = np.asarray(CLOSENESS_SCALE if scale is None else scale, dtype=float)
    x = np.asarray(x, dtype=float)
    w = x.copy()
    w[..., :2] = np.pi - np.mod(np.pi - w[..., :2], 2 * np.pi)
    phi = np.exp(-0.5 * np.sum((w / sig) ** 2, axis=-1))
    return np.where(np.isfinite(phi), phi, 0.0).mean(axis=-1)


def evaluate(
    family: str,
    params: AcrobotParams,
    values: Mapping[str, float] | Sequence[float] | None,
    x0s: np.ndarray,
    t_final: float = 20.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    torque_limit: float | None = None,
    options: Mapping[str, str] | None = None,
    workers: int | None = None,
    graded: bool = True,
    precision: str = "exact",
) -> Score:
    """Simulate a family's controller from every row of ``x0s`` and score it.

    Parameters
    ----------
    family : str
        A key of :data:`acrobot.controllers.registry.FAMILIES`.
    params : AcrobotParams
        Plant and controller model.
    values : mapping or vector, optional
        The family's parameters (:meth:`~acrobot.controllers.registry.Family.values`).
    x0s : ndarray, shape (N, 4)
        Design states [rad, rad/s].
    t_final, dt : float
        Duration and RK4 step [s].
    criterion : ConvergenceCriterion, optional
    torque_limit : float, optional
        Saturation in the loop [N m].
    options : dict, optional
        The family's options (e.g. ``{"variant": "consistent"}``).
    workers : int, optional
        Threads of the batch engine (default all).
    graded : bool
        Also record every :data:`RECORD_EVERY_S` seconds and compute :func:`closeness`.
    precision : {"exact", "fast"}
        The batch kernel (:func:`~acrobot.batch.simulate_many`): ``"fast"`` is the SIMD
        kernel (7-10x; outcomes agree except on chaotic rows, so a design found with it is
        verified with the exact kernel before it is reported).

    Returns
    -------
    Score
    """
    ctrl = _registry.family(family).build(params, values, **dict(options or {}))
    rec = max(1, int(round(RECORD_EVERY_S / dt))) if graded else None
    res = simulate_many(
        params,
        ctrl,
        x0s,
        t_final,
        dt=dt,
        criterion=criterion,
        workers=workers,
        torque_limit=torque_limit,
        record_every=rec,
        precision=precision,
    )
    sc = score(
        res.converged,
        res.settle_time,
        res.max_abs_torque,
        t_final,
        dt,
        diverged=res.diverged,
        helicopter=res.helicopter,
    )
    if graded:
        near = closeness(res.x)
        free = ~res.converged
        c = float(near[free].mean()) if free.any() else 1.0
        sc = dataclasses.replace(sc, closeness=c)
    return sc


def evaluate_gains(
    params: AcrobotParams,
    gains: Sequence[float],
    x0s: np.ndarray,
    t_final: float = 20.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    variant: str = "literal",
    workers: int | None = None,
) -> Score:
    """:func:`evaluate` of ``ComSip(params, gains, variant)``, without the graded part."""
    return evaluate(
        "comsip",
        params,
        tuple(gains),
        x0s,
        t_final,
        dt,
        criterion,
        options={"variant": variant},
        workers=workers,
        graded=False,
    )


# ------------------------------------------------------------------- gain parametrisation
def to_search(gain: float) -> float:
    """Symmetric-log search coordinate ``z = sign(K) log10(1 + |K|/K0)`` of a gain."""
    return math.copysign(math.log10(1.0 + abs(gain) / _K0), gain)


def from_search(z: float) -> float:
    """Inverse of :func:`to_search`, rounded to :data:`SIGNIFICANT_DIGITS` digits."""
    k = math.copysign(_K0 * (10.0 ** abs(z) - 1.0), z)
    return float(f"{k:.{SIGNIFICANT_DIGITS}g}")


def _check_ranges(ranges) -> tuple[tuple[float, float], ...]:
    if ranges is None:
        return (DEFAULT_RANGE,) * 4
    try:
        rs = [tuple(r) for r in ranges]
    except TypeError:
        raise ValueError(f"ranges must be 4 pairs (lo, hi), got {ranges!r}") from None
    if len(rs) != 4:
        raise ValueError(f"ranges must be 4 pairs (lo, hi), one per gain, got {len(rs)}")
    out = []
    for name, r in zip(GAIN_NAMES, rs, strict=True):
        lo, hi = _range(r, f"{name} range")
        if not lo < hi:
            raise ValueError(f"{name} range: lo must be below hi, got ({lo:g}, {hi:g})")
        out.append((lo, hi))
    return tuple(out)


# ---------------------------------------------------------------------------- the search
@dataclass
class TuneResult:
    """Outcome of :func:`tune_design` (and :func:`tune_gains`).

    Attributes
    ----------
    family : str
        The controller family searched.
    values : dict of str to float
        Best parameter values found (every parameter of the family; exact order of
        :attr:`Score.key`-like keys, ties to the earlier trial).
    gains : tuple of float
        The CoM-SIP gains ``(Kpθ, Kdθ, Kpr, Kdr)`` of the best trial, for the families that
        have them, else ``()``.
    fraction : float
        Its converged fraction.
    converged, n_states : int
        Its converged count k and the number of design states N.
    mean_settle : float
        Its mean settle time over the converged states [s] (NaN if none).
    max_torque : float
        Its largest ``|τa|`` over the design set [N m].
    value : float
        Its objective value.
    trial : int
        Its trial number.
    reference : dict or None
        Row (as in :attr:`top`) of the reference trial, if any.
    top : list of dict
        The best :data:`TOP` trials, best first: ``rank, trial``, one key per searched
        parameter, ``values, converged, n, fraction, closeness, mean_settle [s],
        max_torque [N m], diverged, helicopter, value, reference``.
    history : dict of str to ndarray
        All complete trials in trial order, arrays of shape (T,): ``trial`` (int),
        ``value``, ``fraction``, ``closeness``, ``best_fraction`` and ``best_value`` (of the
        best so far), ``reference`` (bool); ``vectors``, shape (T, P) (the family's full
        parameter vectors), and for CoM-SIP families ``gains``, shape (T, 4).
    n_trials : int
        Complete trials in the study.
    budget : int
        Requested number of complete trials.
    resumed_from : int
        Complete trials the study held before this call.
    study_name : str
    storage : str or None
        Storage URL, or None for an in-memory study.
    info : dict
        ``problem`` (what the study was made for), ``elapsed`` [s], ``processes``.
    """

    family: str
    values: dict[str, float]
    gains: tuple[float, ...]
    fraction: float
    converged: int
    n_states: int
    mean_settle: float
    max_torque: float
    value: float
    trial: int
    reference: dict[str, Any] | None
    top: list[dict[str, Any]]
    history: dict[str, np.ndarray]
    n_trials: int
    budget: int
    resumed_from: int
    study_name: str
    storage: str | None
    info: dict[str, Any] = field(default_factory=dict)


def result_design(
    result: TuneResult, params: AcrobotParams, design_set_info: Mapping[str, Any]
) -> Any:
    """The best design of ``result`` as an :class:`acrobot.design.Design`: its family,
    values, options, plant and torque limit, what it was found for (``design_set_info``, the
    run, the criterion, the search) and its scores on that design set."""
    from ..design import Design

    p = result.info["problem"]
    best = result.top[0]
    return Design(
        family=result.family,
        values=result.values,
        params=params,
        torque_limit=p["torque_limit"],
        options=p["options"],
        found_for={
            "design_set": dict(design_set_info),
            "t_final": p["t_final"],
            "dt": p["dt"],
            "criterion": p["criterion"],
            "search": f"acrobot tune: {p['sampler']} seed {p['seed']}, objective "
            f"{p['objective']}, {result.n_trials} trials ("
            + ("chosen on validation sets" if "selection" in result.info else "best")
            + f": trial {result.trial})",
            "searched": p["searched"],
            "ranges_z": p["ranges_z"],
            **({"selection": result.info["selection"]} if "selection" in result.info else {}),
        },
        scores={
            "converged": best["converged"],
            "n": best["n"],
            "fraction": best["fraction"],
            "closeness": best["closeness"],
            "mean_settle": best["mean_settle"],
            "max_torque": best["max_torque"],
            "diverged": best["diverged"],
            "helicopter": best["helicopter"],
        },
    )


def _import_optuna():
    try:
        import optuna
    except ImportError as e:  # pragma: no cover - optuna is in the venv
        raise ImportError("the gain search needs optuna: pip install 'acrobot[tune]'") from e
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def _make_sampler(seed: int, worker: int, n_startup: int, kind: str = "tpe", x0=None, widths=None,
                  sigma0: float = CMAES_SIGMA0):  # fmt: skip
    """A sampler re-created with a fresh seed before every trial (module docstring):
    ``kind`` ``"tpe"`` (multivariate TPE) or ``"cmaes"`` (CMA-ES started at ``x0``, the
    reference's search coordinates, with σ0 (default :data:`CMAES_SIGMA0`) search units on average:
    Optuna's CMA-ES works on the ranges scaled to [0, 1], so σ0 is divided by the mean width
    ``widths`` of the ranges; its state lives in the study, so a fresh sampler continues
    it)."""
    _import_optuna()
    import warnings

    from optuna.samplers import BaseSampler, CmaEsSampler, TPESampler
    from optuna.trial import TrialState

    def fresh(k: int):
        s = int(np.random.SeedSequence([seed, worker, k]).generate_state(1)[0])
        if kind == "tpe":
            return TPESampler(seed=s, n_startup_trials=n_startup, multivariate=True)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # experimental-feature warnings
            return CmaEsSampler(
                x0=x0,
                sigma0=sigma0 / float(np.mean(widths)) if widths else None,
                seed=s,
                n_startup_trials=n_startup,
                independent_sampler=TPESampler(seed=s, n_startup_trials=n_startup),
                warn_independent_sampling=False,
            )

    class _Reseeded(BaseSampler):
        def __init__(self) -> None:
            self._inner = fresh(0)

        def before_trial(self, study, trial) -> None:
            k = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
            self._inner = fresh(k)
            self._inner.before_trial(study, trial)

        def infer_relative_search_space(self, study, trial):
            return self._inner.infer_relative_search_space(study, trial)

        def sample_relative(self, study, trial, search_space):
            return self._inner.sample_relative(study, trial, search_space)

        def sample_independent(self, study, trial, param_name, param_distribution):
            return self._inner.sample_independent(study, trial, param_name, param_distribution)

        def after_trial(self, study, trial, state, values) -> None:
            self._inner.after_trial(study, trial, state, values)

        def reseed_rng(self) -> None:
            self._inner.reseed_rng()

    return _Reseeded()


def _open_study(storage, study_name: str, seed: int, worker: int, problem: dict[str, Any]):
    optuna = _import_optuna()
    if isinstance(storage, str):
        try:
            storage = optuna.storages.RDBStorage(
                storage, engine_kwargs={"connect_args": {"timeout": _SQLITE_TIMEOUT}}
            )
        except Exception as e:  # sqlalchemy errors: not a database, unreadable file, ...
            raise ValueError(f"cannot open the study storage: {e}") from e
    x0 = None
    if problem.get("reference") is not None:
        x0 = {n: z for n, z in zip(problem["searched"], problem["reference_z"], strict=True)}
    return optuna.create_study(
        storage=storage,
        study_name=study_name,
        direction="maximize",
        sampler=_make_sampler(
            seed,
            worker,
            problem["n_startup"],
            problem["sampler"],
            x0,
            [hi - lo for lo, hi in problem["ranges_z"]],
            problem.get("sigma0", CMAES_SIGMA0),
        ),
        load_if_exists=True,
    )


def _complete(study) -> list:
    from optuna.trial import TrialState

    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))


def _trial_values(problem: dict[str, Any], zs: Sequence[float], reference: bool) -> dict:
    """The full parameter values of a trial with search coordinates ``zs``."""
    fam = _registry.family(problem["family"])
    values = dict(problem["fixed"])
    if reference:
        values.update(problem["reference"])  # exact, not through the rounding
    else:
        for name, z in zip(problem["searched"], zs, strict=True):
            values[name] = fam.parameter(name).from_search(z, SIGNIFICANT_DIGITS)
    return values


def _run_trial(study, problem: dict[str, Any], params: AcrobotParams, x0s, crit, workers):
    """Ask one trial, evaluate it, tell its value. A Ctrl-C marks the trial failed."""
    from optuna.trial import TrialState

    trial = study.ask()
    try:
        zs = [
            trial.suggest_float(name, lo, hi)
            for name, (lo, hi) in zip(problem["searched"], problem["ranges_z"], strict=True)
        ]
        values = _trial_values(problem, zs, bool(trial.user_attrs.get("reference")))
        sc = evaluate(
            problem["family"],
            params,
            values,
            x0s,
            problem["t_final"],
            problem["dt"],
            crit,
            torque_limit=problem["torque_limit"],
            options=problem["options"],
            workers=workers,
            graded=problem["objective"] == "graded",
            precision=problem.get("precision", "exact"),
        )
    except BaseException:
        study.tell(trial, state=TrialState.FAIL)
        raise
    trial.set_user_attr("values", values)
    trial.set_user_attr("converged", sc.converged)
    trial.set_user_attr("n", sc.n)
    trial.set_user_attr("settle_steps", sc.settle_steps)
    trial.set_user_attr("steps", sc.steps)
    trial.set_user_attr("max_torque", sc.max_torque if math.isfinite(sc.max_torque) else None)
    trial.set_user_attr("diverged", sc.diverged)
    trial.set_user_attr("helicopter", sc.helicopter)
    trial.set_user_attr("closeness", sc.closeness)
    study.tell(trial, sc.graded_value if problem["objective"] == "graded" else sc.value)


def _worker(spec: dict[str, Any], quota: int) -> int:
    """Entry point of an extra process: run ``quota`` trials of the stored study."""
    study = _open_study(
        spec["storage"], spec["study_name"], spec["seed"], spec["worker"], spec["problem"]
    )
    for _ in range(quota):
        _run_trial(study, spec["problem"], spec["params"], spec["x0s"], spec["criterion"], 1)
    return quota


def _row(t, dt: float, problem: dict[str, Any]) -> dict[str, Any]:
    """A table row of a complete trial, with its exact sort key ``_key``."""
    a = t.user_attrs
    tau = math.inf if a.get("max_torque") is None else float(a["max_torque"])
    k = a["converged"]
    sc = Score(
        n=a["n"],
        converged=k,
        settle_steps=a["settle_steps"],
        steps=a["steps"],
        mean_settle=a["settle_steps"] * dt / k if k else math.nan,
        max_torque=tau,
        diverged=a["diverged"],
        helicopter=a["helicopter"],
        closeness=float(a.get("closeness", 0.0)),
    )
    values = {n: float(v) for n, v in a["values"].items()}
    graded = problem["objective"] == "graded"
    return {
        "trial": t.number,
        **{n: values[n] for n in problem["searched"]},
        "values": values,
        "converged": sc.converged,
        "n": sc.n,
        "fraction": sc.fraction,
        "closeness": sc.closeness,
        "mean_settle": sc.mean_settle,
        "max_torque": tau,
        "diverged": sc.diverged,
        "helicopter": sc.helicopter,
        "value": float(t.value),
        "reference": bool(a.get("reference", False)),
        "_key": (*(sc.graded_key if graded else sc.key), t.number),
    }


def _positive_int(v: Any, what: str) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
        raise ValueError(f"{what} must be a positive integer, got {v!r}")
    return int(v)


def tune_design(
    family: str,
    params: AcrobotParams,
    x0s: np.ndarray,
    budget: int,
    seed: int = 0,
    *,
    sampler: str = "tpe",
    torque_limit: float | None = None,
    options: Mapping[str, str] | None = None,
    search: Sequence[str] | None = None,
    ranges: Mapping[str, Sequence[float]] | None = None,
    fixed: Mapping[str, float] | None = None,
    reference: Mapping[str, float] | None | bool = True,
    objective: str = "graded",
    t_final: float = 20.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    storage: str | optuna.storages.BaseStorage | None = None,
    study_name: str = "acrobot-tune",
    processes: int = 1,
    progress: bool = False,
    n_startup: int | None = None,
    precision: str = "exact",
    sigma0: float = CMAES_SIGMA0,
) -> TuneResult:
    """Search a controller family's parameters that converge from most of a design set.

    Parameters
    ----------
    family : str
        A key of :data:`acrobot.controllers.registry.FAMILIES`.
    params : AcrobotParams
        Plant, and the model inside the controller.
    x0s : ndarray, shape (N, 4)
        Design states [rad, rad/s], e.g. from :func:`design_set`.
    budget : int
        Complete trials the study should hold at the end (a resumed study runs only the
        missing ones).
    seed : int
        Seed of the search (see "Reproducibility").
    sampler : {"tpe", "cmaes"}
        Optuna's multivariate TPE, or its CMA-ES (started at the reference).
    torque_limit : float, optional
        Saturation in the loop [N m], a design constraint: every run is clipped to it.
    options : dict, optional
        The family's options (e.g. ``{"variant": "consistent"}``), fixed for the search.
    search : sequence of str, optional
        Parameters varied; default those with ``searched=True``.
    ranges : dict of str to (lo, hi), optional
        Ranges replacing the parameters' default bounds on this plant.
    fixed : dict of str to float, optional
        Values of the parameters not searched (the rest at their defaults). A searched
        parameter listed here is the reference's value for it.
    reference : True, dict, or None
        The study's first trial: ``True`` for the family's defaults (with ``fixed``), a dict
        of values, None for none. Each searched value must lie in its range.
    objective : {"graded", "lexicographic"}
        ``"graded"`` (module "Objective": the converged fraction, then the closeness of the
        others, settle time and peak torque); ``"lexicographic"`` (fraction, settle, torque
        only: flat when nothing converges).
    t_final, dt : float
        Duration and RK4 step of every run [s]; ``t_final`` must exceed the criterion's hold.
    criterion : ConvergenceCriterion, optional
    storage : str or optuna storage, optional
        Where the study lives, e.g. ``"sqlite:///study.db"`` (resumable); default in memory.
    study_name : str
    processes : int
        Processes evaluating trials at once (the extra ones through ``storage``, which must
        then be a URL); more than 1 is not bit-reproducible.
    progress : bool
        Show a tqdm progress bar on stderr.
    n_startup : int, optional
        Random trials before the sampler models the history (the reference counts as one);
        default :data:`N_STARTUP` for TPE and 1 for CMA-ES (which starts at the reference
        and needs no random trials).
    precision : {"exact", "fast"}
        Batch kernel of the trials (:func:`evaluate`).
    sigma0 : float
        CMA-ES's initial step in search units (default :data:`CMAES_SIGMA0`, a factor of
        about 3); a smaller one refines a warm start locally (0.15: about 1.4x).

    Returns
    -------
    TuneResult

    Raises
    ------
    ValueError
        Bad arguments, a storage that cannot be opened, or a stored study made for a
        different problem.
    """
    t_start = time.perf_counter()
    fam = _registry.family(family)
    budget = _positive_int(budget, "budget")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    processes = _positive_int(processes, "processes")
    if processes > 1 and not isinstance(storage, str):
        raise ValueError(
            "several processes share their trials through a storage URL "
            "(e.g. sqlite:///study.db): give one"
        )
    if sampler not in SAMPLERS:
        raise ValueError(f"unknown sampler {sampler!r} (choose {' or '.join(SAMPLERS)})")
    if n_startup is None:
        n_startup = N_STARTUP if sampler == "tpe" else 1
    n_startup = _positive_int(n_startup, "n_startup")
    if objective not in OBJECTIVES:
        raise ValueError(f"unknown objective {objective!r} (choose {' or '.join(OBJECTIVES)})")
    if not isinstance(params, AcrobotParams):
        raise ValueError(f"params must be AcrobotParams, got {params!r}")
    opts = fam.check_options(dict(options or {}))
    x0s = np.array(x0s, dtype=np.float64)
    if x0s.ndim != 2 or x0s.shape[1] != 4 or x0s.shape[0] < 1 or not np.isfinite(x0s).all():
        raise ValueError(f"x0s must be finite numbers of shape (N, 4), got shape {x0s.shape}")
    crit = ConvergenceCriterion() if criterion is None else criterion
    if not isinstance(crit, ConvergenceCriterion):
        raise ValueError(f"criterion must be a ConvergenceCriterion, got {criterion!r}")
    t_final, dt = float(t_final), float(dt)
    if not (math.isfinite(dt) and dt > 0 and math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final and dt must be positive, got {t_final}, {dt}")
    if int(round(t_final / dt)) * dt < crit.hold + dt:
        raise ValueError(
            f"t_final = {t_final:g} s leaves no time to converge: it must exceed the "
            f"criterion's hold of {crit.hold:g} s"
        )
    if torque_limit is not None:
        torque_limit = float(torque_limit)
        if not torque_limit > 0:
            raise ValueError(f"torque limit must be positive, got {torque_limit}")
        if math.isinf(torque_limit):
            torque_limit = None
    names = tuple(p.name for p in fam.parameters if p.searched) if search is None else tuple(search)
    if not names:
        raise ValueError(f"{family}: nothing to search")
    for n in names:
        fam.parameter(n)
    if len(set(names)) != len(names):
        raise ValueError(f"{family}: a parameter is named twice in the search")
    ranges = dict(ranges or {})
    for n in ranges:
        if n not in names:
            raise ValueError(f"range given for {n!r}, which is not searched")
    base = fam.values(dict(fixed or {}), params)
    rng_z = []
    for n in names:
        p = fam.parameter(n)
        lo, hi = _range(ranges[n], f"{n} range") if n in ranges else p.bounds(params)
        if not lo < hi:
            raise ValueError(f"{n} range: lo must be below hi, got ({lo:g}, {hi:g})")
        rng_z.append((p.to_search(lo), p.to_search(hi)))
    ref: dict[str, float] | None
    if reference is True:
        ref = {n: base[n] for n in names}
    elif reference is None or reference is False:
        ref = None
    else:
        ref = {n: float(fam.values(dict(reference), params)[n]) for n in names}
    ref_z = None
    if ref is not None:
        ref_z = [fam.parameter(n).to_search(ref[n]) for n in names]
        out = [n for n, z, (lo, hi) in zip(names, ref_z, rng_z, strict=True) if not lo <= z <= hi]
        if out:
            raise ValueError(
                f"the reference values lie outside the search ranges of {', '.join(out)}: "
                "widen them or drop the reference"
            )
    problem = {
        "scheme": _SCHEME if objective == "lexicographic" else _SCHEME_GRADED,
        "family": family,
        "options": opts,
        "searched": list(names),
        "ranges_z": [list(r) for r in rng_z],
        "fixed": {n: v for n, v in base.items() if n not in names},
        "reference": ref,
        "reference_z": ref_z,
        "objective": objective,
        "sampler": sampler,
        "torque_limit": torque_limit,
        "params": [float(v) for v in params.plant_array()],
        "design_set": hashlib.sha256(np.ascontiguousarray(x0s, dtype="<f8").tobytes()).hexdigest(),
        "n_states": int(x0s.shape[0]),
        "t_final": t_final,
        "dt": dt,
        "criterion": [crit.angle_tol_deg, crit.rate_tol, crit.hold],
        "seed": int(seed),
        "n_startup": n_startup,
    }
    if precision not in ("exact", "fast"):
        raise ValueError(f"precision must be 'exact' or 'fast', got {precision!r}")
    if precision != "exact":  # stored only when not the default: older studies still match
        problem["precision"] = precision
    sigma0 = float(sigma0)
    if not (math.isfinite(sigma0) and sigma0 > 0):
        raise ValueError(f"sigma0 must be positive, got {sigma0}")
    if sigma0 != CMAES_SIGMA0:
        if sampler != "cmaes":
            raise ValueError("sigma0 is CMA-ES's initial step: it needs sampler='cmaes'")
        problem["sigma0"] = sigma0
    return _search(problem, params, x0s, crit, budget, storage, study_name, processes, progress,
                   t_start)  # fmt: skip


def _check_problem(study, problem: dict[str, Any], study_name: str) -> None:
    stored = study.user_attrs.get("problem")
    if stored is None:
        if study.get_trials(deepcopy=False):
            raise ValueError(f"study {study_name!r} holds trials not made by acrobot tune")
        study.set_user_attr("problem", problem)
    elif stored != problem:
        diff = next((k for k in problem if stored.get(k) != problem[k]), "scheme")
        old, new = stored.get(diff), problem.get(diff)
        if isinstance(old, dict) and isinstance(new, dict):  # name the option that differs
            diff = next((k for k in {**old, **new} if old.get(k) != new.get(k)), diff)
        raise ValueError(
            f"study {study_name!r} was made for another problem ({diff.replace('_', ' ')} "
            "differs): use another study file or study name"
        )


def _search(problem, params, x0s, crit, budget, storage, study_name, processes, progress,
            t_start) -> TuneResult:  # fmt: skip
    """Run the study of ``problem`` to ``budget`` complete trials; the result tables."""
    _import_optuna()  # a clear error without it; Optuna's logging silenced
    from optuna.trial import TrialState
    from tqdm import tqdm

    study = _open_study(storage, study_name, problem["seed"], 0, problem)
    _check_problem(study, problem, study_name)
    done = len(_complete(study))
    remaining = max(0, budget - done)
    if problem["reference"] is not None and remaining > 0:
        have_ref = any(t.user_attrs.get("reference") for t in _complete(study))
        waiting = study.get_trials(deepcopy=False, states=(TrialState.WAITING,))
        if not have_ref and not waiting:
            zs = dict(zip(problem["searched"], problem["reference_z"], strict=True))
            study.enqueue_trial(zs, user_attrs={"reference": True})

    n_proc = max(1, min(processes, remaining))
    quotas = [remaining // n_proc + (i < remaining % n_proc) for i in range(n_proc)]
    bar = tqdm(
        total=budget,
        initial=min(done, budget),
        disable=not progress,
        desc="tune",
        unit="trial",
        file=sys.stderr,
        dynamic_ncols=True,
    )
    futures = []
    pool = None
    try:
        if n_proc > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            # spawn, not fork: the parent may already run numba's thread pool
            pool = ProcessPoolExecutor(n_proc - 1, mp_context=multiprocessing.get_context("spawn"))
            for w in range(1, n_proc):
                spec = {
                    "storage": storage,
                    "study_name": study_name,
                    "seed": problem["seed"],
                    "worker": w,
                    "problem": problem,
                    "params": params,
                    "x0s": x0s,
                    "criterion": crit,
                }
                futures.append(pool.submit(_worker, spec, quotas[w]))
        workers = None if n_proc == 1 else 1
        for _ in range(quotas[0]):
            _run_trial(study, problem, params, x0s, crit, workers)
            bar.n = min(len(_complete(study)), budget)
            bar.refresh()
        for f in futures:
            f.result()
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        bar.n = min(len(_complete(study)), budget)
        bar.close()
    return _result(study, problem, budget, done, storage, study_name, n_proc, t_start)


def _result(study, problem, budget, done, storage, study_name, n_proc, t_start) -> TuneResult:
    """The :class:`TuneResult` of a finished study."""
    dt = problem["dt"]
    fam = _registry.family(problem["family"])
    rows = [_row(t, dt, problem) for t in sorted(_complete(study), key=lambda t: t.number)]
    ranked = sorted(rows, key=lambda r: r["_key"])
    for i, r in enumerate(ranked):
        r["rank"] = i + 1
    best = ranked[0]
    best_idx: list[int] = []
    for i, r in enumerate(rows):
        if not best_idx or r["_key"] < rows[best_idx[-1]]["_key"]:
            best_idx.append(i)
        else:
            best_idx.append(best_idx[-1])
    gain_names = [n for n in GAIN_NAMES if n in fam.names]
    history = {
        "trial": np.array([r["trial"] for r in rows], dtype=np.int64),
        "value": np.array([r["value"] for r in rows]),
        "fraction": np.array([r["fraction"] for r in rows]),
        "closeness": np.array([r["closeness"] for r in rows]),
        "vectors": np.array([[r["values"][n] for n in fam.names] for r in rows], dtype=float),
        "best_fraction": np.array([rows[j]["fraction"] for j in best_idx]),
        "best_value": np.array([rows[j]["value"] for j in best_idx]),
        "reference": np.array([r["reference"] for r in rows], dtype=bool),
    }
    if len(gain_names) == 4:
        history["gains"] = np.array(
            [[r["values"][n] for n in gain_names] for r in rows], dtype=float
        ).reshape(-1, 4)
        for r in rows:
            r["gains"] = tuple(r["values"][n] for n in gain_names)

    def public(r: dict[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in r.items() if not k.startswith("_")}

    ref = next((public(r) for r in ranked if r["reference"]), None)
    return TuneResult(
        family=problem["family"],
        values=dict(best["values"]),
        gains=tuple(best.get("gains", ())),
        fraction=best["fraction"],
        converged=best["converged"],
        n_states=best["n"],
        mean_settle=best["mean_settle"],
        max_torque=best["max_torque"],
        value=best["value"],
        trial=best["trial"],
        reference=ref,
        top=[public(r) for r in ranked[:TOP]],
        history=history,
        n_trials=len(rows),
        budget=budget,
        resumed_from=done,
        study_name=study_name,
        storage=storage if isinstance(storage, str) or storage is None else repr(storage),
        info={
            "problem": problem,
            "elapsed": time.perf_counter() - t_start,
            "processes": n_proc,
        },
    )


def tune_gains(
    params: AcrobotParams,
    x0s: np.ndarray,
    budget: int,
    seed: int = 0,
    variant: str = "literal",
    ranges: Sequence[Sequence[float]] | None = None,
    t_final: float = 20.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    storage: str | optuna.storages.BaseStorage | None = None,
    study_name: str = "acrobot-tune",
    processes: int = 1,
    progress: bool = False,
    reference: Sequence[float] | None = PAPER_GAINS,
    n_startup: int = N_STARTUP,
) -> TuneResult:
    """The CoM-SIP gains of the plain ``comsip`` family by TPE with the lexicographic
    objective: :func:`tune_design` as it was before families (same trials, same study
    contents), kept for the reproduction and its tests.

    Parameters are those of :func:`tune_design`, with ``ranges`` four pairs (one per gain,
    default :data:`DEFAULT_RANGE`), ``variant`` the ComSip variant and ``reference`` four
    gains (default :data:`PAPER_GAINS`) or None.
    """
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r} (choose {' or '.join(sorted(VARIANTS))})")
    rs = _check_ranges(ranges)
    ref = None
    if reference is not None:
        g = tuple(float(v) for v in reference)
        if len(g) != 4 or not all(math.isfinite(v) for v in g):
            raise ValueError(f"reference must be 4 finite gains, got {reference!r}")
        ref = dict(zip(GAIN_NAMES, g, strict=True))
    return tune_design(
        "comsip",
        params,
        x0s,
        budget,
        seed,
        sampler="tpe",
        options={"variant": variant},
        search=GAIN_NAMES,
        ranges=dict(zip(GAIN_NAMES, rs, strict=True)),
        reference=ref,
        objective="lexicographic",
        t_final=t_final,
        dt=dt,
        criterion=criterion,
        storage=storage,
        study_name=study_name,
        processes=processes,
        progress=progress,
        n_startup=n_startup,
    )
