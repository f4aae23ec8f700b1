r"""The SIMD batch kernel: ``simulate_many(..., precision="fast")``.

The same scheme as :mod:`acrobot.kernels` (RK4 with the torque and the push held over
each step, eq. (1)–(3) for the stages, clipping to the tighter limit, the convergence box,
divergence, peak torque and the elbow-angle range), computed for a *block* of :data:`LANES`
rows at once in structure-of-arrays form so that LLVM compiles each step into packed AVX
instructions, one row per vector lane.

Why a second form of the model exists
--------------------------------------
The scalar cores (:func:`acrobot.dynamics._accel`, :func:`acrobot.controllers.com_sip._comsip`,
...) call libm's ``sin``/``cos``/``atan2``, which nothing can vectorise here (pip's llvmlite
has no SVML), and they recompute the trigonometry of the state in every sub-function. The
lane functions below are the *same formulas*, line for line with the same equation numbers,
taking the trigonometry as arguments: ``sin``/``cos`` of θp and θa once per RK4 stage by the
polynomial :func:`acrobot.batch._fastmath.sincos`, ``θp + θa`` by the angle-addition identity,
and ComSip's ``sin θs, cos θs`` as ``-xc/rs, yc/rs`` (``θs = -atan2(xc, yc)``). Results
differ from the exact kernel by rounding only (fused multiply-adds, ≤ 2 ulp trigonometry):
``tests/test_simd.py`` holds both to 1e-12 relative per step and to the same outcomes. The
default engine stays the bit-exact scalar kernel; this one is opt-in.

Loop shape (what makes LLVM vectorise, checked in the assembly by ``bench/bench_simd.py``
and ``tests/test_simd.py``): the state of a block lives in one scratch vector ``s`` with a
slot of :data:`LANES` doubles per quantity (one base pointer and compile-time offsets, so no
aliasing checks are needed); every step is a few innermost loops of fixed trip count
``LANES`` over the lanes whose bodies are fully inlined straight-line float code (selects,
no calls, no integer logic); each row's fate (alive, diverged at step k) is a float mask.

Controller kinds: every kind of :data:`acrobot.kernels.CONTROL_KINDS` has a lane form here
(:data:`SIMD_KINDS`: 0 passive, 1 ComSip, 2 LQR, 3 Spong swing-up, 4 non-collocated PFL,
5 ComSip then LQR, 6 Xin-Kaneda energy swing-up then LQR). A kind added later runs on the
exact kernel until it gets one; :func:`run_rows` splits the rows between the two kernels.
A switching controller computes both its laws in every lane and selects (no branches).

Rows are grouped by (plant, controller, push) and cut into chunks (one task of the parallel
loop each); a chunk runs through :data:`LANES` lanes, and a lane whose row has finished
(diverged, stopped early, or at ``t_final``) takes the chunk's next row, so that no lane
idles behind the slowest row of a block.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange

from .. import kernels
from ..integrate import rk4_point, rk4_update
from ._fastmath import FASTMATH, atan2, sincos, vjit, wrap

__all__ = ["LANES", "SIMD_KINDS", "StopCertificate", "block_kernel", "run_rows"]

#: Rows per block (lanes of the vector loop): two AVX2/AVX-512-ymm vectors of 4 doubles.
LANES = 8
#: Most rows one task of the parallel loop runs through its lanes.
CHUNK_ROWS = 256
#: Controller kinds with a lane form (others fall back to the exact kernel).
SIMD_KINDS = (0, 1, 2, 3, 4, 5, 6)

# slots of the scratch vector s, each LANES doubles
(_THP, _THA, _DTHP, _DTHA, _U, _S1, _C1, _SA, _CA, _ALIVE, _LAST, _KFAIL, _UMAX, _AMIN, _AMAX,
 _KSTOP, _K, _ROW) = (i * LANES for i in range(18))  # fmt: skip
_NSLOT = 18
#: Length of a block's stop vector: ``[ρ_stop, t_free, S (16, row-major)]``.
STOP_LEN = 18


# ------------------------------------------------------------------ lane forms of the model
@vjit
def _sgn(v):
    """``dynamics._sgn``: sign of ``v`` (0 at 0)."""
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


@vjit
def _mass_bias(pp, s1, ca, sa, s12, dthp, dtha):
    """``dynamics._mass`` and ``dynamics._bias`` from the trigonometry: (Mpp, Mpa, Maa, bp,
    ba). ``pp`` = the first 9 entries of ``AcrobotParams.as_array()`` as a tuple."""
    lp, lcp, lca, mp, ma, ip, ia, g = pp[0], pp[2], pp[3], pp[4], pp[5], pp[6], pp[7], pp[8]
    mpp = ip + ia + mp * lcp**2 + ma * (lp**2 + lca**2 + 2.0 * lp * lca * ca)  # (1)
    mpa = ia + ma * (lca**2 + lp * lca * ca)  # (1)
    maa = ia + ma * lca**2  # (1)
    h = ma * lp * lca * sa
    bp = (
        -h * (2.0 * dthp * dtha + dtha * dtha) - (mp * lcp + ma * lp) * g * s1 - ma * lca * g * s12
    )  # (1), (3)
    ba = h * dthp * dthp - ma * lca * g * s12  # (1), (2)
    return mpp, mpa, maa, bp, ba


@vjit
def _accel(pp, s1, c1, sa, ca, dthp, dtha, tau, fx, fy):
    """``dynamics._accel`` for the 13-entry ``plant_array`` (friction included; zero
    coefficients add exact zeros), from ``sin``/``cos`` of θp and θa: (θ̈p, θ̈a) [rad/s²]."""
    s12 = s1 * ca + c1 * sa  # sin(θp + θa) by addition
    c12 = c1 * ca - s1 * sa  # cos(θp + θa)
    mpp, mpa, maa, bp, ba = _mass_bias(pp, s1, ca, sa, s12, dthp, dtha)
    lp, la = pp[0], pp[1]
    jxa = -la * c12  # tip Jacobian (dynamics._tip_jacobian)
    jya = -la * s12
    jxp = -lp * c1 + jxa
    jyp = -lp * s1 + jya
    rp = jxp * fx + jyp * fy - bp  # (3) with τp = 0 plus Jᵀ F
    ra = tau + jxa * fx + jya * fy - ba  # (2) plus Jᵀ F
    rp -= pp[9] * dthp + pp[11] * _sgn(dthp)  # joint friction of the plant
    ra -= pp[10] * dtha + pp[12] * _sgn(dtha)
    det = mpp * maa - mpa * mpa
    return (maa * rp - mpa * ra) / det, (mpp * ra - mpa * rp) / det


@vjit
def _stage(pp, thp, tha, dthp, dtha, tau, fx, fy):
    """One RK4 stage's accelerations at a state, with the polynomial trigonometry."""
    s1, c1 = sincos(thp)
    sa, ca = sincos(tha)
    return _accel(pp, s1, c1, sa, ca, dthp, dtha, tau, fx, fy)


@vjit
def _comsip(cp, kpt, kdt, kpr, kdr, literal, th_des, r_des, s1, c1, sa, ca, dthp, dtha):
    """``controllers.com_sip._comsip`` (eq. (6)–(28), with ``com._com`` and ``com._sip``
    inlined) from the trigonometry: the torque τa [N m] (26). ``literal``: the variant."""
    s12 = s1 * ca + c1 * sa
    c12 = c1 * ca - s1 * sa
    mpp, mpa, maa, bp, ba = _mass_bias(cp, s1, ca, sa, s12, dthp, dtha)  # (1)
    lp, lcp, lca, mp, ma, g = cp[0], cp[2], cp[3], cp[4], cp[5], cp[8]
    mp_v = -mpa / mpp  # (7): Mp
    bp_v = -bp / mpp  # (7): Bp
    ba_v = -ba / maa  # (6): Ba
    # com._com
    ms = mp + ma
    k1 = (mp * lcp + ma * lp) / ms
    k2 = ma * lca / ms
    xc = -(k1 * s1 + k2 * s12)  # (10)
    yc = k1 * c1 + k2 * c12  # (10)
    jxa = -k2 * c12  # (13)
    jya = -k2 * s12  # (13)
    jxp = -k1 * c1 + jxa  # (13)
    jyp = -k1 * s1 + jya  # (13)
    w12 = dthp + dtha
    hx = k1 * s1 * dthp * dthp + k2 * s12 * w12 * w12  # (12), (14)
    hy = -k1 * c1 * dthp * dthp - k2 * c12 * w12 * w12  # (12), (14)
    # com._sip
    dxc = jxp * dthp + jxa * dtha  # (11)
    dyc = jyp * dthp + jya * dtha  # (11)
    r2 = xc * xc + yc * yc
    rs = math.sqrt(r2)
    ths = -atan2(xc, yc)  # θs = -arctan(x/y) on all quadrants
    cross = xc * dyc - dxc * yc
    dths = cross / r2  # (15)
    drs = (xc * dxc + yc * dyc) / rs
    a_c = (xc * jya - yc * jxa) / r2  # (17): A
    p_c = (xc * jyp - yc * jxp) / r2  # (17): P
    o_c = (xc * hy - yc * hx) / r2 - 2.0 * cross * (xc * dxc + yc * dyc) / (r2 * r2)  # (16)-(17)
    # com_sip._comsip
    ts = -kpt * (ths - th_des) - kdt * dths  # (27)
    rs_f = -kpr * (rs - r_des) - kdr * drs  # (28)
    i_s = ms * rs * rs
    sth = -xc / rs  # sin θs
    cth = yc / rs  # cos θs
    e_lit = ms * g * sth + ms * rs * dths * drs  # (25): E, literal
    g_lit = ms * g * cth + ms * rs * dths * dths  # (22): G, literal
    e_con = -ms * g * rs * sth + 2.0 * ms * rs * drs * dths  # (25): E, consistent
    g_con = ms * g * cth - ms * rs * dths * dths  # (22): G, consistent
    e = e_lit if literal else e_con
    gg = g_lit if literal else g_con
    cafx = jxa / maa  # (19)
    cafy = jya / maa  # (19)
    cpfx = jxp / mpp  # (20)
    cpfy = jyp / mpp  # (20)
    cap = a_c * (cafx * sth - cafy * cth) + p_c * (cpfx * sth - cpfy * cth)  # (23)-(25): CAP
    bap = a_c * ba_v + p_c * bp_v  # (25): BAP
    den = a_c + mp_v * p_c  # (25)
    dda = ((e + ts) / i_s + (rs_f + gg) * cap - bap - o_c) / den  # (18), (25)
    return maa * dda + mpa * (-(mpa / mpp) * dda - bp / mpp) + ba  # (26)


@vjit
def _energy(cp, c1, c12, mpp, mpa, maa, dthp, dtha):
    """``dynamics._energy`` from ``cos θp``, ``cos(θp + θa)`` and the mass matrix: ``T + V``
    [J], ``V = 0`` at the base height."""
    lp, lcp, lca, mp, ma, g = cp[0], cp[2], cp[3], cp[4], cp[5], cp[8]
    kin = 0.5 * (mpp * dthp * dthp + 2.0 * mpa * dthp * dtha + maa * dtha * dtha)
    pot = g * ((mp * lcp + ma * lp) * c1 + ma * lca * c12)
    return kin + pot


@vjit
def _spong(cp, ke, kp, kd, s1, c1, sa, ca, tha, dthp, dtha):
    """``controllers.spong._spong`` away from its LQR region, from the trigonometry:
    collocated PFL of the elbow plus energy shaping, τa [N m] (not yet clipped)."""
    s12 = s1 * ca + c1 * sa
    c12 = c1 * ca - s1 * sa
    mpp, mpa, maa, bp, ba = _mass_bias(cp, s1, ca, sa, s12, dthp, dtha)  # (1)
    det = mpp * maa - mpa * mpa
    a2 = -mpa / det
    a3 = mpp / det
    lp, lcp, lca, mp, ma, g = cp[0], cp[2], cp[3], cp[4], cp[5], cp[8]
    e_up = (mp * lcp + ma * (lp + lca)) * g
    u_e = -ke * (_energy(cp, c1, c12, mpp, mpa, maa, dthp, dtha) - e_up) * dtha
    y = -kp * wrap(tha) - kd * dtha
    return (a2 * bp + y) / a3 + ba + u_e


@vjit
def _ncpfl(cp, kp, kd, s1, c1, sa, ca, thp, dthp, dtha):
    """``controllers.pfl._ncpfl`` from the trigonometry: τa [N m] that imposes
    ``θ̈p = -k_p θ̃p - k_d θ̇p`` through eq. (2)-(3)."""
    s12 = s1 * ca + c1 * sa
    mpp, mpa, maa, bp, ba = _mass_bias(cp, s1, ca, sa, s12, dthp, dtha)  # (1)
    v = -kp * wrap(thp) - kd * dthp
    dda = -(mpp * v + bp) / mpa  # (3) solved for θ̈a
    return mpa * v + maa * dda + ba  # (2)


@vjit
def _xk(cp, kp, kd, kv, kick, kick_energy, s1, c1, sa, ca, tha, dthp, dtha):
    """``controllers.energy._xk`` from the trigonometry: Xin and Kaneda's energy swing-up
    law with the hanging-rest kick, τa [N m]."""
    s12 = s1 * ca + c1 * sa
    c12 = c1 * ca - s1 * sa
    mpp, mpa, maa, bp, ba = _mass_bias(cp, s1, ca, sa, s12, dthp, dtha)  # (1)
    lp, lcp, lca, mp, ma, g = cp[0], cp[2], cp[3], cp[4], cp[5], cp[8]
    e_r = (mp * lcp + ma * (lp + lca)) * g
    de = _energy(cp, c1, c12, mpp, mpa, maa, dthp, dtha) - e_r
    delta = mpp * maa - mpa * mpa
    num = -(kv * dtha + kp * wrap(tha)) * delta - kd * (mpa * bp - mpp * ba)
    u = num / (de * delta + kd * mpp)
    return kick if de < -2.0 * e_r + kick_energy else u


@vjit
def _lqr(k, thp, tha, dthp, dtha):
    """``controllers.lqr._lqr``: τa = -K x̃ [N m], angles wrapped."""
    return -(k[0] * wrap(thp) + k[1] * wrap(tha) + k[2] * dthp + k[3] * dtha)


@vjit
def _cost(sm, thp, tha, dthp, dtha):
    """``controllers._quad._cost``: x̃ᵀ S x̃ with ``sm`` the 16 entries row-major."""
    x0 = wrap(thp)
    x1 = wrap(tha)
    r0 = sm[0] * x0 + sm[1] * x1 + sm[2] * dthp + sm[3] * dtha
    r1 = sm[4] * x0 + sm[5] * x1 + sm[6] * dthp + sm[7] * dtha
    r2 = sm[8] * x0 + sm[9] * x1 + sm[10] * dthp + sm[11] * dtha
    r3 = sm[12] * x0 + sm[13] * x1 + sm[14] * dthp + sm[15] * dtha
    return x0 * r0 + x1 * r1 + dthp * r2 + dtha * r3


# ------------------------------------------------------------------------ lane loops
@vjit
def _lanes_trig_box(s, ang_tol, rate_tol):
    """Trigonometry of each lane's x_k into the scratch; last sample outside the box."""
    for j in range(LANES):
        kf = s[_K + j]
        thp = s[_THP + j]
        tha = s[_THA + j]
        s1, c1 = sincos(thp)
        sa, ca = sincos(tha)
        s[_S1 + j] = s1
        s[_C1 + j] = c1
        s[_SA + j] = sa
        s[_CA + j] = ca
        inside = (
            (abs(s[_DTHP + j]) < rate_tol)
            & (abs(s[_DTHA + j]) < rate_tol)
            & (abs(wrap(thp)) < ang_tol)
            & (abs(wrap(tha)) < ang_tol)
        )  # kernels._inside
        s[_LAST + j] = kf if ((s[_ALIVE + j] > 0.0) & (not inside)) else s[_LAST + j]


@vjit
def _clip_peak(s, j, u, lim):
    """Clip lane ``j``'s torque to ``[-lim, lim]`` (``kernels._clip``: NaN stays NaN), store
    it, and update the lane's peak ``|τa|`` while it is alive."""
    u = lim if u > lim else (-lim if u < -lim else u)
    s[_U + j] = u
    au = abs(u)
    s[_UMAX + j] = au if ((s[_ALIVE + j] > 0.0) & (au > s[_UMAX + j])) else s[_UMAX + j]


@vjit
def _lanes_control(s, kind, cp, g4, literal, th_des, r_des, k4, sm, thr, q, lim):
    """Torque of every lane into the scratch (``kernels._control``), clipped, and the peak.
    The kind is tested outside the lane loops, so each loop is straight-line code; a
    switching controller computes both of its laws in every lane and selects one.
    ``q``: the further gains of kinds 3, 4 and 6 (:func:`block_kernel`)."""
    if kind == 1:
        for j in range(LANES):
            u = _comsip(cp, g4[0], g4[1], g4[2], g4[3], literal, th_des, r_des, s[_S1 + j],
                        s[_C1 + j], s[_SA + j], s[_CA + j], s[_DTHP + j], s[_DTHA + j])  # fmt: skip
            _clip_peak(s, j, u, lim)
    elif kind == 2:
        for j in range(LANES):
            u = _lqr(k4, s[_THP + j], s[_THA + j], s[_DTHP + j], s[_DTHA + j])
            _clip_peak(s, j, u, lim)
    elif kind == 5:  # controllers.switching._kernel: LQR inside x̃ᵀ S x̃ < threshold
        for j in range(LANES):
            thp = s[_THP + j]
            tha = s[_THA + j]
            dthp = s[_DTHP + j]
            dtha = s[_DTHA + j]
            uc = _comsip(cp, g4[0], g4[1], g4[2], g4[3], literal, th_des, r_des, s[_S1 + j],
                         s[_C1 + j], s[_SA + j], s[_CA + j], dthp, dtha)  # fmt: skip
            ul = _lqr(k4, thp, tha, dthp, dtha)
            u = ul if _cost(sm, thp, tha, dthp, dtha) < thr else uc
            _clip_peak(s, j, u, lim)
    elif kind == 3:  # controllers.spong._spong: LQR inside x̃ᵀ S x̃ < threshold, own clip
        ke, kp, kd, own = q[0], q[1], q[2], q[3]
        for j in range(LANES):
            thp = s[_THP + j]
            tha = s[_THA + j]
            dthp = s[_DTHP + j]
            dtha = s[_DTHA + j]
            us = _spong(cp, ke, kp, kd, s[_S1 + j], s[_C1 + j], s[_SA + j], s[_CA + j],
                        tha, dthp, dtha)  # fmt: skip
            ul = _lqr(k4, thp, tha, dthp, dtha)
            u = ul if _cost(sm, thp, tha, dthp, dtha) < thr else us
            u = own if u > own else (-own if u < -own else u)
            _clip_peak(s, j, u, lim)
    elif kind == 4:  # controllers.pfl._ncpfl
        for j in range(LANES):
            u = _ncpfl(cp, q[0], q[1], s[_S1 + j], s[_C1 + j], s[_SA + j], s[_CA + j],
                       s[_THP + j], s[_DTHP + j], s[_DTHA + j])  # fmt: skip
            _clip_peak(s, j, u, lim)
    elif kind == 6:  # controllers.energy._kernel: LQR inside x̃ᵀ S x̃ < threshold
        for j in range(LANES):
            thp = s[_THP + j]
            tha = s[_THA + j]
            dthp = s[_DTHP + j]
            dtha = s[_DTHA + j]
            ux = _xk(cp, q[0], q[1], q[2], q[3], q[4], s[_S1 + j], s[_C1 + j], s[_SA + j],
                     s[_CA + j], tha, dthp, dtha)  # fmt: skip
            ul = _lqr(k4, thp, tha, dthp, dtha)
            u = ul if _cost(sm, thp, tha, dthp, dtha) < thr else ux
            _clip_peak(s, j, u, lim)
    else:  # kind 0, passive
        for j in range(LANES):
            _clip_peak(s, j, 0.0, lim)


@vjit
def _lanes_rk4(s, pp, h, fx_on, fy_on, t_on, t_off, runaway):
    """One RK4 step with the zero-order hold for every alive lane, each at its own sample
    ``k`` (slot ``_K``): :func:`acrobot.integrate.rk4_hold_step` with the stage points and
    the update of that module and the lane form of eq. (1)-(3); the divergence test of
    :func:`acrobot.integrate.state_ok`; the push is on when ``t_on <= k h < t_off``."""
    hh = 0.5 * h
    for j in range(LANES):
        kf = s[_K + j]
        tk = kf * h
        on = (t_on <= tk) & (tk < t_off)
        fx = fx_on if on else 0.0
        fy = fy_on if on else 0.0
        thp = s[_THP + j]
        tha = s[_THA + j]
        dthp = s[_DTHP + j]
        dtha = s[_DTHA + j]
        u = s[_U + j]
        a1p, a1a = _accel(pp, s[_S1 + j], s[_C1 + j], s[_SA + j], s[_CA + j],
                          dthp, dtha, u, fx, fy)  # (1)-(3), stage 1  # fmt: skip
        y0, y1, y2, y3 = rk4_point(thp, tha, dthp, dtha, hh, dthp, dtha, a1p, a1a)
        a2p, a2a = _stage(pp, y0, y1, y2, y3, u, fx, fy)  # (1)-(3), stage 2
        z0, z1, z2, z3 = rk4_point(thp, tha, dthp, dtha, hh, y2, y3, a2p, a2a)
        a3p, a3a = _stage(pp, z0, z1, z2, z3, u, fx, fy)  # (1)-(3), stage 3
        w0, w1, w2, w3 = rk4_point(thp, tha, dthp, dtha, h, z2, z3, a3p, a3a)
        a4p, a4a = _stage(pp, w0, w1, w2, w3, u, fx, fy)  # (1)-(3), stage 4
        nthp = rk4_update(thp, h, dthp, y2, z2, w2)
        ntha = rk4_update(tha, h, dtha, y3, z3, w3)
        ndthp = rk4_update(dthp, h, a1p, a2p, a3p, a4p)
        ndtha = rk4_update(dtha, h, a1a, a2a, a3a, a4a)
        ok = (
            (abs(nthp) < math.inf)
            & (abs(ntha) < math.inf)
            & (abs(ndthp) <= runaway)
            & (abs(ndtha) <= runaway)
        )  # integrate.state_ok: finite, rates within the runaway bound (NaN fails every test)
        alive = s[_ALIVE + j] > 0.0
        s[_THP + j] = nthp if alive else thp  # a dead row keeps its first bad state
        s[_THA + j] = ntha if alive else tha
        s[_DTHP + j] = ndthp if alive else dthp
        s[_DTHA + j] = ndtha if alive else dtha
        good = alive & ok
        s[_AMIN + j] = ntha if (good & (ntha < s[_AMIN + j])) else s[_AMIN + j]
        s[_AMAX + j] = ntha if (good & (ntha > s[_AMAX + j])) else s[_AMAX + j]
        s[_KFAIL + j] = kf + 1.0 if (alive & (not ok)) else s[_KFAIL + j]
        s[_K + j] = kf + 1.0 if alive else kf
        s[_ALIVE + j] = 1.0 if good else 0.0


@vjit
def _lanes_stop(s, rho, t_free, sm, ang_tol, nf, h):
    """Stop every alive lane before its last sample ``nf``, from time ``t_free`` on, whose
    state is inside ``x̃ᵀ S x̃ < rho`` (``sm``: S row-major) and whose helicopter flag is
    already certain (:class:`StopCertificate`)."""
    for j in range(LANES):
        kf = s[_K + j]
        tha = s[_THA + j]
        v = _cost(sm, s[_THP + j], tha, s[_DTHP + j], s[_DTHA + j])
        # inside the box from here on, θa stays within ang_tol of its current turn c
        c = tha - wrap(tha)
        lo = min(s[_AMIN + j], c - ang_tol)
        hi = max(s[_AMAX + j], c + ang_tol)
        heli_certain = (s[_AMAX + j] - s[_AMIN + j] > 2.0 * math.pi) | (hi - lo <= 2.0 * math.pi)
        go = (s[_ALIVE + j] > 0.0) & (v < rho) & heli_certain & (kf < nf) & (kf * h >= t_free)
        s[_KSTOP + j] = kf if go else s[_KSTOP + j]
        s[_ALIVE + j] = 0.0 if go else s[_ALIVE + j]


# ------------------------------------------------------------------------ one chunk
@vjit
def _load(s, j, x0s, r):
    """Put row ``r`` of ``x0s`` into lane ``j`` at sample 0."""
    s[_THP + j] = x0s[r, 0]
    s[_THA + j] = x0s[r, 1]
    s[_DTHP + j] = x0s[r, 2]
    s[_DTHA + j] = x0s[r, 3]
    s[_ALIVE + j] = 1.0
    s[_LAST + j] = -1.0
    s[_KFAIL + j] = -1.0
    s[_UMAX + j] = 0.0
    s[_AMIN + j] = x0s[r, 1]
    s[_AMAX + j] = x0s[r, 1]
    s[_KSTOP + j] = -1.0
    s[_K + j] = 0.0
    s[_ROW + j] = float(r)


@njit(cache=True, fastmath=set(FASTMATH), error_model="numpy", boundscheck=False)
def block_kernel(
    p, kind, cdata, lim, push, x0s, start, end, n, dt, runaway, ang_tol, rate_tol, rec_every,
    xrec, urec, res, stop,
):  # fmt: skip
    """Integrate rows ``start:end`` of ``x0s`` (N, 4) for ``n`` steps through :data:`LANES`
    lanes: a lane whose row has finished (last sample reached, diverged or stopped) takes
    the next row, so lanes do not idle behind a block's slowest row.

    ``p`` (13,) plant, ``(kind, cdata, lim)`` controller, ``push`` (4,) of these rows;
    ``xrec`` (N, n_rec, 4) and ``urec`` (N, n_rec), pre-filled with NaN, receive every
    ``rec_every``-th sample as in :mod:`acrobot.kernels`; ``res`` (N, 10) receives per row
    ``x_final (4), k_fail, last_out, umax, θa min, θa max, k_stop`` (floats). ``stop``
    (:data:`STOP_LEN`,): early stopping when ``ρ_stop > 0`` (:class:`StopCertificate`);
    ``k_stop`` is the sample where a row stopped (-1: it ran to the end or diverged).
    """
    s = np.zeros(_NSLOT * LANES)
    nxt = start
    for j in range(LANES):
        if nxt < end:
            _load(s, j, x0s, nxt)
            nxt += 1
        else:
            s[_ROW + j] = -1.0  # idle lane (not alive)
    pp = (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12])
    # controller parameters as loop-invariant scalars (layouts of the kernel_spec()s)
    m = cdata.shape[0]
    c = np.zeros(37)
    c[: min(m, 37)] = cdata[: min(m, 37)]
    cp = (c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8])
    g4 = (c[9], c[10], c[11], c[12])
    literal = c[13] == 0.0
    th_des = c[14]
    r_des = c[15]
    if kind == 3 or kind == 6:  # [p (9), K (4), S (16), gains..., threshold at 32, ...]
        k4 = (c[9], c[10], c[11], c[12])
        sm = (c[13], c[14], c[15], c[16], c[17], c[18], c[19], c[20],
              c[21], c[22], c[23], c[24], c[25], c[26], c[27], c[28])  # fmt: skip
        thr = c[32]
    else:  # kind 5: [ComSip (16), K (4), S (16), threshold]; kind 2: [K (4)]
        k4 = (c[16], c[17], c[18], c[19])
        sm = (c[20], c[21], c[22], c[23], c[24], c[25], c[26], c[27],
              c[28], c[29], c[30], c[31], c[32], c[33], c[34], c[35])  # fmt: skip
        thr = c[36]
    if kind == 2:
        k4 = (c[0], c[1], c[2], c[3])
    # further gains: Spong (k_e, k_p, k_d, own limit), NCPFL (k_p, k_d), Xin-Kaneda
    # (k_P, k_D, k_V, kick, kick_energy); the layouts of their kernel_spec()s
    if kind == 3:
        q = (c[29], c[30], c[31], c[33], 0.0)
    elif kind == 4:
        q = (c[9], c[10], 0.0, 0.0, 0.0)
    else:
        q = (c[29], c[30], c[31], c[33], c[34])
    fx_on, fy_on, t_on, t_off = push[0], push[1], push[2], push[3]
    rho, t_free = stop[0], stop[1]
    ssm = (stop[2], stop[3], stop[4], stop[5], stop[6], stop[7], stop[8], stop[9], stop[10],
           stop[11], stop[12], stop[13], stop[14], stop[15], stop[16], stop[17])  # fmt: skip
    nf = float(n)
    active = min(end - start, LANES)
    while active > 0:
        _lanes_trig_box(s, ang_tol, rate_tol)
        _lanes_control(s, kind, cp, g4, literal, th_des, r_des, k4, sm, thr, q, lim)
        if rec_every > 0:
            for j in range(LANES):
                k = int(s[_K + j])
                r = int(s[_ROW + j])
                if r >= 0 and s[_ALIVE + j] > 0.0 and k % rec_every == 0:
                    jr = k // rec_every
                    xrec[r, jr, 0] = s[_THP + j]
                    xrec[r, jr, 1] = s[_THA + j]
                    xrec[r, jr, 2] = s[_DTHP + j]
                    xrec[r, jr, 3] = s[_DTHA + j]
                    urec[r, jr] = s[_U + j]
        if rho > 0.0:
            _lanes_stop(s, rho, t_free, ssm, ang_tol, nf, dt)
        for j in range(LANES):  # a lane at its last sample is done after its box and torque
            if s[_K + j] >= nf:
                s[_ALIVE + j] = 0.0
        _lanes_rk4(s, pp, dt, fx_on, fy_on, t_on, t_off, runaway)
        for j in range(LANES):
            r = int(s[_ROW + j])
            if r >= 0 and s[_ALIVE + j] == 0.0:
                res[r, 0] = s[_THP + j]
                res[r, 1] = s[_THA + j]
                res[r, 2] = s[_DTHP + j]
                res[r, 3] = s[_DTHA + j]
                res[r, 4] = s[_KFAIL + j]
                res[r, 5] = s[_LAST + j]
                res[r, 6] = s[_UMAX + j]
                res[r, 7] = s[_AMIN + j]
                res[r, 8] = s[_AMAX + j]
                res[r, 9] = s[_KSTOP + j]
                if nxt < end:
                    _load(s, j, x0s, nxt)
                    nxt += 1
                else:
                    s[_ROW + j] = -1.0
                    active -= 1


@njit(parallel=True, cache=True, error_model="numpy", boundscheck=False)
def _simd_kernel(
    p_rows, b_p, kinds, data, lims, b_c, pushes, b_q, starts, ends, x0s, n, dt, runaway,
    ang_tol, rate_tol, rec_every, xrec, urec, res, stops,
):  # fmt: skip
    """All chunks in parallel: chunk ``b`` (rows ``starts[b]:ends[b]`` of ``x0s``) uses plant
    ``p_rows[b_p[b]]``, controller ``[b_c[b]]`` and push ``pushes[b_q[b]]``."""
    for b in prange(starts.shape[0]):
        c = b_c[b]
        block_kernel(
            p_rows[b_p[b]], kinds[c], data[c], lims[c], pushes[b_q[b]], x0s, starts[b],
            ends[b], n, dt, runaway, ang_tol, rate_tol, rec_every, xrec, urec, res, stops[b],
        )  # fmt: skip


# --------------------------------------------------------------------- Python side
#: Switching kinds whose LQR is in charge inside their own region, for
#: :meth:`StopCertificate.stop_vector`: kind -> (offset of K, of S, of the threshold, of
#: the controller's own torque limit or None) in its ``kernel_spec()`` data.
_SWITCH_LAYOUT = {5: (16, 20, 36, None), 3: (9, 13, 32, 33), 6: (9, 13, 32, None)}


@dataclass(frozen=True, eq=False)
class StopCertificate:
    """A verified region of attraction of a catch controller: rows inside it stop early.

    The certificate asserts (it is the caller's proof, e.g. an LQR region-of-attraction
    estimate verified under the torque limit): for the plant ``params`` under ``catch``
    (an :class:`~acrobot.controllers.LQR`, torque clipped to ``torque_limit``), every sublevel
    set ``{x̃ᵀ S x̃ < c}``, ``0 < c ≤ rho``, is forward invariant for the simulated closed loop
    (RK4, zero-order hold, the run's ``dt``) and its trajectories converge to upright
    (``x̃``: angles wrapped to (-π, π]).

    A row then stops at the first sample where, with no push still to come,

    - its controller is the catch controller there: the same kind-2 gain ``K``, or a
      switching controller (:class:`~acrobot.controllers.ComSipThenLQR`,
      :class:`~acrobot.controllers.EnergyLQR`, :class:`~acrobot.controllers.SpongSwingUp`)
      with that ``K`` whose own LQR region contains the certified set; its plant is
      ``params``; its torque limit (with a controller's own, Spong's) is ``torque_limit``
      or the set's torque bound ``√(ρ Kᵀ S⁻¹ K)`` is below both limits;
    - ``x̃ᵀ S x̃ < ρ_stop = min(ρ, ρ_box)``, with ``ρ_box`` the largest level whose set lies
      inside the convergence box (``min_i b_i² / (S⁻¹)_ii``, ``b`` the box half-widths):
      from there the state never leaves the box, so the last sample outside it (the settle
      time) and the convergence flag are those of the full run;
    - its helicopter flag is already decided (θa stays within the box's angle of its
      current turn from then on).

    Stopped rows keep the state where they stopped as ``x_final`` (not ``t_final``'s) and
    their peak torque and θa range up to the stop; ``simulate_many`` reports them in
    ``info["t_stopped"]``. Diverged rows stop anyway.

    Parameters
    ----------
    params : AcrobotParams
    catch : LQR
    S : ndarray, shape (4, 4)
        Symmetric positive definite.
    rho : float
        Certified level (> 0).
    torque_limit : float or None
        Limit the certificate was verified under [N m]; None for none.
    """

    params: object
    catch: object
    S: np.ndarray
    rho: float
    torque_limit: float | None = None

    def __post_init__(self) -> None:
        s = np.asarray(self.S, dtype=np.float64)
        if s.shape != (4, 4) or not np.allclose(s, s.T) or np.linalg.eigvalsh(s).min() <= 0:
            raise ValueError("S must be a symmetric positive definite 4 x 4 matrix")
        if not (math.isfinite(float(self.rho)) and float(self.rho) > 0):
            raise ValueError(f"rho must be positive and finite, got {self.rho}")
        spec = kernels.controller_spec(self.catch)
        if spec is None or spec[0] != 2:
            raise ValueError("the catch controller must be an LQR (kind 2)")
        object.__setattr__(self, "S", s)
        object.__setattr__(self, "rho", float(self.rho))

    def stop_vector(self, p_row, spec, lim, push, ang_tol, rate_tol) -> np.ndarray:
        """The block stop vector ``[ρ_stop, t_free, S]`` (:data:`STOP_LEN`) for rows of plant
        ``p_row`` (13,), controller ``spec`` = (kind, data, limit) with effective limit
        ``lim``, push ``(Fx, Fy, t_start, t_end)``; ``ρ_stop = 0`` when it does not apply."""
        vec = np.zeros(STOP_LEN)
        vec[2:] = self.S.ravel()
        k_cert = kernels.controller_spec(self.catch)[1][:4]
        kind, data = spec[0], spec[1]
        if not np.array_equal(np.asarray(p_row), self.params.plant_array()):
            return vec
        s_inv = np.linalg.inv(self.S)
        if kind == 2:
            same = np.array_equal(data[:4], k_cert)
        elif kind in _SWITCH_LAYOUT:  # LQR first inside its own region x̃ᵀ S_c x̃ < threshold
            i_k, i_s, i_thr, i_own = _SWITCH_LAYOUT[kind]
            s_c = data[i_s : i_s + 16].reshape(4, 4)
            # {V < ρ} ⊂ {V_c < threshold} iff ρ λmax(S⁻¹ S_c) ≤ threshold
            lam = np.max(np.real(np.linalg.eigvals(s_inv @ s_c)))
            same = np.array_equal(data[i_k : i_k + 4], k_cert) and self.rho * lam < data[i_thr]
            if i_own is not None:  # a limit of the controller's own (Spong's)
                lim = min(lim, float(data[i_own]))
        else:
            same = False
        cert_lim = math.inf if self.torque_limit is None else float(self.torque_limit)
        bound = math.sqrt(self.rho * float(k_cert @ s_inv @ k_cert))  # max |K x̃| on the set
        if not same or not (lim == cert_lim or bound < min(lim, cert_lim)):
            return vec
        b = np.array([ang_tol, ang_tol, rate_tol, rate_tol])
        rho_box = float(np.min(b**2 / np.diag(s_inv)))
        vec[0] = min(self.rho, rho_box) * (1.0 - 1e-9)  # margin for the rounding of x̃ᵀ S x̃
        t_on, t_off = float(push[2]), float(push[3])
        vec[1] = 0.0 if not math.isfinite(t_on) else max(t_off, 0.0)
        return vec


def run_rows(
    p_rows: np.ndarray,
    p_idx: np.ndarray,
    specs: list[tuple[int, np.ndarray, float]],
    c_idx: np.ndarray,
    pushes: np.ndarray,
    q_idx: np.ndarray,
    x0s: np.ndarray,
    n: int,
    dt: float,
    runaway: float,
    ang_tol: float,
    rate_tol: float,
    rec_every: int,
    torque_limit: float,
    out: dict[str, np.ndarray] | None = None,
    certificate: StopCertificate | None = None,
) -> dict[str, np.ndarray]:
    """:func:`acrobot.kernels.run_rows` on the SIMD kernel: same arguments, same
    outputs (to rounding; module docstring). Rows whose controller kind is not in
    :data:`SIMD_KINDS` run on the exact kernel.

    With ``certificate``, rows that enter its region with its catch controller in charge
    stop there (:class:`StopCertificate`); ``out["k_stop"]`` (created if missing) receives
    the sample index where each row stopped, -1 for rows simulated to the end."""
    rows = x0s.shape[0]
    if out is None:
        out = kernels.empty_outputs(rows, n // rec_every + 1 if rec_every > 0 else 0)
    if "k_stop" not in out:
        out["k_stop"] = np.empty(rows, dtype=np.int64)
    out["k_stop"][:] = -1
    p_idx = np.asarray(p_idx, dtype=np.int64)
    c_idx = np.asarray(c_idx, dtype=np.int64)
    q_idx = np.asarray(q_idx, dtype=np.int64)
    kinds = np.array([s[0] for s in specs], dtype=np.int64)
    fast = np.isin(kinds[c_idx], SIMD_KINDS)
    slow = np.flatnonzero(~fast)
    if slow.size:
        sub = kernels.run_rows(
            p_rows, p_idx[slow], specs, c_idx[slow], pushes, q_idx[slow], x0s[slow], n, dt,
            runaway, ang_tol, rate_tol, rec_every, torque_limit,
        )  # fmt: skip
        for key, v in sub.items():
            out[key][slow] = v
    idx = np.flatnonzero(fast)
    if idx.size:
        _run_fast(
            p_rows, p_idx, specs, c_idx, pushes, q_idx, x0s, idx, n, dt, runaway, ang_tol,
            rate_tol, rec_every, torque_limit, out, certificate,
        )  # fmt: skip
    return out


def _run_fast(
    p_rows, p_idx, specs, c_idx, pushes, q_idx, x0s, idx, n, dt, runaway, ang_tol, rate_tol,
    rec_every, torque_limit, out, certificate,
) -> None:  # fmt: skip
    """Sort rows ``idx`` by (plant, controller, push), cut each group into chunks of at most
    :data:`CHUNK_ROWS` rows (one task of the parallel loop each), run, scatter back."""
    kinds, data, lims = kernels.pack_specs(specs, torque_limit)
    key = np.stack([p_idx[idx], c_idx[idx], q_idx[idx]], axis=1)
    order = np.lexsort(key.T[::-1])
    idx = idx[order]
    key = key[order]
    g0 = np.flatnonzero(np.r_[True, np.any(key[1:] != key[:-1], axis=1)])
    g1 = np.r_[g0[1:], idx.size]
    # chunks small enough for both threads to share the work, large enough to refill lanes
    size = int(min(CHUNK_ROWS, max(LANES, -(-idx.size // (8 * numba.get_num_threads())))))
    bounds = [(a, min(a + size, e)) for g, e in zip(g0, g1, strict=True) for a in range(g, e, size)]
    starts = np.array([b[0] for b in bounds], dtype=np.int64)
    ends = np.array([b[1] for b in bounds], dtype=np.int64)
    b_key = key[starts]
    nb = starts.size
    n_rec = n // rec_every + 1 if rec_every > 0 else 0
    rows = idx.size
    xrec = np.full((rows, n_rec, 4), np.nan)
    urec = np.full((rows, n_rec), np.nan)
    res = np.empty((rows, 10))
    stops = np.zeros((nb, STOP_LEN))
    if certificate is not None:
        cache: dict[tuple[int, int, int], np.ndarray] = {}
        for b, (ip, ic, iq) in enumerate(b_key):
            k = (int(ip), int(ic), int(iq))
            if k not in cache:
                cache[k] = certificate.stop_vector(
                    p_rows[ip], specs[ic], lims[ic], pushes[iq], ang_tol, rate_tol
                )
            stops[b] = cache[k]
    with numba.parallel_chunksize(1):  # dynamic scheduling, one chunk of rows at a time
        _simd_kernel(
            np.ascontiguousarray(p_rows, dtype=np.float64), np.ascontiguousarray(b_key[:, 0]),
            kinds, data, lims, np.ascontiguousarray(b_key[:, 1]),
            np.ascontiguousarray(pushes, dtype=np.float64), np.ascontiguousarray(b_key[:, 2]),
            starts.astype(np.int64), ends.astype(np.int64),
            np.ascontiguousarray(x0s[idx], dtype=np.float64), int(n), float(dt),
            float(runaway), float(ang_tol), float(rate_tol), int(rec_every), xrec, urec, res, stops,
        )  # fmt: skip
    out["k_stop"][idx] = res[:, 9].astype(np.int64)
    out["x_final"][idx] = res[:, :4]
    out["k_fail"][idx] = res[:, 4].astype(np.int64)
    out["last_out"][idx] = res[:, 5].astype(np.int64)
    out["max_abs_torque"][idx] = res[:, 6]
    out["tha_min"][idx] = res[:, 7]
    out["tha_max"][idx] = res[:, 8]
    if n_rec:
        out["x"][idx] = xrec
        out["u"][idx] = urec


# ------------------------------------------------------------------- vectorisation check
def block_asm() -> str:
    """Assembly of :func:`block_kernel` (float64 arrays, int64 kind/n/rec_every), compiled
    afresh without the cache (numba does not keep the assembly of cached code)."""
    twin = njit(cache=False, fastmath=set(FASTMATH), error_model="numpy", boundscheck=False)(
        block_kernel.py_func
    )
    f2 = "float64[:, ::1]"
    f3 = "float64[:, :, ::1]"
    sig = (
        f"void(float64[::1], int64, float64[::1], float64, float64[::1], {f2}, int64, int64,"
        f" int64, float64, float64, float64, float64, int64, {f3}, {f2}, {f2}, float64[::1])"
    )
    twin.compile(sig)
    return twin.inspect_asm(twin.signatures[0])


def asm_census(asm: str) -> dict[str, int]:
    """Count floating-point instructions in ``asm`` by kind: ``packed_zmm``, ``packed_ymm``,
    ``packed_xmm`` (``v...pd`` on 512-, 256-, 128-bit registers), ``scalar`` (``v...sd``),
    ``fma_zmm``/``fma_ymm`` (packed fused multiply-adds) and ``calls``."""
    import re

    pd = re.findall(r"^\s+(v\w+pd)\s+([^\n]*)$", asm, flags=re.M)
    return {
        "packed_zmm": sum("%zmm" in ops for _, ops in pd),
        "packed_ymm": sum("%ymm" in ops and "%zmm" not in ops for _, ops in pd),
        "packed_xmm": sum("%xmm" in ops and "mm" not in ops.replace("%xmm", "") for _, ops in pd),
        "fma_zmm": sum(op.startswith("vf") and "%zmm" in ops for op, ops in pd),
        "fma_ymm": sum(op.startswith("vf") and "%ymm" in ops for op, ops in pd),
        "scalar": len(re.findall(r"^\s+v\w+sd\s", asm, flags=re.M)),
        "calls": len(re.findall(r"^\s+call", asm, flags=re.M)),
    }
