"""The design set, the score of a design on it and the objective (the package docstring's
"Objective"): :func:`design_set`, :class:`Score`, :func:`score`, :func:`closeness`,
:func:`evaluate`, and the search's constants."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...batch import simulate_many
from ...controllers import registry as _registry
from ...criteria import ConvergenceCriterion
from ...integrate import steps
from ...params import AcrobotParams
from ...records import Record

if TYPE_CHECKING:  # pragma: no cover
    pass


#: Names of the four gains of eq. (27)–(28), in order, as Optuna parameter names.
GAIN_NAMES: tuple[str, str, str, str] = ("Kpt", "Kdt", "Kpr", "Kdr")
#: The paper's printed gains (Kpθ, Kdθ, Kpr, Kdr), sec. IV: the reference trial 0.
PAPER_GAINS: tuple[float, float, float, float] = (900.0, 900.0, 350.0, -900.0)
#: Torque scale of the tie-breaking term ``q = τ / (τ + TORQUE_SCALE)`` [N m].
TORQUE_SCALE = 1000.0
#: ``σ`` of :func:`closeness` [rad, rad, rad/s, rad/s].
CLOSENESS_SCALE: tuple[float, float, float, float] = (
    math.radians(20.0),
    math.radians(20.0),
    2.0,
    2.0,
)
#: Sampling interval of the states that :func:`closeness` averages [s].
RECORD_EVERY_S = 0.05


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
    dthp_deg: Sequence[float] = (0.0, 0.0),
    dtha_deg: Sequence[float] = (0.0, 0.0),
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
        (the end excluded: −180° and 180° are one angle), the rates at ``dthp_deg[0]``,
        ``dtha_deg[0]``; the angle ranges are ignored.
        ``"random"``: ``n`` states drawn uniformly from the box with
        ``numpy.random.default_rng(seed)``.
    thp_deg, tha_deg : (float, float)
        Ranges of the joint angles θp, θa [deg]; ``lo == hi`` fixes the value.
    dthp_deg, dtha_deg : (float, float)
        Ranges of the joint rates θ̇p, θ̇a [deg/s] (degrees, as the names say: the set is
        drawn in the command line's units, so that a committed design set keeps its
        states); default at rest.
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
        _range(dthp_deg, "dthp_deg range"),
        _range(dtha_deg, "dtha_deg range"),
    ]
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise ValueError(f"n must be an integer, got {n!r}")
    if kind == "torus":
        from ..almost_global import torus_states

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
@dataclass(frozen=True, repr=False)
class Score(Record):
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
        Steps per run ``n`` (:func:`acrobot.integrate.steps`).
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
    n_steps = steps(t_final, dt)
    k = int(conv.sum())
    # settle times are sample times k dt: count them in whole steps, so S is exact
    settle_steps = int(np.rint(settle[conv] / dt).astype(np.int64).sum()) if k else 0
    finite = tau[np.isfinite(tau)]
    peak = float(finite.max()) if finite.size else math.inf
    return Score(
        n=int(conv.size),
        converged=k,
        settle_steps=settle_steps,
        steps=n_steps,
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
    stop: bool = False,
) -> Score:
    """Simulate a family's controller from every row of ``x0s`` and score it.

    Parameters
    ----------
    family : str
        A key of :data:`acrobot.controllers.registry.FAMILIES`.
    params : AcrobotParams
        Plant and controller model.
    values : mapping or vector, optional
        The family's parameters (:meth:`~acrobot.controllers.family.Family.values`).
    x0s : ndarray, shape (N, 4)
        Design states [rad, rad/s].
    t_final, dt : float
        Duration and RK4 step [s].
    criterion : ConvergenceCriterion, optional
    torque_limit : float, optional
        Saturation in the loop [N m]; a family's own clip follows it
        (:meth:`~acrobot.controllers.family.Family.run_values`).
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
    stop : bool
        Early stopping (with ``precision="fast"``): rows that enter the certified region of
        the controller's catch LQR stop there, with the outcome and settle time of the full
        run (:func:`acrobot.analysis.roa.box_stop_certificate`: the level of the
        convergence box, checked by sampling); a controller without an LQR catch runs in
        full.

    Returns
    -------
    Score
    """
    ctrl = _registry.family(family).build(
        params, values, torque_limit=torque_limit, **dict(options or {})
    )
    rec = max(1, int(round(RECORD_EVERY_S / dt))) if graded else None
    cert = None
    if stop:
        if precision != "fast":
            raise ValueError("early stopping runs on the SIMD kernel: it needs precision='fast'")
        from ..roa import box_stop_certificate

        cert = box_stop_certificate(params, ctrl, torque_limit, dt, criterion)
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
        stop=cert,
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
        assert res.x is not None  # recorded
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
