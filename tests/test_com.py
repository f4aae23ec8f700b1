"""CoM-SIP kinematics, eq. (10)–(17), against an independent CoM and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from acrobot import AcrobotParams, com
from acrobot import dynamics as dyn

from ._lagrangian import lagrangian_model
from .test_dynamics import RIGID, random_states

CASES = [AcrobotParams.paper(), RIGID]
EPS = 1e-6  # central-difference step; truncation error ~ EPS² ≈ 1e-12 relative


def _d(f, z, dz, eps=EPS):
    """Directional derivative of f at z along dz by central differences."""
    return (np.asarray(f(z + eps * dz)) - np.asarray(f(z - eps * dz))) / (2 * eps)


@pytest.mark.parametrize("params", CASES)
def test_com_position_and_jacobian(params):
    _, _, com_fn, _ = lagrangian_model()
    for x in random_states(40, seed=10):
        q = x[:2]
        np.testing.assert_allclose(com.com_position(params, q), com_fn(params.as_array(), q),
                                   atol=1e-12)  # fmt: skip
        j = com.com_jacobian(params, q)
        for k in range(2):
            e = np.zeros(2)
            e[k] = 1.0
            np.testing.assert_allclose(j[:, k], _d(lambda z: com.com_position(params, z), q, e),
                                       atol=1e-8)  # fmt: skip


@pytest.mark.parametrize("params", CASES)
def test_jdot_qdot(params):
    for x in random_states(40, seed=11):
        q, dq = x[:2], x[2:]
        # d/dt (J(q) q̇) at fixed q̇ (q̈ = 0) is J̇ q̇
        fd = _d(lambda z, dq=dq: com.com_jacobian(params, z) @ dq, q, dq)
        np.testing.assert_allclose(com.com_jdot_qdot(params, x), fd, atol=1e-7)


@pytest.mark.parametrize("params", CASES)
def test_sip_state_rates(params):
    for x in random_states(40, seed=12):
        q, dq = x[:2], x[2:]
        ths, rs, dths, drs = com.sip_state(params, x)
        xc, yc = com.com_position(params, q)
        assert rs == pytest.approx(np.hypot(xc, yc), rel=1e-14)
        assert ths == pytest.approx(-np.arctan2(xc, yc), abs=1e-14)

        def theta_r(z, dq=dq, ths=ths):
            s = com.sip_state(params, np.concatenate([z, dq]))
            return np.array([np.unwrap([ths, s[0]])[1], s[1]])

        fd = _d(theta_r, q, dq)
        np.testing.assert_allclose([dths, drs], fd, atol=1e-7)  # (15) and ṙs


@pytest.mark.parametrize("params", CASES)
def test_eq17_theta_s_acceleration_identity(params):
    rng = np.random.default_rng(13)
    for x in random_states(60, seed=13):
        tau = rng.normal(scale=20.0)
        xd = dyn.forward_dynamics(params, x, tau)
        a, p, o = com.sip_apo(params, x)
        predicted = a * xd[3] + p * xd[2] + o  # (17)
        # θ̈s along the actual motion: derivative of θ̇s(q, q̇) along (q̇, q̈)
        fd = _d(lambda z: com.sip_state(params, z)[2], x, xd)
        assert predicted == pytest.approx(fd, abs=1e-6 * max(1.0, abs(fd)))


def test_printed_c_coefficients_equal_jt_over_diag_m_for_point_masses(paper):
    """The paper's C coefficients under eq. (20), with defect 3 of docs/reading.md corrected
    (the factor la in D), equal J[:, k] / M_kk; the D as printed does not."""
    lp, la, mp, ma = paper.lp, paper.la, paper.mp, paper.ma
    ms = mp + ma
    mismatch_printed = 0.0
    for x in random_states(50, seed=14):
        t1, t2 = x[0], x[1]
        c1, s1, c12, s12 = np.cos(t1), np.sin(t1), np.cos(t1 + t2), np.sin(t1 + t2)
        num_x = lp * mp * c1 + lp * ma * c1 + la * ma * c12
        num_y = lp * mp * s1 + lp * ma * s1 + la * ma * s12
        common = lp**2 * mp**2 + 2 * lp**2 * mp * ma + lp**2 * ma**2 + 2 * lp * la * ma**2 * np.cos(
            t2) + la**2 * mp * ma + la**2 * ma**2  # fmt: skip
        d_fixed = common + 2 * lp * la * mp * ma * np.cos(t2)
        d_printed = common + 2 * lp * mp * ma * np.cos(t2)
        printed = np.array([-c12 / (la * ms), -s12 / (la * ms), -num_x / d_fixed, -num_y / d_fixed])
        j = com.com_jacobian(paper, x[:2])
        m = dyn.mass_matrix(paper, x[:2])
        ours = np.array(
            [j[0, 1] / m[1, 1], j[1, 1] / m[1, 1], j[0, 0] / m[0, 0], j[1, 0] / m[0, 0]]
        )
        np.testing.assert_allclose(printed, ours, rtol=1e-12, atol=1e-14)
        mismatch_printed = max(mismatch_printed, abs(-num_x / d_printed - ours[2]))
    assert mismatch_printed > 1e-3  # the printed D is really wrong (defect 3)


@pytest.mark.parametrize("params", CASES)
def test_a_configuration_alone_is_a_state_at_rest(params):
    """``q = (θp, θa)`` is accepted where a state is: the rates are zero, so J̇ q̇ = 0 and
    (A, P, O) are those of ``(θp, θa, 0, 0)``."""
    for x in random_states(10, seed=15):
        rest = np.concatenate([x[:2], np.zeros(2)])
        assert np.array_equal(com.com_jdot_qdot(params, x[:2]), np.zeros(2))
        assert com.sip_apo(params, x[:2]) == com.sip_apo(params, rest)
        assert com.sip_apo(params, x)[2] != com.sip_apo(params, rest)[2]  # O sees the rates
