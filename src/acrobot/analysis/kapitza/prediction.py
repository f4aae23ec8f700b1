"""The Kapitza prediction against convergence over a grid of initial states (paper sec. III).

The paper's argument: the system "converges to the minimum of the effective potential
function, and thus the system is globally stable if that minimum is stable". Here the
prediction of :func:`~acrobot.analysis.kapitza.acrobot.kapitza_analysis` (a minimum of the
tangential ``U_eff`` at upright) is compared, run by run, with what the simulation does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...controllers.base import Controller
from ...criteria import ConvergenceCriterion
from ...params import AcrobotParams
from ...records import Record
from ...simulate import Trajectory
from .acrobot import _DEFAULT_TOLERANCE, kapitza_analysis

__all__ = ["KapitzaPrediction", "kapitza_prediction_vs_convergence"]


@dataclass(frozen=True, repr=False)
class KapitzaPrediction(Record):
    """The Kapitza prediction against convergence (:func:`kapitza_prediction_vs_convergence`).

    Attributes
    ----------
    x0s : ndarray, shape (N, 4)
        Initial states [rad, rad/s].
    predicted, converged, fast_forcing, diverged, slow_upright : ndarray of bool, shape (N,)
        Per row.
    status : ndarray of str, shape (N,)
        ``"ok"``, ``"no fast forcing"``, ``"diverged"`` or ``"analysis failed: ..."``.
    x_min, x_sim : ndarray, shape (N,)
        Tangential predicted and simulated slow equilibria [rad].
    omega : ndarray, shape (N,)
        Fast frequency [rad/s].
    confusion, confusion_slow : dict of int
        ``TP, FP, FN, TN`` (summing to N) with actual = converged, = slow_upright.
    elapsed : float
        Wall time of the simulation [s].
    """

    x0s: np.ndarray
    predicted: np.ndarray
    converged: np.ndarray
    fast_forcing: np.ndarray
    diverged: np.ndarray
    status: np.ndarray
    x_min: np.ndarray
    x_sim: np.ndarray
    omega: np.ndarray
    slow_upright: np.ndarray
    confusion: dict[str, int]
    confusion_slow: dict[str, int]
    elapsed: float


def kapitza_prediction_vs_convergence(
    params: AcrobotParams,
    controller: Controller | None,
    x0s: ArrayLike,
    t_final: float,
    dt: float = 1e-3,
    record_every: int = 1,
    *,
    criterion: ConvergenceCriterion | None = None,
    workers: int | None = None,
    **analysis_kwargs: Any,
) -> KapitzaPrediction:
    """Kapitza prediction (tangential ``U_eff`` minimum at upright) against convergence.

    Every row of ``x0s`` is simulated by :func:`acrobot.batch.simulate_many` with recording,
    analysed by :func:`kapitza_analysis` (``analysis_kwargs`` passed on), and

    - predicted = ``KapitzaResult.predicted_stable``: a clear fast forcing and an interior
      tangential ``U_eff`` minimum with ``|X_min| < tolerance``. A row without a clear fast
      forcing is "no fast forcing": ``U_eff = U``, a maximum at upright, predicted unstable.
      A diverged row, or one the analysis cannot handle, is predicted unstable too;
    - actual = converged, by ``criterion`` (default :class:`ConvergenceCriterion`).

    Positive = stable. TP: predicted and converged; FP: predicted, not converged; FN:
    converged, not predicted; TN: neither. A second matrix takes as actual the paper's
    *dynamic* balance of the CoM instead: the simulated slow θs equilibrium (unwrapped, so a
    whole-body rotation fails) within ``tolerance`` of upright, whether or not the joints
    come to rest (a "fan" run keeps its elbow spinning and never meets the criterion).

    Parameters
    ----------
    params : AcrobotParams
    controller : Controller
    x0s : array_like, shape (N, 4)
        Initial states [rad, rad/s].
    t_final, dt : float
        Duration and RK4 step [s].
    record_every : int
        Decimation of the recorded samples analysed.
    criterion : ConvergenceCriterion, optional
    workers : int, optional
        Threads of the batch engine.
    **analysis_kwargs
        Keyword arguments of :func:`kapitza_analysis`.

    Returns
    -------
    KapitzaPrediction
    """
    from ...batch import simulate_many

    x0s = np.asarray(x0s, dtype=float)
    res = simulate_many(
        params, controller, x0s, t_final, dt, criterion=criterion, record_every=record_every,
        workers=workers,
    )  # fmt: skip
    n = len(res)
    predicted = np.zeros(n, dtype=bool)
    fast = np.zeros(n, dtype=bool)
    x_min = np.full(n, np.nan)
    x_sim = np.full(n, np.nan)
    omega = np.full(n, np.nan)
    status = np.empty(n, dtype=object)
    for i in range(n):
        if res.diverged[i]:
            status[i] = "diverged"
            continue
        assert res.t is not None and res.x is not None and res.u is not None  # recorded
        traj = Trajectory(t=res.t, x=res.x[i], u=res.u[i], params=params, info={})
        try:
            kr = kapitza_analysis(traj, **analysis_kwargs)
        except ValueError as e:
            status[i] = f"analysis failed: {e}"
            continue
        predicted[i] = kr.predicted_stable
        fast[i] = kr.fast_forcing
        x_min[i] = kr.tangential.X_min
        x_sim[i] = kr.tangential.X_sim
        omega[i] = kr.omega
        status[i] = "ok" if kr.fast_forcing else "no fast forcing"
    conv = np.asarray(res.converged, dtype=bool)
    tol = float(analysis_kwargs.get("tolerance", _DEFAULT_TOLERANCE))
    slow_upright = np.isfinite(x_sim) & (np.abs(np.nan_to_num(x_sim, nan=np.inf)) < tol)

    def matrix(actual: NDArray[np.bool_]) -> dict[str, int]:
        return {
            "TP": int(np.sum(predicted & actual)),
            "FP": int(np.sum(predicted & ~actual)),
            "FN": int(np.sum(~predicted & actual)),
            "TN": int(np.sum(~predicted & ~actual)),
        }

    return KapitzaPrediction(
        x0s=x0s,
        predicted=predicted,
        converged=conv,
        fast_forcing=fast,
        diverged=np.asarray(res.diverged, dtype=bool),
        status=status,
        x_min=x_min,
        x_sim=x_sim,
        omega=omega,
        slow_upright=slow_upright,
        confusion=matrix(conv),
        confusion_slow=matrix(slow_upright),
        elapsed=float(res.info.get("elapsed", math.nan)),
    )
