r"""The equivalent tangential and radial forces at the Acrobot's CoM (paper sec. III, end).

The paper's "torque about the base link ... for the input defined in (26) ... divided by the
instantaneous length of the CoM, rs", in two readings (:func:`com_forces`): the **realised**
force on the CoM point beyond gravity (the default, what the Kapitza analysis of
:mod:`acrobot.analysis.kapitza.acrobot` uses) and the controller's own **commanded** virtual
forces. The reading is ``docs/reading.md`` ("The Kapitza argument").

Conventions are those of :mod:`acrobot.conventions` and :mod:`acrobot.com`: θs from the upward
vertical, counter-clockwise positive, CoM at ``rs (-sin θs, cos θs)``. Polar unit vectors
``e_r = (-sin θs, cos θs)`` (outward) and ``e_θ = (-cos θs, -sin θs)`` (direction of
increasing θs). Gravity ``(0, -ms g)`` has components ``-ms g cos θs`` along ``e_r`` and
``+ms g sin θs`` along ``e_θ``: its torque about the base on the CoM point is
``x Fy - y Fx = (-rs sin θs)(-ms g) = +ms g rs sin θs``, pushing the CoM away from upright.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..._jit import jit
from ...com import com_jit, sip_jit
from ...controllers.base import Controller, Saturated
from ...controllers.com_sip import VARIANTS, ComSip, _comsip
from ...dynamics import accel_jit
from ...simulate import Trajectory

__all__ = ["FORCE_KINDS", "com_forces"]

#: Readings of the equivalent CoM forces accepted by :func:`com_forces`.
FORCE_KINDS: tuple[str, ...] = ("realised", "commanded")

_LP, _LA, _LCP, _LCA, _MP, _MA, _IP, _IA, _G = range(9)


@jit
def _realised_forces(p, t, x, u, push):
    """F_t, F_r [N] at each sample: the base reaction (plus any push) on the CoM point."""
    n = x.shape[0]
    ft = np.empty(n)
    fr = np.empty(n)
    ms = p[_MP] + p[_MA]
    g = p[_G]
    for k in range(n):
        thp, tha, dthp, dtha = x[k, 0], x[k, 1], x[k, 2], x[k, 3]
        fx, fy = 0.0, 0.0
        if push[2] <= t[k] < push[3]:
            fx, fy = push[0], push[1]
        ddp, dda = accel_jit(p, thp, tha, dthp, dtha, u[k], fx, fy)  # (1)-(3)
        ths, rs, dths, drs, a_c, p_c, o_c, xc, yc, jxp, jxa, jyp, jya = sip_jit(
            p, thp, tha, dthp, dtha
        )  # (10)-(17)
        hx, hy = com_jit(p, thp, tha, dthp, dtha)[6:8]  # (12): J̇ q̇
        ddths = a_c * dda + p_c * ddp + o_c  # (17)
        dxc = jxp * dthp + jxa * dtha  # (11)
        dyc = jyp * dthp + jya * dtha  # (11)
        ddxc = jxp * ddp + jxa * dda + hx  # (12)
        ddyc = jyp * ddp + jya * dda + hy  # (12)
        ddrs = (dxc * dxc + dyc * dyc + xc * ddxc + yc * ddyc) / rs - drs * drs / rs
        # torque about the base beyond gravity, divided by rs: d/dt(ms rs² θ̇s)/rs - ms g s(θs)
        ft[k] = ms * (rs * ddths + 2.0 * drs * dths) - ms * g * math.sin(ths)
        fr[k] = ms * (ddrs - rs * dths * dths) + ms * g * math.cos(ths)
    return ft, fr


@jit
def _commanded_forces(p, kpt, kdt, kpr, kdr, variant, th_des, r_des, x):
    """F_t = (E + Ts)/rs and F_r = Rs + G [N] of the controller's own terms."""
    n = x.shape[0]
    ft = np.empty(n)
    fr = np.empty(n)
    for k in range(n):
        thp, tha, dthp, dtha = x[k, 0], x[k, 1], x[k, 2], x[k, 3]
        ts, rs_f, e, gg = _comsip(
            p, kpt, kdt, kpr, kdr, variant, th_des, r_des, thp, tha, dthp, dtha
        )[3:7]  # (27): Ts, (28): Rs, (25): E, (22): G, per variant
        rs = sip_jit(p, thp, tha, dthp, dtha)[1]  # (10)-(11)
        ft[k] = (e + ts) / rs  # (18): Is θ̈s,des / rs
        fr[k] = rs_f + gg  # (21)-(22): magnitude of the virtual radial force
    return ft, fr


def _unwrap_comsip(controller: Any) -> ComSip:
    inner = controller
    while isinstance(inner, Saturated):
        inner = inner.inner
    if not isinstance(inner, ComSip):
        raise ValueError(
            f"kind='commanded' needs the ComSip controller of the run, got {controller!r}"
        )
    return inner


def com_forces(
    traj: Trajectory, controller: Controller | None = None, kind: str = "realised"
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Equivalent tangential and radial forces at the CoM, ``(F_t, F_r)`` [N], shape (n,).

    Two readings of the paper's "torque about the base link ... for the input defined in (26)
    ... divided by the instantaneous length of the CoM, rs":

    ``"realised"``
        The force the rest of the world exerts on the CoM point beyond gravity, i.e. what
        produces the CoM's actual polar motion. With ``Ls = ms rs² θ̇s`` the angular momentum
        of the CoM point about the base,

        ``τ_base = dLs/dt - ms g rs s(θs)``,  ``F_t = τ_base / rs = ms (rs θ̈s + 2 ṙs θ̇s) -
        ms g s(θs)``,  ``F_r = ms (r̈s - rs θ̇s²) + ms g c(θs)``.

        The accelerations come from the dynamics, not from finite differences: ``q̈`` from the
        forward dynamics with the trajectory's own torque ``u[k]`` (the torque applied from
        ``t[k]``, so these are the right-hand limits under the zero-order hold), θ̈s from
        eq. (17) and r̈s from eq. (12), ``r̈s = (|ẋc|² + xc ẍc + yc ÿc)/rs - ṙs²/rs``.
        By Newton (``ms a_c = F_base + ms g + F_push``) these are the base reaction (plus the
        tip push, if the run has one) projected on ``e_θ`` and ``e_r``. As ``τp = 0``, the
        total angular momentum about the base changes only by the gravity torque, so
        ``τ_base = -dH_rel/dt``: the tangential force at the CoM is the rate at which the
        links' angular momentum *about the CoM* is given up (the spinning active link acting
        as a reaction wheel).
    ``"commanded"``
        The controller's own virtual forces: ``F_t = (E + Ts) / rs = Is θ̈s,des / rs`` (eq. 18)
        and ``F_r = Rs + G`` (the magnitude of the radial virtual force of eq. 21-22), with
        ``Ts, Rs`` from eq. (27)-(28) and ``E, G`` of the controller's variant (docs/reading.md),
        evaluated on the controller's model ``controller.params``. Needs ``controller``, the
        :class:`~acrobot.controllers.ComSip` of the run (or a ``Saturated`` around it).

    Parameters
    ----------
    traj : Trajectory
        The run, ``n`` samples.
    controller : ComSip, optional
        Only for ``kind="commanded"``.
    kind : {"realised", "commanded"}

    Returns
    -------
    F_t, F_r : ndarray, shape (n,)
        Tangential force along ``e_θ`` (direction of increasing θs) and radial force along
        ``e_r`` (outward) [N].
    """
    if kind not in FORCE_KINDS:
        raise ValueError(f"unknown force kind {kind!r} (choose from {', '.join(FORCE_KINDS)})")
    x = np.ascontiguousarray(traj.x, dtype=float)
    if x.ndim != 2 or x.shape[1] != 4 or x.shape[0] < 1:
        raise ValueError(f"trajectory states must have shape (n, 4), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("trajectory states must be finite (a diverged run?)")
    if kind == "realised":
        u = np.ascontiguousarray(traj.u, dtype=float)
        t = np.ascontiguousarray(traj.t, dtype=float)
        if u.shape != (x.shape[0],) or t.shape != (x.shape[0],):
            raise ValueError("trajectory t, x and u must have the same number of samples")
        push = traj.push
        pa = (
            np.array([0.0, 0.0, math.inf, math.inf])
            if push is None
            else np.array([push.fx, push.fy, push.t_start, push.t_end])
        )
        return _realised_forces(traj.params.as_array(), t, x, u, pa)
    if controller is None:
        raise ValueError("kind='commanded' needs the controller of the run")
    c = _unwrap_comsip(controller)
    return _commanded_forces(
        c.params.as_array(), *c.gains, VARIANTS[c.variant], c.theta_des, c.r_des, x
    )
