r"""Region of attraction of LQR at upright under a torque limit, estimated by simulation.

The quadratic cost-to-go ``J(x) = x̃ᵀ S x̃`` of LQR (angles wrapped) is a Lyapunov function of
the *linear* closed loop; on the real plant with the torque clipped, only some sublevel set
``{J < ρ}`` is a region of attraction. This module estimates the largest such ``ρ`` by
falsification, the "prob" method of RealAIGym's ``double_pendulum`` (their
``roa/ellipsoid`` estimation by simulation):

1. start from ``ρ = rho_max``;
2. draw states in ``{J ≤ ρ}``: a quarter of them on the shell ``{J = ρ}`` (where a
   sublevel set first fails), the rest uniformly in its volume; simulate LQR with the torque
   limit from each for ``t_final``;
3. the states that do not converge (:class:`~acrobot.criteria.ConvergenceCriterion`) are
   counterexamples: shrink ``ρ`` to just below the smallest ``J`` among them and repeat with
   fresh samples;
4. stop when ``confirm`` consecutive rounds of ``n_samples`` draws find no counterexample.

The answer is an *estimate*: no sampled state inside the final ``ρ`` failed, which is what
the tests check (a fresh sample inside it is also run), not a proof. Uniform samples on the
ellipsoid shell come from uniform directions on the unit sphere mapped through
``S^{-1/2}`` (Cholesky factor of ``S``).

:func:`mode_switches` counts how often a stateless switching controller changes mode along
recorded runs (chattering on the region's edge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..batch import StopCertificate, simulate_many
from ..controllers import LQR, Saturated
from ..controllers.base import Controller
from ..controllers.lqr import LQRCatch
from ..criteria import ConvergenceCriterion
from ..params import AcrobotParams
from ..records import Record

__all__ = [
    "RoaEstimate",
    "STOP_CHECK",
    "box_level",
    "box_stop_certificate",
    "catch_lqr",
    "cost_to_go",
    "estimate_lqr_roa",
    "mode_switches",
    "sample_shell",
    "stop_certificate",
]


@dataclass(repr=False)
class RoaEstimate(Record):
    """Outcome of :func:`estimate_lqr_roa`.

    Attributes
    ----------
    rho : float
        Estimated level: every sampled state with ``J < rho`` converged.
    S : ndarray, shape (4, 4)
        Riccati solution of the LQR.
    K : ndarray, shape (4,)
        Its gain.
    torque_limit : float or None
        Limit [N m] the estimate holds under.
    rounds : int
        Sampling rounds run.
    simulated : int
        States simulated in all.
    counterexamples : ndarray, shape (C, 4)
        The states that failed, in the order found (each shrank ``rho``).
    history : list of float
        ``rho`` after each round.
    info : dict
        ``t_final``, ``dt``, ``n_samples``, ``seed``, ``margin``.
    """

    rho: float
    S: np.ndarray
    K: np.ndarray
    torque_limit: float | None
    rounds: int
    simulated: int
    counterexamples: np.ndarray
    history: list[float] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    def contains(self, x: np.ndarray) -> np.ndarray:
        """Whether each state (shape (..., 4)) lies inside ``{J < rho}``."""
        return cost_to_go(self.S, x) < self.rho


def cost_to_go(S: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``x̃ᵀ S x̃`` of each state (shape (..., 4)), angles wrapped to (−π, π]."""
    x = np.array(x, dtype=float)
    x[..., :2] = np.pi - np.mod(np.pi - x[..., :2], 2 * np.pi)
    return np.einsum("...i,ij,...j->...", x, S, x)


def sample_shell(S: np.ndarray, rho: float | np.ndarray, n: int, rng) -> np.ndarray:
    """``n`` states uniformly distributed in direction on ``{xᵀ S x = rho}``, shape (n, 4).

    ``rho`` may be an array of ``n`` levels (one per sample).
    """
    L = np.linalg.cholesky(S)  # S = L Lᵀ, so xᵀ S x = |Lᵀ x|²
    z = rng.normal(size=(n, 4))
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    z *= np.sqrt(np.broadcast_to(np.asarray(rho, dtype=float), (n,)))[:, None]
    return np.linalg.solve(L.T, z.T).T


def estimate_lqr_roa(
    params: AcrobotParams,
    lqr: LQR | None = None,
    torque_limit: float | None = None,
    *,
    rho_max: float = 1e4,
    n_samples: int = 500,
    confirm: int = 2,
    t_final: float = 10.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    margin: float = 0.99,
    max_rounds: int = 60,
    seed: int = 0,
    plant: AcrobotParams | None = None,
) -> RoaEstimate:
    """Largest ``ρ`` such that LQR brings every sampled state of ``{J < ρ}`` to upright.

    Parameters
    ----------
    params : AcrobotParams
        Model of the LQR (and the plant unless ``plant`` is given).
    lqr : LQR, optional
        The controller; default ``LQR(params)``.
    torque_limit : float, optional
        Saturation [N m] in the loop.
    rho_max : float
        Level to start from.
    n_samples : int
        States per round.
    confirm : int
        Consecutive rounds without a counterexample that end the search.
    t_final, dt : float
        Run of each sample [s].
    criterion : ConvergenceCriterion, optional
        What "brought to upright" means (default ``ConvergenceCriterion()``).
    margin : float
        ``ρ`` shrinks to ``margin ×`` the counterexample's ``J``.
    max_rounds : int
        Give up (returning the current ``ρ``) after this many rounds.
    seed : int
        Seed of the samples.
    plant : AcrobotParams, optional
        The simulated plant, if it differs from the model.

    Returns
    -------
    RoaEstimate
    """
    if not (rho_max > 0 and math.isfinite(rho_max)):
        raise ValueError(f"rho_max must be positive and finite, got {rho_max}")
    if n_samples < 1 or max_rounds < 1 or confirm < 1:
        raise ValueError("n_samples, confirm and max_rounds must be positive")
    if not 0 < margin < 1:
        raise ValueError(f"margin must lie in (0, 1), got {margin}")
    lqr = LQR(params) if lqr is None else lqr
    ctrl = lqr if torque_limit is None else Saturated(lqr, torque_limit)
    rng = np.random.default_rng(seed)
    rho = float(rho_max)
    history: list[float] = []
    found: list[np.ndarray] = []
    simulated = 0
    n_shell = max(1, n_samples // 4)
    rounds = 0
    clean = 0
    for rounds in range(1, max_rounds + 1):  # noqa: B007 - the count is returned
        # uniform in the volume of a 4-D ellipsoid: radius ∝ u^(1/4), so J = ρ u^(1/2)
        level = np.ones(n_samples)
        level[n_shell:] = np.sqrt(rng.random(n_samples - n_shell))
        x0 = sample_shell(lqr.S, rho * level, n_samples, rng)
        res = simulate_many(
            plant or params, ctrl, x0, t_final, dt=dt, criterion=criterion, workers=None
        )
        simulated += n_samples
        bad = ~res.converged
        if not bad.any():
            history.append(rho)
            clean += 1
            if clean >= confirm:
                break
            continue
        clean = 0
        j = cost_to_go(lqr.S, x0[bad])
        k = int(np.argmin(j))
        found.append(x0[bad][k])
        rho = float(margin * j[k])
        history.append(rho)
    return RoaEstimate(
        rho=rho,
        S=lqr.S.copy(),
        K=np.asarray(lqr.K, dtype=float).copy(),
        torque_limit=torque_limit,
        rounds=rounds,
        simulated=simulated,
        counterexamples=np.array(found).reshape(-1, 4),
        history=history,
        info={"t_final": t_final, "dt": dt, "n_samples": n_samples, "seed": seed,
              "confirm": confirm,
              "margin": margin},
    )  # fmt: skip


def mode_switches(x: np.ndarray, S: np.ndarray, threshold: float) -> np.ndarray:
    """Mode changes of a stateless switch ``J(x) < threshold`` along recorded runs.

    Parameters
    ----------
    x : ndarray, shape (N, K, 4)
        Every sample of N runs (``record_every=1``: the switch is decided at each sample);
        NaN samples (after a divergence) are ignored.
    S : ndarray, shape (4, 4)
    threshold : float

    Returns
    -------
    ndarray of int, shape (N,)
        Number of times the mode changed between consecutive samples.
    """
    x = np.asarray(x, dtype=float)
    ok = np.all(np.isfinite(x), axis=-1)
    inside = (cost_to_go(S, np.where(ok[..., None], x, 0.0)) < threshold) & ok
    change = (inside[:, 1:] != inside[:, :-1]) & ok[:, 1:] & ok[:, :-1]
    return change.sum(axis=1).astype(np.int64)


#: The sampled check of an early-stop level at the convergence box's level
#: (:func:`box_stop_certificate`): states per round, clean rounds, run length [s].
STOP_CHECK: dict[str, float] = {"n_samples": 100, "confirm": 1, "t_final": 3.0}


def box_stop_certificate(
    params: AcrobotParams,
    controller: Controller | None,
    torque_limit: float | None = None,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
) -> StopCertificate | None:
    """:func:`stop_certificate` at the convergence box's level (:func:`box_level`), checked by
    :data:`STOP_CHECK` (cheap: 100 short LQR runs); the level an early stop needs, since a
    row stops at ``min(ρ, box level)`` anyway. None without an LQR catch."""
    lqr = catch_lqr(controller)
    if lqr is None:
        return None
    crit = ConvergenceCriterion() if criterion is None else criterion
    cert, _ = stop_certificate(params, controller, torque_limit, dt=dt, criterion=crit,
                               rho_max=box_level(lqr.S, crit), **STOP_CHECK)  # fmt: skip
    return cert


def box_level(S: np.ndarray, criterion: ConvergenceCriterion | None = None) -> float:
    """The largest ``ρ`` whose set ``{x̃ᵀ S x̃ < ρ}`` lies inside the criterion's convergence
    box (``min_i b_i² / (S⁻¹)_ii``, ``b`` the box half-widths [rad, rad/s]): the level below
    which an early stop cannot change a run's settle time (:class:`~acrobot.batch.
    StopCertificate` stops at ``min(ρ, box level)``)."""
    crit = ConvergenceCriterion() if criterion is None else criterion
    b = np.array([crit.angle_tol, crit.angle_tol, crit.rate_tol, crit.rate_tol])
    return float(np.min(b**2 / np.diag(np.linalg.inv(np.asarray(S, dtype=float)))))


def catch_lqr(controller: Controller | None) -> LQR | None:
    """The LQR that ``controller`` hands over to (itself if it is one; through
    :class:`~acrobot.controllers.Saturated` wrappers), or None if it has none."""
    c = controller
    while isinstance(c, Saturated):
        c = c.inner
    if isinstance(c, LQR):
        return c
    lqr = getattr(c, "lqr", None)
    if isinstance(lqr, LQR):  # ComSipThenLQR
        return lqr
    if isinstance(c, LQRCatch):  # the same K and S as the controller's own (lqr_gain)
        return LQR(c.params, c.Q, c.R)
    return None


def stop_certificate(
    params: AcrobotParams,
    controller: Controller | None,
    torque_limit: float | None = None,
    **roa: Any,
) -> tuple[StopCertificate | None, RoaEstimate | None]:
    """An early-stop certificate (:class:`~acrobot.batch.StopCertificate`, for
    ``simulate_many(..., precision="fast", stop=...)``) for runs of ``controller`` on the
    plant ``params`` under ``torque_limit`` [N m]: its catch LQR (:func:`catch_lqr`) with the
    level that :func:`estimate_lqr_roa` finds (keywords ``roa`` passed on). ``(None, None)``
    for a controller without an LQR catch on that plant. A stopped row's outcome and settle
    time are those of the full run (the certificate's docstring)."""
    lqr = catch_lqr(controller)
    if lqr is None or lqr.params != params:
        return None, None
    est = estimate_lqr_roa(params, lqr, torque_limit, **roa)
    if not est.rho > 0:
        return None, est
    return StopCertificate(params, lqr, lqr.S, est.rho, torque_limit), est
