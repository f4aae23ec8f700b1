r"""The iLQR iterations of :mod:`acrobot.controllers.mpc`: the planning cost, its elbow-travel
penalty, the closed-loop rollout, the box-constrained Gauss–Newton DDP step and the terminal
cost (:func:`plan_tail_lqr`).

The problem (:mod:`acrobot.controllers.mpc`, module docstring) is

.. math::

    \min_{u_0 \dots u_{H-1}} \sum_{k<H} \big(e_kᵀ Q e_k + r\,u_k^2 + w\,\phi(θ_{a,k})\big)
    \,dt_{plan} + e_Hᵀ S_d e_H + w\,\phi(θ_{a,H}),
    \qquad e_k = x_k - x^\star,\quad |u_k| \le L,

on the discrete dynamics ``x_{k+1}`` = one RK4 step of ``dt_plan`` with the torque held
(:func:`acrobot.integrate.rk4_hold_step`, eq. 1–3), with the step's analytic Jacobians
(:mod:`acrobot.derivatives`); the torque box handled as the scalar box-QP of each backward
step (Tassa, Mansard & Todorov 2014, in one dimension): the feedforward is clipped to the box
and a clamped step has no feedback gain; Levenberg–Marquardt regularisation of ``Q_uu`` and a
backtracking line search on the feedforward. ``φ = max(0, |θa − θa(0)| − 0.85 · bound)²`` is
the elbow-travel penalty (zero without a bound).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..derivatives import _jac_into
from ..params import AcrobotParams
from .planning import _rollout

__all__ = ["plan_tail_lqr"]

_ALPHAS = (1.0, 0.5, 0.25, 0.1, 0.03)


@jit
def _elbow_pen(tha, a0, eb):
    """``(φ, φ', φ'')`` of the elbow-travel penalty (module docstring); zero without a bound."""
    if eb <= 0.0:
        return 0.0, 0.0, 0.0
    d = tha - a0
    over = abs(d) - 0.85 * eb
    if over <= 0.0:
        return 0.0, 0.0, 0.0
    s = 1.0 if d > 0.0 else -1.0
    return over * over, 2.0 * over * s, 2.0


@jit
def _total_cost(xs, us, goal, q, r, sd, h, a0, eb, ew):
    """The planning cost (module docstring) of the plan ``xs`` (H+1, 4), ``us`` (H,)."""
    n = us.shape[0]
    c = 0.0
    for k in range(n):
        s = r * us[k] * us[k]
        for i in range(4):
            e = xs[k, i] - goal[i]
            s += q[i] * e * e
        s += ew * _elbow_pen(xs[k, 1], a0, eb)[0]
        c += s * h
    c += _quad(sd, xs[n], goal) + ew * _elbow_pen(xs[n, 1], a0, eb)[0]
    return c


@jit
def _quad(s, x, goal):
    """``eᵀ S e`` with ``e = x − goal``, ``S`` flat (16,)."""
    c = 0.0
    for i in range(4):
        ei = x[i] - goal[i]
        for j in range(4):
            c += ei * s[4 * i + j] * (x[j] - goal[j])
    return c


@jit
def _rollout_ok(p, x0, xs, us, kff, gains, alpha, lim, h, xn, un):
    """The closed-loop rollout of :func:`acrobot.controllers.planning._rollout` from ``x0``
    around the plan ``(xs, us)`` into ``(xn, un)``; False if a state became non-finite or a
    rate ran away (> 1000 rad/s)."""
    _rollout(p, x0, xs, us, kff, gains, alpha, h, lim, xn, un)
    for k in range(xn.shape[0]):
        for i in range(4):
            if not math.isfinite(xn[k, i]):
                return False
        if abs(xn[k, 2]) > 1e3 or abs(xn[k, 3]) > 1e3:
            return False
    return True


@jit
def _ilqr(p, x0, xs, us, gains, goal, q, r, sd, lim, h, a0, eb, ew, iters, mu):
    """``iters`` iLQR iterations (module docstring) on the plan ``xs`` (H+1, 4), ``us`` (H,)
    from ``x0``, in place; ``gains`` (H, 4) receives the feedback gains of the last backward
    pass. ``xs`` must be the rollout of ``us`` from ``x0``. Returns ``(cost, μ)``."""
    n = us.shape[0]
    ab = np.empty((n, 4, 5))
    kff = np.zeros(n)
    kk = np.zeros((n, 4))
    xn = np.empty((n + 1, 4))
    un = np.empty(n)
    work = np.empty((6, 4, 5))
    vx = np.empty(4)
    vxx = np.empty((4, 4))
    qx = np.empty(4)
    qxx = np.empty((4, 4))
    qux = np.empty(4)
    va = np.empty((4, 4))
    cost = _total_cost(xs, us, goal, q, r, sd, h, a0, eb, ew)
    for _it in range(iters):
        for k in range(n):
            _jac_into(p, xs[k, 0], xs[k, 1], xs[k, 2], xs[k, 3], us[k], h, ab[k], work)
        # terminal
        pen, dpen, ddpen = _elbow_pen(xs[n, 1], a0, eb)
        for i in range(4):
            s = 0.0
            for j in range(4):
                s += sd[4 * i + j] * (xs[n, j] - goal[j])
                vxx[i, j] = 2.0 * sd[4 * i + j]
            vx[i] = 2.0 * s
        vx[1] += ew * dpen
        vxx[1, 1] += ew * ddpen
        ok = True
        for k in range(n - 1, -1, -1):
            a = ab[k]
            pen, dpen, ddpen = _elbow_pen(xs[k, 1], a0, eb)
            # va = Vxx A, vb = Vxx B
            for i in range(4):
                for j in range(4):
                    va[i, j] = (
                        vxx[i, 0] * a[0, j]
                        + vxx[i, 1] * a[1, j]
                        + vxx[i, 2] * a[2, j]
                        + vxx[i, 3] * a[3, j]
                    )
            vb0 = vxx[0, 0] * a[0, 4] + vxx[0, 1] * a[1, 4] + vxx[0, 2] * a[2, 4]
            vb0 += vxx[0, 3] * a[3, 4]
            vb1 = vxx[1, 0] * a[0, 4] + vxx[1, 1] * a[1, 4] + vxx[1, 2] * a[2, 4]
            vb1 += vxx[1, 3] * a[3, 4]
            vb2 = vxx[2, 0] * a[0, 4] + vxx[2, 1] * a[1, 4] + vxx[2, 2] * a[2, 4]
            vb2 += vxx[2, 3] * a[3, 4]
            vb3 = vxx[3, 0] * a[0, 4] + vxx[3, 1] * a[1, 4] + vxx[3, 2] * a[2, 4]
            vb3 += vxx[3, 3] * a[3, 4]
            for i in range(4):
                qx[i] = 2.0 * h * q[i] * (xs[k, i] - goal[i]) + (
                    a[0, i] * vx[0] + a[1, i] * vx[1] + a[2, i] * vx[2] + a[3, i] * vx[3]
                )
                for j in range(4):
                    qxx[i, j] = (
                        a[0, i] * va[0, j]
                        + a[1, i] * va[1, j]
                        + a[2, i] * va[2, j]
                        + a[3, i] * va[3, j]
                    )
                qxx[i, i] += 2.0 * h * q[i]
                qux[i] = a[0, 4] * va[0, i] + a[1, 4] * va[1, i] + a[2, 4] * va[2, i]
                qux[i] += a[3, 4] * va[3, i]
            qx[1] += h * ew * dpen
            qxx[1, 1] += h * ew * ddpen
            qu = 2.0 * h * r * us[k] + a[0, 4] * vx[0] + a[1, 4] * vx[1]
            qu += a[2, 4] * vx[2] + a[3, 4] * vx[3]
            quu = 2.0 * h * r + a[0, 4] * vb0 + a[1, 4] * vb1 + a[2, 4] * vb2 + a[3, 4] * vb3
            quu_reg = quu + mu
            if not quu_reg > 0.0:
                ok = False
                break
            # the scalar box-QP: feedforward clipped to the box, no gain when clamped
            kf = -qu / quu_reg
            lo = -lim - us[k]
            hi = lim - us[k]
            if kf > hi:
                kf = hi
                clamped = True
            elif kf < lo:
                kf = lo
                clamped = True
            else:
                clamped = False
            kff[k] = kf
            for i in range(4):
                kk[k, i] = 0.0 if clamped else -qux[i] / quu_reg
            # V update: Vx = Qx + Kᵀ Quu k + Kᵀ Qu + Qux k; Vxx = Qxx + Kᵀ Quu K + Kᵀ Qux + Quxᵀ K
            for i in range(4):
                vx[i] = qx[i] + kk[k, i] * (quu * kf + qu) + qux[i] * kf
            for i in range(4):
                for j in range(4):
                    vxx[i, j] = (
                        qxx[i, j]
                        + quu * kk[k, i] * kk[k, j]
                        + kk[k, i] * qux[j]
                        + qux[i] * kk[k, j]
                    )
            for i in range(4):
                for j in range(i + 1, 4):
                    m = 0.5 * (vxx[i, j] + vxx[j, i])
                    vxx[i, j] = m
                    vxx[j, i] = m
        if not ok:
            mu = min(mu * 10.0 + 1e-6, 1e8)
            continue
        accepted = False
        cn = cost
        for alpha in _ALPHAS:
            if _rollout_ok(p, x0, xs, us, kff, kk, alpha, lim, h, xn, un):
                cn = _total_cost(xn, un, goal, q, r, sd, h, a0, eb, ew)
                if cn < cost:
                    accepted = True
                    break
        if not accepted:
            mu = min(mu * 10.0 + 1e-6, 1e8)
            continue
        mu = max(mu / 3.0, 1e-8)
        rel = (cost - cn) / max(abs(cost), 1e-12)
        for k in range(n + 1):
            for i in range(4):
                xs[k, i] = xn[k, i]
        for k in range(n):
            us[k] = un[k]
            for i in range(4):
                gains[k, i] = kk[k, i]
        cost = cn
        if rel < 1e-9:
            break
    return cost, mu


def plan_tail_lqr(
    params: AcrobotParams, q: np.ndarray, r: float, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Discrete LQR of the planning weights about upright at the plan step: ``(K_d (4,),
    S_d (4, 4))`` for ``Σ (xᵀ Q x + r u²) dt`` on the linearised plan step (analytic
    Jacobians of :mod:`acrobot.derivatives`)."""
    from scipy.linalg import solve_discrete_are

    ab = np.empty((4, 5))
    _jac_into(params.as_array(), 0.0, 0.0, 0.0, 0.0, 0.0, float(dt), ab, np.empty((6, 4, 5)))
    a, b = ab[:, :4], ab[:, 4:5]
    s = solve_discrete_are(a, b, np.diag(q) * dt, np.array([[r * dt]]))
    k = np.linalg.solve(np.array([[r * dt]]) + b.T @ s @ b, b.T @ s @ a).ravel()
    return k, 0.5 * (s + s.T)
