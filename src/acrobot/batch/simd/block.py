"""One block of :data:`LANES` rows in structure-of-arrays form: the scratch vector's slots,
the lane loops of a step (trigonometry and box, torque, RK4, early stop), the chunk kernel
:func:`block_kernel` that refills finished lanes, and the parallel loop over chunks
(:mod:`acrobot.batch.simd`, "Loop shape")."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ...controllers import com_sip, energy, lqr, pfl, spong, switching
from ...integrate import rk4_point, rk4_update

# the kinds as plain integers (numba folds module-level ints), defined once by the kernels
from ...kernels.kinds import _COMSIP, _COMSIP_THEN_LQR, _ENERGY_LQR, _LQR, _NCPFL, _SPONG
from .._fastmath import FASTMATH, sincos, vjit, wrap
from .lanes import _accel, _comsip, _cost, _lqr, _ncpfl, _spong, _stage, _xk

#: Rows per block (lanes of the vector loop): two AVX2/AVX-512-ymm vectors of 4 doubles.
LANES = 8
#: Most rows one task of the parallel loop runs through its lanes.
CHUNK_ROWS = 256

# slots of the scratch vector s, each LANES doubles
(_THP, _THA, _DTHP, _DTHA, _U, _S1, _C1, _SA, _CA, _ALIVE, _LAST, _KFAIL, _UMAX, _AMIN, _AMAX,
 _KSTOP, _K, _ROW, _UHELD, _UMAXHELD) = (i * LANES for i in range(20))  # fmt: skip
_NSLOT = 20
#: Columns of a block's per-row result table (``res`` of :func:`block_kernel`).
BLOCK_OUTPUTS = ("x_final", "k_fail", "last_out", "max_abs_torque", "tha_min", "tha_max", "k_stop")
#: Length of a block's stop vector: ``[ρ_stop, t_free, S (16, row-major)]``.
STOP_LEN = 18

# offsets in each kind's kernel_spec() data, from its module's LAYOUT
_CS = com_sip.LAYOUT
_CS_P, _CS_G, _CS_VARIANT = _CS.offset("p"), _CS.offset("kp_theta"), _CS.offset("variant")
_CS_TH_DES, _CS_R_DES = _CS.offset("theta_des"), _CS.offset("r_des")
_LQR_K = lqr.LAYOUT.offset("K")
_SW = switching.LAYOUT
_SW_CS, _SW_K, _SW_S, _SW_THR = (_SW.offset("comsip"), _SW.offset("K"), _SW.offset("S"),
                                 _SW.offset("threshold"))  # fmt: skip
_SP = spong.LAYOUT
_SP_P, _SP_K, _SP_S = _SP.offset("p"), _SP.offset("K"), _SP.offset("S")
_SP_THR = _SP.offset("threshold")
_SP_KE, _SP_KP, _SP_KD, _SP_LIM = (_SP.offset("k_e"), _SP.offset("k_p"), _SP.offset("k_d"),
                                   _SP.offset("limit"))  # fmt: skip
_PF = pfl.LAYOUT
_PF_P, _PF_KP, _PF_KD = _PF.offset("p"), _PF.offset("k_p"), _PF.offset("k_d")
_EN = energy.LAYOUT
_EN_P, _EN_K, _EN_S = _EN.offset("p"), _EN.offset("K"), _EN.offset("S")
_EN_THR = _EN.offset("threshold")
_EN_KP, _EN_KD, _EN_KV = _EN.offset("k_p"), _EN.offset("k_d"), _EN.offset("k_v")
_EN_KICK, _EN_KICK_E = _EN.offset("kick"), _EN.offset("kick_energy")
#: The longest data of a kind with a lane form (what :func:`controller_lanes` reads).
_CMAX = max(m.LAYOUT.size for m in (com_sip, lqr, spong, pfl, switching, energy))
# the gains of ComSip are consecutive in its layout (g4 of _lanes_control)
assert [_CS.offset(f) - _CS_G for f in ("kp_theta", "kd_theta", "kp_r", "kd_r")] == [0, 1, 2, 3]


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
    if kind == _COMSIP:
        for j in range(LANES):
            u = _comsip(cp, g4[0], g4[1], g4[2], g4[3], literal, th_des, r_des, s[_S1 + j],
                        s[_C1 + j], s[_SA + j], s[_CA + j], s[_DTHP + j], s[_DTHA + j])  # fmt: skip
            _clip_peak(s, j, u, lim)
    elif kind == _LQR:
        for j in range(LANES):
            u = _lqr(k4, s[_THP + j], s[_THA + j], s[_DTHP + j], s[_DTHA + j])
            _clip_peak(s, j, u, lim)
    elif kind == _COMSIP_THEN_LQR:  # controllers.switching.kernel: LQR inside x̃ᵀ S x̃ < threshold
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
    elif kind == _SPONG:  # controllers.spong._spong: LQR inside x̃ᵀ S x̃ < threshold, own clip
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
    elif kind == _NCPFL:  # controllers.pfl._ncpfl
        for j in range(LANES):
            u = _ncpfl(cp, q[0], q[1], s[_S1 + j], s[_C1 + j], s[_SA + j], s[_CA + j],
                       s[_THP + j], s[_DTHP + j], s[_DTHA + j])  # fmt: skip
            _clip_peak(s, j, u, lim)
    elif kind == _ENERGY_LQR:  # controllers.energy.kernel: LQR inside x̃ᵀ S x̃ < threshold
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
def _hold_save(m):
    """Keep every lane's torque and peak (slots ``_U``, ``_UMAX`` of ``m``) before a control
    evaluation that a lane between two of its control updates must not take."""
    for j in range(LANES):
        m[_UHELD + j] = m[_U + j]
        m[_UMAXHELD + j] = m[_UMAX + j]


@vjit
def _hold_restore(m, s, pf):
    """Put back the torque and the peak kept by :func:`_hold_save` in every lane whose
    sample ``k`` (slot ``_K`` of ``s``) is not a multiple of the control period ``pf``
    (a float): those lanes hold their last update's torque."""
    for j in range(LANES):
        kf = s[_K + j]
        held = (kf - pf * math.floor(kf / pf)) != 0.0
        m[_U + j] = m[_UHELD + j] if held else m[_U + j]
        m[_UMAX + j] = m[_UMAXHELD + j] if held else m[_UMAX + j]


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


@vjit
def _four(c, o):
    """``c[o : o + 4]`` as a tuple."""
    return (c[o], c[o + 1], c[o + 2], c[o + 3])


@vjit
def _nine(c, o):
    """``c[o : o + 9]`` as a tuple."""
    return (c[o], c[o + 1], c[o + 2], c[o + 3], c[o + 4], c[o + 5], c[o + 6], c[o + 7],
            c[o + 8])  # fmt: skip


@vjit
def _sixteen(c, o):
    """``c[o : o + 16]`` (a matrix, row-major) as a tuple."""
    return (c[o], c[o + 1], c[o + 2], c[o + 3], c[o + 4], c[o + 5], c[o + 6], c[o + 7],
            c[o + 8], c[o + 9], c[o + 10], c[o + 11], c[o + 12], c[o + 13], c[o + 14],
            c[o + 15])  # fmt: skip


@vjit
def controller_lanes(kind, cdata):
    """The loop-invariant parameters of a controller for :func:`_lanes_control`, from its
    ``kernel_spec()`` data (laid out as its module's ``LAYOUT``): ``(cp, g4, literal, th_des,
    r_des, k4, sm, thr, q)``, zeros where the kind has no such parameter. ``q``: the further
    gains, Spong's ``(k_e, k_p, k_d, own limit)``, NCPFL's ``(k_p, k_d)``, Xin-Kaneda's
    ``(k_P, k_D, k_V, kick, kick_energy)``."""
    m = cdata.shape[0]
    c = np.zeros(_CMAX)
    c[: min(m, _CMAX)] = cdata[: min(m, _CMAX)]
    z = 0.0
    cp = (z, z, z, z, z, z, z, z, z)
    g4 = (z, z, z, z)
    literal = True
    th_des = z
    r_des = z
    k4 = (z, z, z, z)
    sm = (z, z, z, z, z, z, z, z, z, z, z, z, z, z, z, z)
    thr = z
    q = (z, z, z, z, z)
    if kind == _COMSIP or kind == _COMSIP_THEN_LQR:  # a ComSip, alone or switching's own
        o = _SW_CS if kind == _COMSIP_THEN_LQR else 0
        cp = _nine(c, o + _CS_P)
        g4 = _four(c, o + _CS_G)
        literal = c[o + _CS_VARIANT] == 0.0
        th_des = c[o + _CS_TH_DES]
        r_des = c[o + _CS_R_DES]
    if kind == _COMSIP_THEN_LQR:
        k4 = _four(c, _SW_K)
        sm = _sixteen(c, _SW_S)
        thr = c[_SW_THR]
    elif kind == _LQR:
        k4 = _four(c, _LQR_K)
    elif kind == _SPONG:
        cp = _nine(c, _SP_P)
        k4 = _four(c, _SP_K)
        sm = _sixteen(c, _SP_S)
        thr = c[_SP_THR]
        q = (c[_SP_KE], c[_SP_KP], c[_SP_KD], c[_SP_LIM], z)
    elif kind == _NCPFL:
        cp = _nine(c, _PF_P)
        q = (c[_PF_KP], c[_PF_KD], z, z, z)
    elif kind == _ENERGY_LQR:
        cp = _nine(c, _EN_P)
        k4 = _four(c, _EN_K)
        sm = _sixteen(c, _EN_S)
        thr = c[_EN_THR]
        q = (c[_EN_KP], c[_EN_KD], c[_EN_KV], c[_EN_KICK], c[_EN_KICK_E])
    return cp, g4, literal, th_des, r_des, k4, sm, thr, q


@njit(cache=True, fastmath=set(FASTMATH), error_model="numpy", boundscheck=False)
def block_kernel(
    p, kind, cdata, lim, period, push, x0s, start, end, n, dt, runaway, ang_tol, rate_tol,
    rec_every, xrec, urec, res, stop,
):  # fmt: skip
    """Integrate rows ``start:end`` of ``x0s`` (N, 4) for ``n`` steps through :data:`LANES`
    lanes: a lane whose row has finished (last sample reached, diverged or stopped) takes
    the next row, so lanes do not idle behind a block's slowest row.

    ``p`` (13,) plant, ``(kind, cdata, lim)`` controller (a stateless kind) run every
    ``period`` steps (its torque held in between), ``push`` (4,) of these rows;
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
    # controller parameters as loop-invariant scalars (the LAYOUTs of the kinds' modules)
    cp, g4, literal, th_des, r_des, k4, sm, thr, q = controller_lanes(kind, cdata)
    fx_on, fy_on, t_on, t_off = push[0], push[1], push[2], push[3]
    rho, t_free = stop[0], stop[1]
    ssm = (stop[2], stop[3], stop[4], stop[5], stop[6], stop[7], stop[8], stop[9], stop[10],
           stop[11], stop[12], stop[13], stop[14], stop[15], stop[16], stop[17])  # fmt: skip
    nf = float(n)
    active = min(end - start, LANES)
    pf = float(period)
    while active > 0:
        _lanes_trig_box(s, ang_tol, rate_tol)
        if period > 1:
            _hold_save(s)
        _lanes_control(s, kind, cp, g4, literal, th_des, r_des, k4, sm, thr, q, lim)
        if period > 1:
            _hold_restore(s, s, pf)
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
    p_rows, b_p, kinds, data, lims, periods, b_c, x0s, states, pushes, b_q, starts, ends, n,
    dt, runaway, ang_tol, rate_tol, rec_every, xrec, urec, res, stops,
):  # fmt: skip
    """All chunks in parallel: chunk ``b`` (rows ``starts[b]:ends[b]`` of ``x0s``) uses plant
    ``p_rows[b_p[b]]``, controller ``[b_c[b]]`` and push ``pushes[b_q[b]]`` (the leading
    arguments of every row kernel, :class:`acrobot.kernels.KernelRows`, with chunks for
    rows; ``states`` is unused: the lane kinds are stateless). ``res`` (N, 10) receives
    :data:`BLOCK_OUTPUTS`."""
    for b in prange(starts.shape[0]):
        c = b_c[b]
        block_kernel(
            p_rows[b_p[b]], kinds[c], data[c], lims[c], periods[c], pushes[b_q[b]], x0s,
            starts[b], ends[b], n, dt, runaway, ang_tol, rate_tol, rec_every, xrec, urec, res,
            stops[b],
        )  # fmt: skip
