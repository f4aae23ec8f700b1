r"""The Acrobot's centre of mass as a single inverted pendulum of variable length (SIP),
eq. (10)–(17) of the paper, in the reading of ``docs/reading.md``.

- ``xc = -(mp lcp s(θp) + ma (lp s(θp) + lca s(θp+θa))) / ms``,
  ``yc = (mp lcp c(θp) + ma (lp c(θp) + lca c(θp+θa))) / ms``            (10)
- ``J = ∂(xc, yc)/∂(θp, θa)``, ``(ẋc, ẏc) = J q̇``                      (11), (13)
- ``(ẍc, ÿc) = J q̈ + (hx, hy)`` with ``(hx, hy) = J̇ q̇``                 (12), (14)
- ``rs = √(xc² + yc²)``, ``θs = -atan2(xc, yc)``; ``θ̇s`` by (15), ``ṙs = (xc ẋc + yc ẏc)/rs``
- ``θ̈s = A θ̈a + P θ̈p + O``                                             (16), (17)

Jacobian columns are ordered (θp, θa), like the state.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .params import AcrobotParams

__all__ = [
    "com_jit",
    "sip_jit",
    "com_position",
    "com_jacobian",
    "com_jdot_qdot",
    "sip_state",
    "sip_apo",
]

_LP, _LA, _LCP, _LCA, _MP, _MA, _IP, _IA, _G = range(9)


@jit
def _com(p, thp, tha, dthp, dtha):
    """CoM position, Jacobian and J̇q̇:
    (xc, yc, Jxp, Jxa, Jyp, Jya, hx, hy) [m, m/rad, m/s^2]."""
    ms = p[_MP] + p[_MA]
    k1 = (p[_MP] * p[_LCP] + p[_MA] * p[_LP]) / ms
    k2 = p[_MA] * p[_LCA] / ms
    s1 = math.sin(thp)
    c1 = math.cos(thp)
    s12 = math.sin(thp + tha)
    c12 = math.cos(thp + tha)
    xc = -(k1 * s1 + k2 * s12)  # (10)
    yc = k1 * c1 + k2 * c12  # (10)
    jxa = -k2 * c12  # (13)
    jya = -k2 * s12  # (13)
    jxp = -k1 * c1 + jxa  # (13)
    jyp = -k1 * s1 + jya  # (13)
    w12 = dthp + dtha
    hx = k1 * s1 * dthp * dthp + k2 * s12 * w12 * w12  # (12), (14): J̇ q̇, x row
    hy = -k1 * c1 * dthp * dthp - k2 * c12 * w12 * w12  # (12), (14): J̇ q̇, y row
    return xc, yc, jxp, jxa, jyp, jya, hx, hy


@jit
def _sip(p, thp, tha, dthp, dtha):
    """SIP state and eq. (17) coefficients:
    (θs, rs, θ̇s, ṙs, A, P, O, xc, yc, Jxp, Jxa, Jyp, Jya)."""
    xc, yc, jxp, jxa, jyp, jya, hx, hy = _com(p, thp, tha, dthp, dtha)
    dxc = jxp * dthp + jxa * dtha  # (11)
    dyc = jyp * dthp + jya * dtha  # (11)
    r2 = xc * xc + yc * yc
    rs = math.sqrt(r2)
    ths = -math.atan2(xc, yc)  # θs = -arctan(x/y) on all quadrants
    cross = xc * dyc - dxc * yc
    dths = cross / r2  # (15)
    drs = (xc * dxc + yc * dyc) / rs
    a_coef = (xc * jya - yc * jxa) / r2  # (17): A, coefficient of θ̈a in (16)
    p_coef = (xc * jyp - yc * jxp) / r2  # (17): P, coefficient of θ̈p in (16)
    o_coef = (xc * hy - yc * hx) / r2 - 2.0 * cross * (xc * dxc + yc * dyc) / (r2 * r2)  # (16)-(17)
    return ths, rs, dths, drs, a_coef, p_coef, o_coef, xc, yc, jxp, jxa, jyp, jya


# The compiled CoM and SIP cores under public names (the same functions as ``_com``,
# ``_sip``), for the modules that compile their own code on them.
com_jit = _com
sip_jit = _sip


def _args(params: AcrobotParams, x: np.ndarray):
    x = np.asarray(x, dtype=float)
    if x.shape[-1] == 2:
        return params.as_array(), x[0], x[1], 0.0, 0.0
    return params.as_array(), x[0], x[1], x[2], x[3]


def com_position(params: AcrobotParams, q: np.ndarray) -> np.ndarray:
    """CoM position ``(xc, yc)`` [m], shape (2,), eq. (10). ``q``: (θp, θa) or a state."""
    return np.array(_com(*_args(params, q))[:2])


def com_jacobian(params: AcrobotParams, q: np.ndarray) -> np.ndarray:
    """CoM Jacobian ``∂(xc, yc)/∂(θp, θa)`` [m/rad], shape (2, 2), eq. (13)."""
    c = _com(*_args(params, q))
    return np.array([[c[2], c[3]], [c[4], c[5]]])


def com_jdot_qdot(params: AcrobotParams, x: np.ndarray) -> np.ndarray:
    """``J̇ q̇`` [m/s^2], shape (2,), eq. (12), for a state ``x`` of shape (4,)."""
    return np.array(_com(*_args(params, x))[6:8])


def sip_state(params: AcrobotParams, x: np.ndarray) -> np.ndarray:
    """``(θs, rs, θ̇s, ṙs)`` [rad, m, rad/s, m/s] of state(s) ``x``.

    Shape (4,) -> (4,), or (N, 4) -> (N, 4).
    """
    x = np.asarray(x, dtype=float)
    p = params.as_array()
    rows = np.atleast_2d(x)
    out = np.array([_sip(p, *row)[:4] for row in rows])
    return out[0] if x.ndim == 1 else out


def sip_apo(params: AcrobotParams, x: np.ndarray) -> tuple[float, float, float]:
    """Coefficients ``(A, P, O)`` of eq. (17), ``θ̈s = A θ̈a + P θ̈p + O``, at state ``x``.

    ``A, P`` are dimensionless [rad/rad]; ``O`` is in rad/s^2.
    """
    s = _sip(*_args(params, x))
    return float(s[4]), float(s[5]), float(s[6])
