"""The analytic Jacobians of eq. (1)–(3) and of the RK4 step against central differences."""

from __future__ import annotations

import numpy as np
import pytest

from acrobot.derivatives import continuous_jacobian, step_jacobian
from acrobot.dynamics import forward_dynamics
from acrobot.integrate import rk4_hold_step
from acrobot.params import AcrobotParams

PLANTS = {
    "paper": AcrobotParams.paper(),
    "spong": AcrobotParams.spong(),
    "realaigym": AcrobotParams.realaigym("v2"),
    "damped": AcrobotParams.spong().replace(damping_p=0.3, damping_a=0.2),
}


def _states(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.empty((n, 4))
    x[:, :2] = rng.uniform(-2 * np.pi, 2 * np.pi, (n, 2))
    x[:, 2:] = rng.uniform(-4.0, 4.0, (n, 2))
    return x


def _central(f, x, tau, eps=1e-6):
    a = np.empty((4, 4))
    for i in range(4):
        d = np.zeros(4)
        d[i] = eps
        a[:, i] = (f(x + d, tau) - f(x - d, tau)) / (2 * eps)
    b = (f(x, tau + eps) - f(x, tau - eps)) / (2 * eps)
    return a, b


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_continuous_jacobian_matches_central_differences(name):
    params = PLANTS[name]
    rng = np.random.default_rng(1)
    for x in _states(20, 0):
        tau = float(rng.uniform(-5, 5))
        a, b = continuous_jacobian(params, x, tau)
        an, bn = _central(lambda y, u: forward_dynamics(params, y, u), x, tau)
        scale = max(1.0, np.abs(an).max())
        assert np.allclose(a, an, rtol=1e-6, atol=1e-6 * scale)
        assert np.allclose(b, bn, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("name", sorted(PLANTS))
@pytest.mark.parametrize("h", [1e-3, 0.02])
def test_step_jacobian_matches_central_differences(name, h):
    params = PLANTS[name]
    p = params.plant_array()

    def step(y, u):
        return np.array(rk4_hold_step(p, y[0], y[1], y[2], y[3], 0.0, u, 0.0, 0.0, h))

    rng = np.random.default_rng(2)
    for x in _states(20, 3):
        tau = float(rng.uniform(-5, 5))
        xn, a, b = step_jacobian(params, x, tau, h)
        assert np.array_equal(xn, step(x, tau))  # the protocol's own step, bit for bit
        an, bn = _central(step, x, tau)
        assert np.allclose(a, an, rtol=1e-6, atol=1e-7)
        assert np.allclose(b, bn, rtol=1e-6, atol=1e-9)
        assert not np.allclose(a, np.eye(4))  # the test sees a real Jacobian
