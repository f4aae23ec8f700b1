r"""The denominator ``A + Mp P`` of eq. (25) over the state space (the paper: "always nonzero").

:func:`denominator_study` evaluates it with the controller's own compiled core
(``acrobot.controllers.com_sip._comsip``) on a grid of angles at rest, measures its
dependence on the rates, on θp, and on the variant and gains, and refines its smallest
magnitude (``docs/reading.md``, defect 7). Analysis only: it returns data.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._jit import jit
from ..controllers.com_sip import PAPER_GAINS, _comsip
from ..params import AcrobotParams
from ..records import Record
from .structure import random_states

__all__ = ["DenominatorStudy", "denominator_study"]


@jit
def _denominators(p, gains, thp, tha, dthp, dtha):
    """``A + Mp P`` of eq. (25) at each state (1-D arrays of equal length)."""
    n = thp.size
    out = np.empty(n)
    for i in range(n):
        out[i] = _comsip(
            p,
            gains[0],
            gains[1],
            gains[2],
            gains[3],
            0,
            0.0,
            1.0,
            thp[i],
            tha[i],
            dthp[i],
            dtha[i],
        )[2]  # (25): denominator, independent of gains, variant and targets
    return out  # fmt: skip


@dataclass(frozen=True, repr=False)
class DenominatorStudy(Record):
    """What :func:`denominator_study` measures.

    Attributes
    ----------
    ang : ndarray, shape (n,)
        Grid angles [rad].
    den : ndarray, shape (n, n)
        ``A + Mp P`` at θp = ang[i], θa = ang[j].
    min_grid : float
        Smallest magnitude of ``den`` on the grid (in the units of ``den``).
    min_thp_deg, min_tha_deg : float
        Where it is [deg].
    min_refined : float
        Bounded scalar minimisation of the magnitude in θa around it.
    min_refined_tha_deg : float
        Where that is [deg].
    max : float
        Largest magnitude of ``den``.
    max_tha_deg : float
        Where it is [deg].
    sign : str
        ``"negative"``, ``"positive"`` or ``"mixed"`` over the grid.
    rate_dependence : float
        Largest change with the rates.
    thp_dependence : float
        Largest spread along θp at fixed θa.
    variant_gain_dependence : float
        Largest difference to the controllers' ``terms(x).denominator``.
    fraction_below_twice_min : float
        Fraction of the grid below twice the refined minimum.
    """

    ang: np.ndarray
    den: np.ndarray
    min_grid: float
    min_thp_deg: float
    min_tha_deg: float
    min_refined: float
    min_refined_tha_deg: float
    max: float
    max_tha_deg: float
    sign: str
    rate_dependence: float
    thp_dependence: float
    variant_gain_dependence: float
    fraction_below_twice_min: float


def denominator_study(
    params: AcrobotParams, n: int, samples: int, controllers: Sequence[Any] = ()
) -> DenominatorStudy:
    """``A + Mp P`` on an ``n`` × ``n`` grid of (θp, θa) at rest, and how it depends on the rest.

    Parameters
    ----------
    params : AcrobotParams
    n : int
        Points per angle over [-180°, 180°).
    samples : int
        Random states (rates within ±10 rad/s, seed 25) of the rate-dependence check.
    controllers : sequence of ComSip
        Compared (``terms(x)["denominator"]``) with the core at 20 of those states: the
        variant and the gains do not enter.

    Returns
    -------
    DenominatorStudy
    """
    from scipy.optimize import minimize_scalar

    p = params.as_array()
    g = np.asarray(PAPER_GAINS, dtype=float)
    ang = np.radians(np.linspace(-180.0, 180.0, n, endpoint=False))
    P_, A_ = np.meshgrid(ang, ang, indexing="ij")
    z = np.zeros(P_.size)
    den = _denominators(p, g, P_.ravel(), A_.ravel(), z, z).reshape(P_.shape)
    xs = random_states(samples, 25, rate=10.0)
    with_rates = _denominators(p, g, xs[:, 0], xs[:, 1], xs[:, 2], xs[:, 3])
    at_rest = _denominators(p, g, xs[:, 0], xs[:, 1], 0 * xs[:, 2], 0 * xs[:, 3])
    other = 0.0
    for c in controllers:
        for x in xs[:20]:
            d0 = _denominators(p, g, x[:1], x[1:2], x[2:3], x[3:4])[0]
            other = max(other, abs(c.terms(x)["denominator"] - d0))
    mag = np.abs(den)
    i, j = np.unravel_index(int(np.argmin(mag)), mag.shape)
    a0 = float(ang[j])
    step = float(ang[1] - ang[0])

    def f(a: float) -> float:
        one = np.zeros(1)
        return float(abs(_denominators(p, g, one, np.array([a]), one, one)[0]))

    opt = minimize_scalar(
        f, bounds=(a0 - step, a0 + step), method="bounded", options={"xatol": 1e-12}
    )
    imax = np.unravel_index(int(np.argmax(mag)), mag.shape)
    return DenominatorStudy(
        ang=ang,
        den=den,
        min_grid=float(mag[i, j]),
        min_thp_deg=math.degrees(float(ang[i])),
        min_tha_deg=math.degrees(a0),
        min_refined=float(opt.fun),
        min_refined_tha_deg=math.degrees(float(opt.x)),
        max=float(mag[imax]),
        max_tha_deg=math.degrees(float(ang[imax[1]])),
        sign="negative" if np.all(den < 0) else "positive" if np.all(den > 0) else "mixed",
        rate_dependence=float(np.max(np.abs(with_rates - at_rest))),
        thp_dependence=float(np.max(np.ptp(den, axis=0))),
        variant_gain_dependence=other,
        fraction_below_twice_min=float(np.mean(mag < 2.0 * float(opt.fun))),
    )
