"""Early stopping of rows whose outcome is certain (``simulate_many(..., stop=certificate)``).

The certificate used here is LQR's cost-to-go ``V = x̃ᵀ S x̃`` on the paper plant with the
level ``ρ_box``, the largest whose sublevel set lies inside the convergence box (2°,
0.05 rad/s): that level is tiny (≈ 2e-4, torques below 0.07 N m), far inside LQR's basin,
and the fixture checks on 2000 states of its boundary that ``V`` does not increase along the
simulated trajectories (a sampled check standing in for the verified region-of-attraction
estimate the certificate is meant to carry). A stopped row must then report exactly the
outcome and settle time of the full run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import LQR, AcrobotParams, ComSip, ConvergenceCriterion, Push
from acrobot.batch import StopCertificate, simulate_many  # re-exported from batch.simd
from acrobot.controllers import ComSipThenLQR, EnergyLQR, SpongSwingUp

PARAMS = AcrobotParams.paper()
CRIT = ConvergenceCriterion()
LQR_P = LQR(PARAMS)


@pytest.fixture(scope="module")
def cert() -> StopCertificate:
    s = LQR_P.S
    b = np.array([CRIT.angle_tol, CRIT.angle_tol, CRIT.rate_tol, CRIT.rate_tol])
    rho = float(np.min(b**2 / np.diag(np.linalg.inv(s))))
    u = np.random.default_rng(0).standard_normal((2000, 4))
    u /= np.linalg.norm(u, axis=1)[:, None]
    x = np.linalg.solve(np.linalg.cholesky(s).T, u.T).T * math.sqrt(rho)  # x̃ᵀ S x̃ = ρ
    r = simulate_many(PARAMS, LQR_P, x, 3.0, record_every=1, precision="fast")
    v = np.einsum("nki,ij,nkj->nk", r.x, s, r.x)
    assert np.all(np.diff(v, axis=1) <= 1e-12 * rho) and r.converged.all()
    return StopCertificate(PARAMS, LQR_P, s, rho)


def _torus(n: int) -> np.ndarray:
    ang = np.radians(np.linspace(-180.0, 180.0, n, endpoint=False))
    tp, ta = np.meshgrid(ang, ang, indexing="ij")
    return np.column_stack([tp.ravel(), ta.ravel(), np.zeros(tp.size), np.zeros(tp.size)])


def _same_outcomes(a, b) -> None:
    for f in ("converged", "helicopter", "diverged"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    np.testing.assert_array_equal(a.settle_time, b.settle_time)  # NaN == NaN here
    np.testing.assert_array_equal(a.t_diverged, b.t_diverged)


def test_stopped_rows_have_the_full_runs_outcomes_and_settle_times(cert):
    """ComSip then LQR on a 19 x 19 torus, 20 s: identical outcomes and settle times to the
    full fast run, and to the exact kernel's outcomes."""
    ctrl = ComSipThenLQR.from_params(PARAMS)
    x0s = _torus(19)
    full = simulate_many(PARAMS, ctrl, x0s, 20.0, precision="fast")
    stopped = simulate_many(PARAMS, ctrl, x0s, 20.0, precision="fast", stop=cert)
    _same_outcomes(stopped, full)
    exact = simulate_many(PARAMS, ctrl, x0s, 20.0)
    for f in ("converged", "helicopter", "diverged"):
        np.testing.assert_array_equal(getattr(stopped, f), getattr(exact, f), err_msg=f)
    t_stop = stopped.info["t_stopped"]
    hit = np.isfinite(t_stop)
    assert 0.2 < hit.mean()  # it saves work
    assert CRIT.inside(full.x_final[hit]).all()  # the full runs of stopped rows end in the box
    both = hit & full.converged
    assert both.any() and np.all(t_stop[both] >= full.settle_time[both])  # stopped in the box
    assert np.all(np.isnan(t_stop[~hit]))
    np.testing.assert_array_equal(stopped.x_final[~hit], full.x_final[~hit])
    v = np.array([LQR_P.cost_to_go(x) for x in stopped.x_final[hit]])  # angles wrapped
    assert np.all(v < cert.rho)  # x_final is the state where it stopped


def test_only_rows_the_certificate_covers_stop(cert):
    """Same start near upright; LQR rows stop, except on another plant, with a push still to
    come (they stop after it), or under a limit the set's torque would reach."""
    x0 = np.array([0.004, -0.003, 0.0, 0.0])
    x0s = np.repeat(x0[None], 4, axis=0)
    other = PARAMS.replace(damping_p=0.01)
    push = [None, None, Push(0.2, 0.0, 0.0, 2.5), None]
    plants = [PARAMS, other, PARAMS, PARAMS]
    res = simulate_many(plants, LQR_P, x0s, 6.0, push=push, precision="fast", stop=cert)
    full = simulate_many(plants, LQR_P, x0s, 6.0, push=push, precision="fast")
    _same_outcomes(res, full)
    t = res.info["t_stopped"]
    assert np.isfinite(t[0]) and np.isnan(t[1]) and t[2] >= 2.5
    assert t[3] == t[0]  # identical row, identical stop
    tight = simulate_many(PARAMS, LQR_P, x0s[:1], 6.0, torque_limit=0.01, precision="fast",
                          stop=cert)  # fmt: skip
    assert np.isnan(tight.info["t_stopped"][0])  # 0.01 N m < the set's bound: not certified


@pytest.mark.parametrize("make", [EnergyLQR, SpongSwingUp])
def test_swing_ups_with_the_same_lqr_stop_with_the_full_runs_outcomes(cert, make):
    """The energy swing-ups hand over to the same LQR inside their region (which contains
    the certified set): near-upright rows stop, the others are unaffected."""
    ctrl = make(PARAMS)
    rng = np.random.default_rng(5)
    x0s = np.vstack([rng.uniform(-1, 1, (12, 4)) * 0.005, [[3.0, 0.1, 0.0, 0.0]]])
    full = simulate_many(PARAMS, ctrl, x0s, 4.0, precision="fast")
    stopped = simulate_many(PARAMS, ctrl, x0s, 4.0, precision="fast", stop=cert)
    _same_outcomes(stopped, full)
    t = stopped.info["t_stopped"]
    assert full.converged[:12].all() and np.isfinite(t[:12]).all() and np.isnan(t[12])
    np.testing.assert_array_equal(stopped.x_final[12], full.x_final[12])


def test_a_controller_other_than_the_catch_controller_does_not_stop(cert):
    x0s = np.array([[0.004, -0.003, 0.0, 0.0]])
    res = simulate_many(PARAMS, ComSip(PARAMS), x0s, 3.0, precision="fast", stop=cert)
    assert np.isnan(res.info["t_stopped"]).all()


def test_bad_certificates_and_precision_are_errors(cert):
    with pytest.raises(ValueError, match="precision='fast'"):
        simulate_many(PARAMS, LQR_P, np.zeros((1, 4)), 0.01, stop=cert)
    with pytest.raises(ValueError, match="positive definite"):
        StopCertificate(PARAMS, LQR_P, -np.eye(4), 1.0)
    with pytest.raises(ValueError, match="rho"):
        StopCertificate(PARAMS, LQR_P, np.eye(4), 0.0)
    with pytest.raises(ValueError, match="LQR"):
        StopCertificate(PARAMS, ComSip(PARAMS), np.eye(4), 1.0)
