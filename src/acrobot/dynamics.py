r"""Equations of motion of the Acrobot, eq. (1)–(3) of the paper.

.. math:: M(q)\,\ddot q + b(q, \dot q) = (\tau_p, \tau_a) + J_{tip}^T F, \qquad \tau_p = 0

with ``q = (θp, θa)`` in the convention of :mod:`acrobot.conventions` and the rigid-link
model of ``docs/reading.md`` ("The plant"):

- ``Mpp = Ip + Ia + mp lcp² + ma (lp² + lca² + 2 lp lca c(θa))``
- ``Mpa = Map = Ia + ma (lca² + lp lca c(θa))``
- ``Maa = Ia + ma lca²``
- ``bp = -ma lp lca s(θa) (2 θ̇p θ̇a + θ̇a²) - (mp lcp + ma lp) g s(θp) - ma lca g s(θp+θa)``
- ``ba = ma lp lca s(θa) θ̇p² - ma lca g s(θp+θa)``

``b = C(q, q̇) q̇ + ∂V/∂q`` with ``V = (mp lcp + ma lp) g c(θp) + ma lca g c(θp+θa)``.
The scalar cores (leading underscore) take ``p = AcrobotParams.as_array()`` and are compiled
by numba; the public functions wrap them with arrays.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .params import AcrobotParams

__all__ = [
    "mass_jit",
    "bias_jit",
    "accel_jit",
    "accel_tq_jit",
    "energy_jit",
    "mass_matrix",
    "bias",
    "forward_dynamics",
    "tip_position",
    "tip_jacobian",
    "kinetic_energy",
    "potential_energy",
    "total_energy",
    "linearize_upright",
]

# Indices into p = AcrobotParams.as_array()
_LP, _LA, _LCP, _LCA, _MP, _MA, _IP, _IA, _G = range(9)


@jit
def _mass(p, thp, tha):
    """Entries (Mpp, Mpa, Maa) of the mass matrix [kg m^2]."""
    ca = math.cos(tha)
    mpp = (
        p[_IP]
        + p[_IA]
        + p[_MP] * p[_LCP] ** 2
        + p[_MA] * (p[_LP] ** 2 + p[_LCA] ** 2 + 2.0 * p[_LP] * p[_LCA] * ca)
    )  # (1)
    mpa = p[_IA] + p[_MA] * (p[_LCA] ** 2 + p[_LP] * p[_LCA] * ca)  # (1)
    maa = p[_IA] + p[_MA] * p[_LCA] ** 2  # (1)
    return mpp, mpa, maa


@jit
def _bias(p, thp, tha, dthp, dtha):
    """Entries (bp, ba) of the bias vector [N m]: Coriolis, centrifugal and gravity."""
    sa = math.sin(tha)
    h = p[_MA] * p[_LP] * p[_LCA] * sa
    s1 = math.sin(thp)
    s12 = math.sin(thp + tha)
    bp = (
        -h * (2.0 * dthp * dtha + dtha * dtha)
        - (p[_MP] * p[_LCP] + p[_MA] * p[_LP]) * p[_G] * s1
        - p[_MA] * p[_LCA] * p[_G] * s12
    )  # (1), (3)
    ba = h * dthp * dthp - p[_MA] * p[_LCA] * p[_G] * s12  # (1), (2)
    return bp, ba


@jit
def _tip_jacobian(p, thp, tha):
    """Jacobian of the tip position, (Jxp, Jxa, Jyp, Jya) [m/rad]."""
    c1 = math.cos(thp)
    s1 = math.sin(thp)
    c12 = math.cos(thp + tha)
    s12 = math.sin(thp + tha)
    jxa = -p[_LA] * c12
    jya = -p[_LA] * s12
    return -p[_LP] * c1 + jxa, jxa, -p[_LP] * s1 + jya, jya


@jit
def _sgn(v):
    return 1.0 if v > 0.0 else -1.0 if v < 0.0 else 0.0


@jit
def _accel_tq(p, thp, tha, dthp, dtha, tau_p, tau_a, fx, fy):
    """Joint accelerations (θ̈p, θ̈a) [rad/s^2] of ``M q̈ = (τp, τa) + Jᵀ F − b − friction``
    (eq. 1–3) under a generalised torque ``tau_p`` [N m] on the passive joint (a disturbance;
    the paper's plant has ``τp = 0``), the elbow torque ``tau_a`` [N m] and a force
    ``(fx, fy)`` [N] at the tip.

    ``tau_p`` is added last to the passive row, so ``tau_p = 0`` gives :func:`_accel`.
    ``p`` is ``AcrobotParams.plant_array()`` (13,) or ``as_array()`` (9,, no friction)."""
    mpp, mpa, maa = _mass(p, thp, tha)  # (1)
    bp, ba = _bias(p, thp, tha, dthp, dtha)  # (1)
    jxp, jxa, jyp, jya = _tip_jacobian(p, thp, tha)
    rp = jxp * fx + jyp * fy - bp  # (3) with τp = 0 plus Jᵀ F
    ra = tau_a + jxa * fx + jya * fy - ba  # (2) plus Jᵀ F
    if p.shape[0] > 9:  # joint friction of the plant
        rp -= p[9] * dthp + p[11] * _sgn(dthp)
        ra -= p[10] * dtha + p[12] * _sgn(dtha)
    rp = rp + tau_p  # (3) with τp ≠ 0: the external passive-joint torque
    det = mpp * maa - mpa * mpa
    return (maa * rp - mpa * ra) / det, (mpp * ra - mpa * rp) / det


@jit
def _accel(p, thp, tha, dthp, dtha, tau, fx, fy):
    """Joint accelerations (θ̈p, θ̈a) [rad/s^2] under elbow torque ``tau`` [N m] and a force
    ``(fx, fy)`` [N] at the tip, solving M q̈ = (0, τ) + Jᵀ F − b − friction (eq. 1–3):
    :func:`_accel_tq` with ``τp = 0``.

    ``p`` is ``AcrobotParams.plant_array()`` (13,) or ``as_array()`` (9,, no friction)."""
    return _accel_tq(p, thp, tha, dthp, dtha, 0.0, tau, fx, fy)  # (1)-(3), τp = 0


@jit
def _energy(p, thp, tha, dthp, dtha):
    """Kinetic and potential energy (T, V) [J]; V = 0 at the base height."""
    mpp, mpa, maa = _mass(p, thp, tha)
    t = 0.5 * (mpp * dthp * dthp + 2.0 * mpa * dthp * dtha + maa * dtha * dtha)
    v = p[_G] * (
        (p[_MP] * p[_LCP] + p[_MA] * p[_LP]) * math.cos(thp)
        + p[_MA] * p[_LCA] * math.cos(thp + tha)
    )
    return t, v


# ---------------------------------------------------------------------------- public API
# The compiled scalar cores under public names, for the modules that compile their own
# code on them (controllers, kernels, analysis): the same functions as ``_mass`` etc.
mass_jit = _mass
bias_jit = _bias
accel_jit = _accel
accel_tq_jit = _accel_tq
energy_jit = _energy


def _p(params: AcrobotParams | np.ndarray) -> np.ndarray:
    if isinstance(params, AcrobotParams):
        return params.plant_array()
    return np.asarray(params, float)


def mass_matrix(params: AcrobotParams, q: np.ndarray) -> np.ndarray:
    """Mass matrix ``M(q)`` [kg m^2], shape (2, 2), rows/columns ordered (θp, θa).

    Parameters
    ----------
    params : AcrobotParams
    q : array_like, shape (2,) or a full state (4,)
        Joint angles (θp, θa) [rad].
    """
    q = np.asarray(q, dtype=float)
    mpp, mpa, maa = _mass(_p(params), q[0], q[1])
    return np.array([[mpp, mpa], [mpa, maa]])


def bias(params: AcrobotParams, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Bias vector ``b(q, q̇)`` [N m], shape (2,): Coriolis, centrifugal and gravity terms."""
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    return np.array(_bias(_p(params), q[0], q[1], dq[0], dq[1]))


def forward_dynamics(
    params: AcrobotParams,
    x: np.ndarray,
    tau: float = 0.0,
    f_tip: tuple[float, float] | np.ndarray | None = None,
) -> np.ndarray:
    """State derivative ``ẋ = (θ̇p, θ̇a, θ̈p, θ̈a)``, shape (4,).

    Parameters
    ----------
    x : array_like, shape (4,)
        State (θp, θa, θ̇p, θ̇a) [rad, rad/s].
    tau : float
        Elbow torque τa [N m].
    f_tip : (float, float), optional
        External force (Fx, Fy) [N] at the distal tip, applied as ``Jᵀ F``.
    """
    x = np.asarray(x, dtype=float)
    fx, fy = (0.0, 0.0) if f_tip is None else (float(f_tip[0]), float(f_tip[1]))
    ddp, dda = _accel(_p(params), x[0], x[1], x[2], x[3], float(tau), fx, fy)
    return np.array([x[2], x[3], ddp, dda])


def tip_position(params: AcrobotParams, q: np.ndarray) -> np.ndarray:
    """Positions of the elbow and the tip [m], shape (2, 2): rows (elbow, tip), cols (x, y)."""
    q = np.asarray(q, dtype=float)
    e = np.array([-params.lp * np.sin(q[0]), params.lp * np.cos(q[0])])
    tip = e + np.array([-params.la * np.sin(q[0] + q[1]), params.la * np.cos(q[0] + q[1])])
    return np.array([e, tip])


def tip_jacobian(params: AcrobotParams, q: np.ndarray) -> np.ndarray:
    """Jacobian of the tip position ``∂(x, y)/∂(θp, θa)`` [m/rad], shape (2, 2)."""
    q = np.asarray(q, dtype=float)
    jxp, jxa, jyp, jya = _tip_jacobian(_p(params), q[0], q[1])
    return np.array([[jxp, jxa], [jyp, jya]])


def _energies(params: AcrobotParams, x: np.ndarray) -> np.ndarray:
    x = np.atleast_2d(np.asarray(x, dtype=float))
    p = _p(params)
    return np.array([_energy(p, *row) for row in x])


def kinetic_energy(params: AcrobotParams, x: np.ndarray) -> np.ndarray | float:
    """Kinetic energy [J] of state(s) ``x``, shape (4,) -> float or (N, 4) -> (N,)."""
    e = _energies(params, x)[:, 0]
    return float(e[0]) if np.ndim(x) == 1 else e


def potential_energy(params: AcrobotParams, x: np.ndarray) -> np.ndarray | float:
    """Potential energy [J] relative to the base height, shape (4,) -> float, (N, 4) -> (N,)."""
    e = _energies(params, x)[:, 1]
    return float(e[0]) if np.ndim(x) == 1 else e


def total_energy(params: AcrobotParams, x: np.ndarray) -> np.ndarray | float:
    """Total mechanical energy ``T + V`` [J], shape (4,) -> float, (N, 4) -> (N,)."""
    e = _energies(params, x).sum(axis=1)
    return float(e[0]) if np.ndim(x) == 1 else e


def linearize_upright(params: AcrobotParams) -> tuple[np.ndarray, np.ndarray]:
    """Linearisation ``ẋ ≈ A x + B τa`` about the upright equilibrium ``x = 0``.

    At ``x = 0`` the velocity terms of ``b`` are second order, so
    ``q̈ = M(0)⁻¹ ((0, τ) − G q)`` with ``G = ∂b/∂q`` at 0.

    Returns
    -------
    A : ndarray, shape (4, 4)
    B : ndarray, shape (4, 1)
    """
    m0 = mass_matrix(params, np.zeros(2))
    k1 = (params.mp * params.lcp + params.ma * params.lp) * params.g
    k2 = params.ma * params.lca * params.g
    gq = -np.array([[k1 + k2, k2], [k2, k2]])  # ∂b/∂q at upright (gravity terms of eq. 1)
    minv = np.linalg.inv(m0)
    a = np.zeros((4, 4))
    a[:2, 2:] = np.eye(2)
    a[2:, :2] = -minv @ gq
    a[2:, 2:] = -minv @ np.diag([params.damping_p, params.damping_a])  # viscous friction
    b = np.zeros((4, 1))
    b[2:, 0] = minv @ np.array([0.0, 1.0])
    return a, b
