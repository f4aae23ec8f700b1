r"""Analytic derivatives of eq. (1)–(3) and of the protocol's discrete step (RK4, torque held).

What a planner on the protocol's own step needs (:mod:`acrobot.controllers.mpc`): the
Jacobians ``A = ∂x⁺/∂x`` (4, 4) and ``B = ∂x⁺/∂τa`` (4,) of one step of
:func:`acrobot.integrate.rk4_hold_step` (no tip force, no passive-joint torque), exact up to
round-off, at the cost of a few hundred floating-point operations.

**The continuous dynamics.** With ``q̈ = M(θa)⁻¹ r``, ``r = (−bp − fp, τa − ba − fa)`` (eq. 1–3
of ``docs/reading.md``; ``f`` the plant's joint friction when ``p`` carries it), a
coordinate ``z`` of ``(θp, θa, θ̇p, θ̇a, τa)`` moves the accelerations by

.. math:: \partial \ddot q / \partial z = M^{-1} (\partial r/\partial z
          - (\partial M/\partial z)\, \ddot q),

where only ``θa`` moves ``M`` (``∂Mpp/∂θa = −2h``, ``∂Mpa/∂θa = −h``, ``∂Maa/∂θa = 0`` with
``h = ma lp lca sin θa``) and, from the bias of eq. (1),

- ``∂bp/∂θp = −k1 g c(θp) − k2 g c(θp+θa)``, ``∂bp/∂θa = −h' (2 θ̇p θ̇a + θ̇a²) − k2 g c(θp+θa)``,
  ``∂bp/∂θ̇p = −2 h θ̇a``, ``∂bp/∂θ̇a = −2 h (θ̇p + θ̇a)``;
- ``∂ba/∂θp = −k2 g c(θp+θa)``, ``∂ba/∂θa = h' θ̇p² − k2 g c(θp+θa)``, ``∂ba/∂θ̇p = 2 h θ̇p``,
  ``∂ba/∂θ̇a = 0``;

with ``k1 = mp lcp + ma lp``, ``k2 = ma lca``, ``h' = ma lp lca cos θa``. Viscous damping adds
``−d`` to the rate derivatives of ``r``; Coulomb friction ``−c sgn(θ̇)`` has derivative 0
away from ``θ̇ = 0`` (where it is not differentiable).

**The step.** RK4 (:mod:`acrobot.integrate`) with the stage points ``x₁ = x``,
``x₂ = x + h/2 k₁``, ``x₃ = x + h/2 k₂``, ``x₄ = x + h k₃`` and ``k_i = f(x_i, τa)``:
``dk_i = F_i dx_i + G_i dτa`` with ``(F_i, G_i)`` the continuous Jacobians at ``x_i``, chained
stage by stage, and ``dx⁺ = dx + h/6 (dk₁ + 2 dk₂ + 2 dk₃ + dk₄)``.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .dynamics import _accel_tq, _mass
from .integrate import rk4_hold_step
from .params import AcrobotParams

__all__ = ["continuous_jacobian", "step_jacobian"]

_LP, _LA, _LCP, _LCA, _MP, _MA, _IP, _IA, _G = range(9)


@jit
def _accel_jac(p, thp, tha, dthp, dtha, tau, jac):
    """Accelerations (θ̈p, θ̈a) [rad/s²] of eq. (1)–(3) (no tip force, ``τp = 0``) and their
    derivatives, written into ``jac`` (2, 5): rows (θ̈p, θ̈a), columns
    ``(θp, θa, θ̇p, θ̇a, τa)`` (module docstring)."""
    ap, aa = _accel_tq(p, thp, tha, dthp, dtha, 0.0, tau, 0.0, 0.0)  # (1)-(3)
    sa = math.sin(tha)
    ca = math.cos(tha)
    c1 = math.cos(thp)
    c12 = math.cos(thp + tha)
    hlc = p[_MA] * p[_LP] * p[_LCA]
    h = hlc * sa
    hd = hlc * ca
    k1g = (p[_MP] * p[_LCP] + p[_MA] * p[_LP]) * p[_G]
    k2g = p[_MA] * p[_LCA] * p[_G]
    mpp, mpa, maa = _mass(p, thp, tha)  # (1)
    det = mpp * maa - mpa * mpa
    # ∂r/∂z, r = (-bp - fp, τa - ba - fa)
    rp0 = k1g * c1 + k2g * c12
    rp1 = hd * (2.0 * dthp * dtha + dtha * dtha) + k2g * c12
    rp2 = 2.0 * h * dtha
    rp3 = 2.0 * h * (dthp + dtha)
    ra0 = k2g * c12
    ra1 = -hd * dthp * dthp + k2g * c12
    ra2 = -2.0 * h * dthp
    ra3 = 0.0
    if p.shape[0] > 9:  # viscous damping of the plant (Coulomb: derivative 0)
        rp2 -= p[9]
        ra3 -= p[10]
    # θa also moves M: ∂r/∂θa - (∂M/∂θa) q̈, ∂Mpp = -2h, ∂Mpa = -h, ∂Maa = 0
    rp1 -= -2.0 * h * ap - h * aa
    ra1 -= -h * ap
    # M⁻¹ (dp, da) = (maa dp - mpa da, mpp da - mpa dp) / det
    jac[0, 0] = (maa * rp0 - mpa * ra0) / det
    jac[1, 0] = (mpp * ra0 - mpa * rp0) / det
    jac[0, 1] = (maa * rp1 - mpa * ra1) / det
    jac[1, 1] = (mpp * ra1 - mpa * rp1) / det
    jac[0, 2] = (maa * rp2 - mpa * ra2) / det
    jac[1, 2] = (mpp * ra2 - mpa * rp2) / det
    jac[0, 3] = (maa * rp3 - mpa * ra3) / det
    jac[1, 3] = (mpp * ra3 - mpa * rp3) / det
    jac[0, 4] = -mpa / det
    jac[1, 4] = mpp / det
    return ap, aa


@jit
def _stage(jac, dx, dk):
    """``dk = F dx`` for the stage Jacobian in ``jac`` (2, 5) and a tangent ``dx`` (4, 5)
    (columns: the four state coordinates and the torque), the torque column with its ``G``."""
    for j in range(5):
        dk[0, j] = dx[2, j]
        dk[1, j] = dx[3, j]
        for r in range(2):
            s = jac[r, 4] if j == 4 else 0.0
            for i in range(4):
                s += jac[r, i] * dx[i, j]
            dk[2 + r, j] = s


@jit
def _jac_into(p, thp, tha, dthp, dtha, tau, h, ab, work):
    """The Jacobian ``[A | B]`` (4, 5) of one RK4 step of ``h`` [s] with ``τa`` held from
    ``x``, written into ``ab``, without the step itself; ``work`` (6, 4, 5) is scratch."""
    jac = work[0, :2, :]
    dx = work[1]
    dk1 = work[2]
    dk2 = work[3]
    dk3 = work[4]
    dk4 = work[5]
    for i in range(4):
        for j in range(5):
            dx[i, j] = 1.0 if i == j else 0.0
    hh = 0.5 * h
    a1p, a1a = _accel_jac(p, thp, tha, dthp, dtha, tau, jac)
    _stage(jac, dx, dk1)
    y0, y1, y2, y3 = thp + hh * dthp, tha + hh * dtha, dthp + hh * a1p, dtha + hh * a1a
    for i in range(4):
        for j in range(5):
            dx[i, j] = (1.0 if i == j else 0.0) + hh * dk1[i, j]
    a2p, a2a = _accel_jac(p, y0, y1, y2, y3, tau, jac)
    _stage(jac, dx, dk2)
    z0, z1, z2, z3 = thp + hh * y2, tha + hh * y3, dthp + hh * a2p, dtha + hh * a2a
    for i in range(4):
        for j in range(5):
            dx[i, j] = (1.0 if i == j else 0.0) + hh * dk2[i, j]
    a3p, a3a = _accel_jac(p, z0, z1, z2, z3, tau, jac)
    _stage(jac, dx, dk3)
    w0, w1, w2, w3 = thp + h * z2, tha + h * z3, dthp + h * a3p, dtha + h * a3a
    for i in range(4):
        for j in range(5):
            dx[i, j] = (1.0 if i == j else 0.0) + h * dk3[i, j]
    _accel_jac(p, w0, w1, w2, w3, tau, jac)
    _stage(jac, dx, dk4)
    for i in range(4):
        for j in range(5):
            ab[i, j] = (1.0 if i == j else 0.0) + (h / 6.0) * (
                dk1[i, j] + 2.0 * dk2[i, j] + 2.0 * dk3[i, j] + dk4[i, j]
            )


@jit
def _step_jac(p, thp, tha, dthp, dtha, tau, h, ab):
    """One RK4 step of ``h`` [s] with ``τa`` held (:func:`acrobot.integrate.rk4_hold_step`,
    bit for bit) and its Jacobian, written into ``ab`` (4, 5): ``[A | B]``. Returns the new
    state."""
    _jac_into(p, thp, tha, dthp, dtha, tau, h, ab, np.empty((6, 4, 5)))
    return rk4_hold_step(p, thp, tha, dthp, dtha, 0.0, tau, 0.0, 0.0, h)


def _p(params: AcrobotParams | np.ndarray) -> np.ndarray:
    if isinstance(params, AcrobotParams):
        return params.plant_array()
    return np.ascontiguousarray(params, dtype=np.float64)


def continuous_jacobian(
    params: AcrobotParams | np.ndarray, x: np.ndarray, tau: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians of ``ẋ = f(x, τa)`` (eq. 1–3): ``∂f/∂x`` (4, 4) and ``∂f/∂τa`` (4,).

    Parameters
    ----------
    params : AcrobotParams or ndarray
        The plant (``plant_array()``, with friction) or a model vector (9,) or (13,).
    x : array_like, shape (4,)
        State [rad, rad/s].
    tau : float
        Elbow torque [N m].
    """
    x = np.asarray(x, dtype=float)
    jac = np.empty((2, 5))
    _accel_jac(_p(params), x[0], x[1], x[2], x[3], float(tau), jac)
    a = np.zeros((4, 4))
    a[0, 2] = a[1, 3] = 1.0
    a[2:, :] = jac[:, :4]
    b = np.zeros(4)
    b[2:] = jac[:, 4]
    return a, b


def step_jacobian(
    params: AcrobotParams | np.ndarray, x: np.ndarray, tau: float, h: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One RK4 step of ``h`` [s] with ``τa`` [N m] held, and its Jacobians.

    Returns
    -------
    x_next : ndarray, shape (4,)
        :func:`acrobot.integrate.rk4_hold_step` from ``x`` (no tip force).
    A : ndarray, shape (4, 4)
        ``∂x_next/∂x``.
    B : ndarray, shape (4,)
        ``∂x_next/∂τa`` [per N m].
    """
    x = np.asarray(x, dtype=float)
    ab = np.empty((4, 5))
    xn = _step_jac(_p(params), x[0], x[1], x[2], x[3], float(tau), float(h), ab)
    return np.array(xn), ab[:, :4].copy(), ab[:, 4].copy()
