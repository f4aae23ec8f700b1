r"""Structural claims of the paper's sec. II, measured on the model and the controller.

Each function measures one claim or assumption of the derivation (eq. 1-28) and returns
numbers; the reproduction report states them (``docs/reading.md`` lists the defects these
measurements found):

- :func:`upright_equilibrium`: τa at ``x = 0`` for a set of controllers, the plant's
  accelerations there with ``τ = 0``;
- :func:`eq17_error`: eq. (17) against a central difference of θ̇s along the flow;
- :func:`singularities`: the denominator ``rs`` of (16), whether A and P vanish together, and
  the radial singularity at aligned links (why the paper uses virtual forces, eq. 19-24);
- :func:`coupling_zeros`: where ``Mpa`` vanishes (the paper assumes it does not; defect 11);
- :func:`printed_c_errors`: the printed C coefficients and D under (20) (defect 3);
- :func:`linear_eigs`: the closed-loop eigenvalues at upright and which are zero (defect 13).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..com import com_jacobian, sip_apo, sip_state
from ..controllers.base import Controller
from ..dynamics import forward_dynamics, mass_matrix
from ..params import AcrobotParams
from ..records import Record
from .outcomes import polar

__all__ = [
    "Singularities",
    "PrintedCErrors",
    "coupling_zeros",
    "eq17_error",
    "linear_eigs",
    "printed_c_errors",
    "random_states",
    "singularities",
    "upright_equilibrium",
]


def random_states(n: int, seed: int, rate: float = 3.0) -> np.ndarray:
    """``n`` states, angles uniform over [-π, π), rates uniform within ±``rate`` [rad/s].

    Returns
    -------
    ndarray, shape (n, 4)
    """
    rng = np.random.default_rng(seed)
    x = np.empty((n, 4))
    x[:, :2] = rng.uniform(-math.pi, math.pi, (n, 2))
    x[:, 2:] = rng.uniform(-rate, rate, (n, 2))
    return x


def upright_equilibrium(params: AcrobotParams, controllers: Iterable[Any]) -> tuple[float, float]:
    """Largest ``|τa(0, 0)|`` [N m] over ``controllers`` and largest ``|q̈|`` [rad/s²] of the
    plant at ``x = 0`` with ``τ = 0`` (eq. 25-26 at the inverted equilibrium)."""
    tau0 = 0.0
    for ctrl in controllers:
        tau0 = max(tau0, abs(ctrl(0.0, np.zeros(4))))
    acc0 = float(np.max(np.abs(forward_dynamics(params, np.zeros(4), 0.0))))
    return tau0, acc0


def eq17_error(
    params: AcrobotParams, xs: np.ndarray, taus: np.ndarray, h: float = 1e-5
) -> tuple[float, float]:
    """Eq. (17), ``θ̈s = A θ̈a + P θ̈p + O``, against a central difference of θ̇s along the flow.

    Parameters
    ----------
    xs : ndarray, shape (n, 4)
        States [rad, rad/s].
    taus : ndarray, shape (n,)
        Elbow torques [N m] driving the flow.
    h : float
        Time step of the difference [s]: truncation ~ ``h² |θs''''|`` ~ 1e-10, rounding
        ~ ``1e-16 |θ̇s| / h`` ~ 1e-11 at the default.

    Returns
    -------
    max_error, max_abs : float
        Largest ``|θ̈s(17) - θ̈s(difference)|`` and largest ``|θ̈s(17)|`` [rad/s²].
    """
    err17, scale17 = 0.0, 0.0
    for x, tau in zip(xs, taus, strict=True):
        f = forward_dynamics(params, x, tau)
        a, pp, o = sip_apo(params, x)
        dd17 = a * f[3] + pp * f[2] + o  # (17)
        dd_fd = (sip_state(params, x + h * f)[2] - sip_state(params, x - h * f)[2]) / (2 * h)
        err17 = max(err17, abs(dd17 - dd_fd))
        scale17 = max(scale17, abs(dd17))
    return err17, scale17


@dataclass(frozen=True, repr=False)
class Singularities(Record):
    """The singularities of (16) and of the radial direction (:func:`singularities`).

    Attributes
    ----------
    rs_min : float
        Smallest CoM radius, the denominator of (16) [m].
    rs_min_exact : float
        Its bound ``|k1 - k2|`` [m] (``rs = |k1 e1 + k2 e12|``, reached at ``θa = ±π``).
    ap_min : float
        Smallest ``hypot(A, P)`` (some joint always moves θs).
    radial_aligned : float
        Largest ``|∂rs/∂q|`` with aligned links ``θa = 0`` [m/rad].
    """

    rs_min: float
    rs_min_exact: float
    ap_min: float
    radial_aligned: float


def singularities(params: AcrobotParams, n: int) -> Singularities:
    """The singularities of (16) and of the radial direction on an ``n`` × ``n`` grid of angles."""
    ang = np.radians(np.linspace(-180.0, 180.0, n, endpoint=False))
    P_, A_ = np.meshgrid(ang, ang, indexing="ij")
    grid = np.stack([P_.ravel(), A_.ravel(), np.zeros(P_.size), np.zeros(P_.size)], axis=1)
    _, rs = polar(params, grid)
    k1 = (params.mp * params.lcp + params.ma * params.lp) / params.ms
    k2 = params.ma * params.lca / params.ms
    apo = np.array([sip_apo(params, row)[:2] for row in grid[:: max(1, grid.shape[0] // 20000)]])
    # radial Jacobian ∂rs/∂q = (xc Jx + yc Jy) / rs at aligned links θa = 0
    aligned = 0.0
    for thp in ang:
        q = np.array([thp, 0.0])
        jac = com_jacobian(params, q)
        s = sip_state(params, np.array([thp, 0.0, 0.0, 0.0]))
        xc, yc = -s[1] * math.sin(s[0]), s[1] * math.cos(s[0])
        drs = (xc * jac[0] + yc * jac[1]) / s[1]
        aligned = max(aligned, float(np.max(np.abs(drs))))
    return Singularities(
        rs_min=float(np.min(rs)),
        rs_min_exact=abs(k1 - k2),
        ap_min=float(np.min(np.hypot(apo[:, 0], apo[:, 1]))),
        radial_aligned=aligned,
    )


def coupling_zeros(params: AcrobotParams, n: int = 3601) -> tuple[float, list[float]]:
    """Smallest ``|Mpa|`` over ``n`` values of θa in [-180°, 180°] [kg m²], and the θa [deg]
    where ``Mpa`` changes sign (refined by ``brentq`` to 1e-14 rad)."""
    from scipy.optimize import brentq

    tha_f = np.radians(np.linspace(-180.0, 180.0, n))
    mpa = np.array([mass_matrix(params, np.array([0.0, a]))[0, 1] for a in tha_f])

    def mpa_of(a: float) -> float:
        return float(mass_matrix(params, np.array([0.0, a]))[0, 1])

    zeros = []
    for i in np.flatnonzero(np.sign(mpa[1:]) * np.sign(mpa[:-1]) < 0):
        zeros.append(math.degrees(brentq(mpa_of, tha_f[i], tha_f[i + 1], xtol=1e-14)))
    return float(np.min(np.abs(mpa))), zeros


@dataclass(frozen=True, repr=False)
class PrintedCErrors(Record):
    """Largest relative errors of the printed C coefficients (:func:`printed_c_errors`).

    Attributes
    ----------
    C_printed_err : float
        Cpfx, Cpfy with the printed D.
    C_fixed_err : float
        With D's term ``2 lp mp ma c(θa)`` times ``la``, i.e. ``D = ms Mpp`` (defect 3).
    Ca_err : float
        Cafx, Cafy.
    """

    C_printed_err: float
    C_fixed_err: float
    Ca_err: float


def printed_c_errors(params: AcrobotParams, xs: np.ndarray) -> PrintedCErrors:
    """The C coefficients as printed under eq. (20) against ``Jᵀ / diag(M)`` (point masses),
    over the states ``xs`` (shape (n, 4))."""
    lp, la, mp, ma, ms = params.lp, params.la, params.mp, params.ma, params.ms
    worst_printed, worst_fixed, worst_a = 0.0, 0.0, 0.0
    for x in xs:
        thp, tha = x[0], x[1]
        m = mass_matrix(params, x[:2])
        jac = com_jacobian(params, x[:2])
        c1, s1 = math.cos(thp), math.sin(thp)
        c12, s12 = math.cos(thp + tha), math.sin(thp + tha)
        d_printed = (
            lp**2 * mp**2
            + 2 * lp**2 * mp * ma
            + lp**2 * ma**2
            + 2 * lp * mp * ma * math.cos(tha)
            + 2 * lp * la * ma**2 * math.cos(tha)
            + la**2 * mp * ma
            + la**2 * ma**2
        )  # D under (20), as printed
        d_fixed = d_printed + 2 * lp * mp * ma * (la - 1.0) * math.cos(tha)  # defect 3: × la
        num_x = lp * mp * c1 + lp * ma * c1 + la * ma * c12  # (20): numerator of Cpfx
        num_y = lp * mp * s1 + lp * ma * s1 + la * ma * s12  # (20): numerator of Cpfy
        truth_p = np.array([jac[0, 0], jac[1, 0]]) / m[0, 0]  # Cpfx, Cpfy = Jx,y[p] / Mpp
        truth_a = np.array([jac[0, 1], jac[1, 1]]) / m[1, 1]  # Cafx, Cafy = Jx,y[a] / Maa
        printed_a = np.array([-c12, -s12]) / (la * ms)  # (19)-(20): Cafx, Cafy as printed
        for d, which in ((d_printed, "printed"), (d_fixed, "fixed")):
            printed_p = -np.array([num_x, num_y]) / d  # (20): Cpfx, Cpfy
            rel = float(np.max(np.abs(printed_p - truth_p)) / np.max(np.abs(truth_p)))
            if which == "printed":
                worst_printed = max(worst_printed, rel)
            else:
                worst_fixed = max(worst_fixed, rel)
        worst_a = max(worst_a, float(np.max(np.abs(printed_a - truth_a)) / np.max(np.abs(truth_a))))
    return PrintedCErrors(C_printed_err=worst_printed, C_fixed_err=worst_fixed, Ca_err=worst_a)


def linear_eigs(params: AcrobotParams, ctrl: Controller) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop eigenvalues at upright and which of them are zero.

    Central differences (``closed_loop_jacobian``) at steps 1e-5 and 1e-6: an eigenvalue that
    is zero in truth (here a double zero, which the differences split into a ± pair
    proportional to the step) shrinks tenfold with the step, a true one moves by O(step²)
    only. Zero: below 1e-2 1/s at step 1e-5 and at least five times smaller at 1e-6 (rounding
    at 1e-6, ~ ``1e-16 |J| / 1e-6`` ~ 1e-7, is far below the 2e-5 of the split pair).

    Returns
    -------
    eigenvalues : ndarray, shape (4,)
        At step 1e-6, sorted by real part, the zero ones set to exactly 0 [1/s].
    zero : ndarray of bool, shape (4,)
    """
    from .linear import closed_loop_jacobian

    coarse = np.linalg.eigvals(closed_loop_jacobian(params, ctrl, eps=1e-5))
    ev = np.linalg.eigvals(closed_loop_jacobian(params, ctrl, eps=1e-6))
    ev = ev[np.argsort(ev.real)]
    small_coarse = np.abs(coarse) < 1e-2
    small = np.abs(ev) < 1e-2
    shrinks = bool(
        small.any()
        and small.sum() == small_coarse.sum()
        and np.max(np.abs(ev[small])) < 0.2 * np.max(np.abs(coarse[small_coarse]))
    )
    zero = small if shrinks else np.zeros(4, dtype=bool)
    ev = np.where(zero, 0.0, ev)
    return ev, zero
