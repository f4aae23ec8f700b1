r"""One integrator step: classical RK4 over one step ``h`` of eq. (1)–(3), inputs held.

Every fixed-step path of the package (the reference loop of :func:`acrobot.simulate`, the
compiled kernels of :mod:`acrobot.kernels`, :mod:`acrobot.batch.metrics` and
:mod:`acrobot.batch.perturbed`, and the Gymnasium environment) advances the state with
:func:`rk4_hold_step` and decides a divergence with :func:`state_ok`, so they all do the same
floating-point operations in the same order and agree bit for bit.

With ``x = (θp, θa, θ̇p, θ̇a)`` and ``f(x) = (θ̇p, θ̇a, θ̈p, θ̈a)`` from
:func:`acrobot.dynamics._accel_tq` under inputs held over the step (zero-order hold):

.. math::

    k_1 = f(x),\quad k_2 = f(x + \tfrac h2 k_1),\quad k_3 = f(x + \tfrac h2 k_2),\quad
    k_4 = f(x + h k_3),\qquad x^+ = x + \tfrac h6 (k_1 + 2 k_2 + 2 k_3 + k_4).

The two formulas, the stage point :func:`rk4_point` and the update :func:`rk4_update`, are
separate so that a loop whose input changes between stages (``simulate(zoh=False)``
re-evaluates a Python controller at each stage) uses the same ones.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ._jit import jit
from .dynamics import _accel_tq

__all__ = [
    "steps",
    "rk4_hold_step",
    "rk4_point",
    "rk4_update",
    "rk4_step_reevaluated",
    "state_ok",
]


def steps(t_final: float, dt: float) -> int:
    """Number of fixed steps ``n`` of ``dt`` [s] in a run of ``t_final`` [s]: the nearest
    whole number to ``t_final / dt`` (Python's ``round``, halves to even), so a ``dt`` that
    does not divide ``t_final`` ends the run at ``n dt``, within ``dt / 2`` of ``t_final``.
    Every fixed-step path of the package counts its steps with this function."""
    return int(round(t_final / dt))


@jit
def rk4_point(thp, tha, dthp, dtha, c, vp, va, ap, aa):
    """Stage point ``x + c k`` [rad, rad/s] of the state ``x`` with the slope
    ``k = (vp, va, ap, aa)`` [rad/s, rad/s²] of the previous stage and ``c`` [s] = ``h/2``
    or ``h``."""
    return thp + c * vp, tha + c * va, dthp + c * ap, dtha + c * aa


@jit
def rk4_update(x, h, k1, k2, k3, k4):
    """One component of the RK4 update ``x + (h/6)(k1 + 2 k2 + 2 k3 + k4)`` (step ``h`` [s])."""
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@jit
def rk4_hold_step(p, thp, tha, dthp, dtha, tau_p, tau_a, fx, fy, h):
    """One classical RK4 step of ``h`` [s] of eq. (1)–(3) with the inputs held over it.

    Parameters
    ----------
    p : ndarray, shape (13,) or (9,)
        ``AcrobotParams.plant_array()`` (with joint friction) or ``as_array()``.
    thp, tha, dthp, dtha : float
        State at the start of the step [rad, rad, rad/s, rad/s].
    tau_p, tau_a : float
        Passive-joint (a disturbance; 0 for the paper's plant) and elbow torques [N m].
    fx, fy : float
        Force at the tip [N].
    h : float
        Step [s].

    Returns
    -------
    (thp, tha, dthp, dtha) : tuple of float
        State after the step.
    """
    hh = 0.5 * h
    a1p, a1a = _accel_tq(p, thp, tha, dthp, dtha, tau_p, tau_a, fx, fy)  # (1)-(3)
    y0, y1, y2, y3 = rk4_point(thp, tha, dthp, dtha, hh, dthp, dtha, a1p, a1a)
    a2p, a2a = _accel_tq(p, y0, y1, y2, y3, tau_p, tau_a, fx, fy)  # (1)-(3)
    z0, z1, z2, z3 = rk4_point(thp, tha, dthp, dtha, hh, y2, y3, a2p, a2a)
    a3p, a3a = _accel_tq(p, z0, z1, z2, z3, tau_p, tau_a, fx, fy)  # (1)-(3)
    w0, w1, w2, w3 = rk4_point(thp, tha, dthp, dtha, h, z2, z3, a3p, a3a)
    a4p, a4a = _accel_tq(p, w0, w1, w2, w3, tau_p, tau_a, fx, fy)  # (1)-(3)
    return (
        rk4_update(thp, h, dthp, y2, z2, w2),
        rk4_update(tha, h, dtha, y3, z3, w3),
        rk4_update(dthp, h, a1p, a2p, a3p, a4p),
        rk4_update(dtha, h, a1a, a2a, a3a, a4a),
    )


def rk4_step_reevaluated(
    p: np.ndarray,
    x: np.ndarray,
    t: float,
    h: float,
    tau_a: float,
    torque: Callable[[float, np.ndarray], float],
    fx: float,
    fy: float,
) -> np.ndarray:
    """One RK4 step of ``h`` [s] from ``x`` (4,) at ``t`` [s] whose elbow torque is
    re-evaluated at each stage (the continuous closed loop), the tip force held.

    The stages and the update of :func:`rk4_hold_step`, with ``tau_a`` [N m] (the torque at
    ``(t, x)``) for the first stage and ``torque(t + h/2, ·)``, ``torque(t + h/2, ·)``,
    ``torque(t + h, ·)`` [N m] at the stage points for the others; no passive-joint torque.
    Returns the state after the step, shape (4,).
    """
    thp, tha, dthp, dtha = x[0], x[1], x[2], x[3]
    hh = 0.5 * h
    a1p, a1a = _accel_tq(p, thp, tha, dthp, dtha, 0.0, tau_a, fx, fy)  # (1)-(3)
    y = rk4_point(thp, tha, dthp, dtha, hh, dthp, dtha, a1p, a1a)
    a2p, a2a = _accel_tq(p, *y, 0.0, torque(t + hh, np.array(y)), fx, fy)  # (1)-(3)
    z = rk4_point(thp, tha, dthp, dtha, hh, y[2], y[3], a2p, a2a)
    a3p, a3a = _accel_tq(p, *z, 0.0, torque(t + hh, np.array(z)), fx, fy)  # (1)-(3)
    w = rk4_point(thp, tha, dthp, dtha, h, z[2], z[3], a3p, a3a)
    a4p, a4a = _accel_tq(p, *w, 0.0, torque(t + h, np.array(w)), fx, fy)  # (1)-(3)
    return np.array(
        [
            rk4_update(thp, h, dthp, y[2], z[2], w[2]),
            rk4_update(tha, h, dtha, y[3], z[3], w[3]),
            rk4_update(dthp, h, a1p, a2p, a3p, a4p),
            rk4_update(dtha, h, a1a, a2a, a3a, a4a),
        ]
    )


@jit
def state_ok(thp, tha, dthp, dtha, runaway):
    """True when the state is finite and both joint rates are at most ``runaway`` [rad/s]
    in magnitude; False marks a divergence."""
    return (
        math.isfinite(thp)
        and math.isfinite(tha)
        and math.isfinite(dthp)
        and math.isfinite(dtha)
        and abs(dthp) <= runaway
        and abs(dtha) <= runaway
    )
