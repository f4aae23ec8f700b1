"""Lane forms of the model and of the controllers: the formulas of :mod:`acrobot.dynamics`
and of each controller's compiled core, line for line with the same equation numbers,
taking the trigonometry as arguments so that a loop over lanes vectorises
(:mod:`acrobot.batch.simd`, "Why a second form of the model exists")."""

from __future__ import annotations

import math

from .._fastmath import atan2, sincos, vjit, wrap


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
def _accel_tq(pp, s1, c1, sa, ca, dthp, dtha, tp, tau, fx, fy):
    """``dynamics._accel_tq`` for the 13-entry ``plant_array`` (friction included; zero
    coefficients add exact zeros), from ``sin``/``cos`` of θp and θa, with a generalised
    torque ``tp`` [N m] on the passive joint added last (a disturbance; 0 for the paper's
    plant): (θ̈p, θ̈a) [rad/s²]."""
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
    rp = rp + tp  # (3) with τp ≠ 0: the external passive-joint torque
    det = mpp * maa - mpa * mpa
    return (maa * rp - mpa * ra) / det, (mpp * ra - mpa * rp) / det


@vjit
def _accel(pp, s1, c1, sa, ca, dthp, dtha, tau, fx, fy):
    """``dynamics._accel``: :func:`_accel_tq` with ``τp = 0``, (θ̈p, θ̈a) [rad/s²]."""
    return _accel_tq(pp, s1, c1, sa, ca, dthp, dtha, 0.0, tau, fx, fy)  # (1)-(3), τp = 0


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
