r"""A planned swing-up for RealAIGym's leaderboard: iLQR from hanging, TVLQR along it, LQR on top.

The design behind their best non-learning entries (``ilqr_tvlqr``, ``ilqr_riccati_lqr``),
written for this package's plant and step:

- **iLQR** (:func:`plan_ilqr`) on the discrete dynamics of the protocol itself, one RK4 step
  of ``dt`` with the elbow torque held (:func:`acrobot.integrate.rk4_hold_step`, the
  model of eq. (1)–(3)), so that the plan is exactly what the simulation will do; cost
  ``Σ_k ((x_k − x*)ᵀ Q (x_k − x*) + r u_k²) dt + (x_N − x*)ᵀ Q_f (x_N − x*)`` with
  ``x* = 0`` (upright); the torque limit by clamping in the forward pass with the clamped
  steps' feedforward and gains zeroed in the backward pass (box constraint, the simple
  form); Levenberg–Marquardt regularisation ``μ`` on ``Q_uu`` and a backtracking line
  search on the feedforward step. Jacobians by central differences of the step.
- **TVLQR**: the time-varying gains ``K_k`` of a Riccati recursion along the plan with the
  tracking weights ``Q_t``, ``r_t`` (not the planning cost's), ``u = ū_k + K_k (x − x̄_k)``.
- **LQR** (:class:`acrobot.controllers.lqr.LQR`) once the plan is over.

:class:`PlannedSwingUp` is the resulting ``(t, x) -> τa`` controller (time-indexed: for the
leaderboard's single swing-up from hanging, not for the global-policy test's resets).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._jit import jit
from ..integrate import rk4_hold_step, steps
from ..params import AcrobotParams
from .lqr import LQR

__all__ = ["PlannedSwingUp", "plan_ilqr", "tvlqr_gains", "planned_swingup"]


# ------------------------------------------------------------ compiled rollout and Jacobians
@jit
def _linearize(p, xs, us, dt, eps, a_out, b_out):
    """Jacobians of one held-torque RK4 step ``F(x, u)``
    (:func:`acrobot.integrate.rk4_hold_step`, elbow torque ``u``) along ``xs`` (N + 1, 4),
    ``us`` (N,) by central differences of width ``eps``: ``a_out[k] = ∂F/∂x`` (4, 4),
    ``b_out[k] = ∂F/∂u`` (4,)."""
    for k in range(us.shape[0]):
        u = us[k]
        for j in range(4):
            xp0, xp1, xp2, xp3 = xs[k, 0], xs[k, 1], xs[k, 2], xs[k, 3]
            xm0, xm1, xm2, xm3 = xp0, xp1, xp2, xp3
            if j == 0:
                xp0 += eps
                xm0 -= eps
            elif j == 1:
                xp1 += eps
                xm1 -= eps
            elif j == 2:
                xp2 += eps
                xm2 -= eps
            else:
                xp3 += eps
                xm3 -= eps
            fp = rk4_hold_step(p, xp0, xp1, xp2, xp3, 0.0, u, 0.0, 0.0, dt)
            fm = rk4_hold_step(p, xm0, xm1, xm2, xm3, 0.0, u, 0.0, 0.0, dt)
            for i in range(4):
                a_out[k, i, j] = (fp[i] - fm[i]) / (2.0 * eps)
        fp = rk4_hold_step(p, xs[k, 0], xs[k, 1], xs[k, 2], xs[k, 3], 0.0, u + eps, 0.0, 0.0, dt)
        fm = rk4_hold_step(p, xs[k, 0], xs[k, 1], xs[k, 2], xs[k, 3], 0.0, u - eps, 0.0, 0.0, dt)
        for i in range(4):
            b_out[k, i] = (fp[i] - fm[i]) / (2.0 * eps)


@jit
def _rollout(p, x0, xs_ref, us_ref, kff, gain, alpha, dt, lim, xs_out, us_out):
    """Closed-loop rollout ``u_k = clip(ū_k + α k_k + K_k (x_k − x̄_k), ±lim)`` of the
    held-torque RK4 step from ``x0``; writes ``xs_out`` (N + 1, 4) and ``us_out`` (N,)."""
    thp, tha, dthp, dtha = x0[0], x0[1], x0[2], x0[3]
    for k in range(us_ref.shape[0]):
        u = us_ref[k] + alpha * kff[k]
        u += gain[k, 0] * (thp - xs_ref[k, 0]) + gain[k, 1] * (tha - xs_ref[k, 1])
        u += gain[k, 2] * (dthp - xs_ref[k, 2]) + gain[k, 3] * (dtha - xs_ref[k, 3])
        if u > lim:  # clip to ±lim; NaN stays NaN
            u = lim
        elif u < -lim:
            u = -lim
        xs_out[k, 0] = thp
        xs_out[k, 1] = tha
        xs_out[k, 2] = dthp
        xs_out[k, 3] = dtha
        us_out[k] = u
        thp, tha, dthp, dtha = rk4_hold_step(p, thp, tha, dthp, dtha, 0.0, u, 0.0, 0.0, dt)
    n = us_ref.shape[0]
    xs_out[n, 0] = thp
    xs_out[n, 1] = tha
    xs_out[n, 2] = dthp
    xs_out[n, 3] = dtha


def _cost(xs, us, q, r, qf, dt, goal) -> float:
    e = xs - goal
    return float(
        (np.einsum("ki,ij,kj->", e[:-1], q, e[:-1]) + r * np.sum(us**2)) * dt + e[-1] @ qf @ e[-1]
    )


def plan_ilqr(
    params: AcrobotParams,
    x0: np.ndarray,
    n: int,
    dt: float,
    q: np.ndarray,
    r: float,
    qf: np.ndarray,
    torque_limit: float,
    us0: np.ndarray | None = None,
    iterations: int = 100,
    tol: float = 1e-7,
    goal: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, dict]:
    """iLQR (module docstring) over ``n`` steps of ``dt`` [s] from ``x0`` (4,) to ``goal``
    (default 0; an upright state ``(2π i, 2π j, 0, 0)`` to swing the other way).

    Returns ``(xs (n + 1, 4), us (n,), info)`` with ``info`` the cost history and the
    iterations run.
    """
    p = params.plant_array()
    x0 = np.asarray(x0, float)
    lim = torque_limit
    us = np.zeros(n) if us0 is None else np.clip(np.asarray(us0, float), -lim, lim)
    zeros_k, zeros_g = np.zeros(n), np.zeros((n, 4))
    xs = np.empty((n + 1, 4))
    _rollout(p, x0, np.zeros((n + 1, 4)), us, zeros_k, zeros_g, 0.0, dt, torque_limit, xs, us)
    goal = np.zeros(4) if goal is None else np.asarray(goal, float)
    cost = _cost(xs, us, q, r, qf, dt, goal)
    hist = [cost]
    mu = 1e-6
    a = np.empty((n, 4, 4))
    b = np.empty((n, 4))
    it = 0
    for it in range(1, iterations + 1):  # noqa: B007 - reported in info
        _linearize(p, xs, us, dt, 1e-6, a, b)
        kff, gain = np.zeros(n), np.zeros((n, 4))
        vx = 2.0 * qf @ (xs[-1] - goal)
        vxx = 2.0 * qf
        for k in range(n - 1, -1, -1):
            ak, bk = a[k], b[k]
            qx = 2.0 * dt * (q @ (xs[k] - goal)) + ak.T @ vx
            qu = 2.0 * dt * r * us[k] + bk @ vx
            vb = vxx @ bk
            qxx = 2.0 * dt * q + ak.T @ vxx @ ak
            quu = 2.0 * dt * r + bk @ vb + mu
            qux = vb @ ak
            clamped = abs(us[k]) >= torque_limit and us[k] * qu < 0.0
            if not clamped:
                kff[k] = -qu / quu
                gain[k] = -qux / quu
            vx = qx + gain[k] * quu * kff[k] + gain[k] * qu + qux * kff[k]
            vxx = qxx + quu * np.outer(gain[k], gain[k]) + np.outer(gain[k], qux)
            vxx = vxx + np.outer(qux, gain[k])
            vxx = 0.5 * (vxx + vxx.T)
        accepted = False
        for alpha in (1.0, 0.5, 0.25, 0.1, 0.03, 0.01):
            xn, un = np.empty((n + 1, 4)), np.empty(n)
            _rollout(p, x0, xs, us, kff, gain, alpha, dt, torque_limit, xn, un)
            if not np.all(np.isfinite(xn)):
                continue
            c = _cost(xn, un, q, r, qf, dt, goal)
            if c < cost:
                accepted = True
                break
        if not accepted:
            mu = mu * 10.0
            if mu > 1e6:
                break
            continue
        mu = max(mu / 3.0, 1e-9)
        rel = (cost - c) / max(abs(cost), 1e-12)
        xs, us, cost = xn, un, c
        hist.append(cost)
        if rel < tol:
            break
    return xs, us, {"cost": hist, "iterations": it}


def tvlqr_gains(
    params: AcrobotParams, xs: np.ndarray, us: np.ndarray, dt: float, q: np.ndarray,
    r: float, qf: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Discrete time-varying LQR gains ``K_k`` (n, 4) along ``(xs, us)`` (``u = ū + K δx``)
    for the tracking cost ``Σ δxᵀ Q δx + r δu²`` and terminal ``Q_f``."""
    n = us.shape[0]
    a, b = np.empty((n, 4, 4)), np.empty((n, 4))
    _linearize(params.plant_array(), xs, us, dt, 1e-6, a, b)
    s = qf.copy()
    gain = np.empty((n, 4))
    for k in range(n - 1, -1, -1):
        sb = s @ b[k]
        den = r + b[k] @ sb
        gain[k] = -(sb @ a[k]) / den
        acl = a[k] + np.outer(b[k], gain[k])
        s = q + r * np.outer(gain[k], gain[k]) + acl.T @ s @ acl
        s = 0.5 * (s + s.T)
    return gain


@dataclass(frozen=True)
class PlannedSwingUp:
    """Plan + TVLQR + LQR, ``ctrl(t, x) -> τa`` [N m] (module docstring).

    Parameters
    ----------
    xs, us : ndarray
        The plan: states (n + 1, 4) at ``t_k = k dt`` and held torques (n,).
    gains : ndarray, shape (n, 4)
        TVLQR gains along the plan.
    dt : float
        Step of the plan [s].
    lqr : LQR
        Top stabiliser after the plan.
    torque_limit : float
        Torque saturation [N m].
    """

    xs: np.ndarray
    us: np.ndarray
    gains: np.ndarray
    dt: float
    lqr: LQR
    torque_limit: float
    info: dict = field(default_factory=dict, compare=False)

    def __call__(self, t: float, x: np.ndarray) -> float:
        """Elbow torque [N m] at time ``t`` [s] and state ``x`` (4,)."""
        x = np.asarray(x, float)
        k = int(round(t / self.dt))
        if k < self.us.shape[0]:
            u = self.us[k] + float(self.gains[k] @ (x - self.xs[k]))
        else:
            u = float(self.lqr(t, x))
        return min(max(u, -self.torque_limit), self.torque_limit)


def planned_swingup(
    params: AcrobotParams,
    t_plan: float = 2.0,
    dt: float = 0.002,
    torque_limit: float = 6.0,
    q_diag: tuple[float, float, float, float] = (1.0, 1.0, 0.05, 0.05),
    r: float = 0.5,
    qf_diag: tuple[float, float, float, float] = (1e3, 1e3, 1e2, 1e2),
    iterations: int = 100,
    lqr_r: float = 1.0,
    us0: np.ndarray | None = None,
) -> PlannedSwingUp:
    """Plan from hanging at rest (``θp = −π``) to upright (``x = 0``) over ``t_plan`` [s] and
    wrap it as :class:`PlannedSwingUp` (TVLQR weights ``Q = diag(10, 10, 1, 1)``, ``r = 1``,
    terminal the plan's ``Q_f``; LQR with ``R = lqr_r``). ``us0``: initial torques (n,),
    e.g. another swing-up's; default a sine pulse."""
    n = steps(t_plan, dt)
    x0 = np.array([-math.pi, 0.0, 0.0, 0.0])
    t = np.arange(n) * dt
    if us0 is None:
        us0 = 0.5 * torque_limit * np.sin(2.0 * math.pi * t / t_plan) * (t < 0.8 * t_plan)
    q, qf = np.diag(q_diag), np.diag(qf_diag)
    p = params.plant_array()
    lim = torque_limit
    xw, uw = np.empty((n + 1, 4)), np.clip(np.asarray(us0, float), -lim, lim)
    _rollout(p, x0, np.zeros((n + 1, 4)), uw, np.zeros(n), np.zeros((n, 4)), 0.0, dt, lim,
             xw, uw)  # fmt: skip
    goal = np.zeros(4)  # the upright copy nearest to where the initial guess ends
    goal[:2] = 2.0 * math.pi * np.round(xw[-1, :2] / (2.0 * math.pi))
    xs, us, info = plan_ilqr(params, x0, n, dt, q, r, qf, torque_limit, uw, iterations, goal=goal)
    gains = tvlqr_gains(params, xs, us, dt, np.diag([10.0, 10.0, 1.0, 1.0]), 1.0, qf)
    return PlannedSwingUp(xs, us, gains, dt, LQR(params, R=lqr_r), torque_limit, info)
