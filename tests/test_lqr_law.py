"""LQR's gain, torque, value function and hand-over region against their definitions: the
Riccati equation, ``τa = -K x̃`` and ``x̃ᵀ S x̃`` with the angles wrapped independently
(``math.remainder``), and the documented defaults and refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot import dynamics as dyn
from acrobot.controllers import LQR, SpongSwingUp
from acrobot.controllers.base import KIND_NAMES
from acrobot.controllers.lqr import lqr_gain

RIGID = AcrobotParams(lp=0.9, la=1.3, lcp=0.4, lca=0.7, mp=2.5, ma=3.5, Ip=0.21, Ia=0.34, g=9.7)
#: Angles on several turns and rates beyond ±π, every entry distinct.
STATES = np.array([
    [0.3 + 4 * np.pi, -0.2 - 2 * np.pi, 4.5, -5.5],
    [3.0, -3.0, -0.7, 0.4],
    [-2.5 - 6 * np.pi, 1.1, 6.0, 3.3],
    [0.01, 0.02, -0.03, 0.04],
])  # fmt: skip


def _wrapped(x):
    return np.array([math.remainder(x[0], 2 * math.pi), math.remainder(x[1], 2 * math.pi),
                     x[2], x[3]])  # fmt: skip


def test_the_gain_solves_the_riccati_equation_with_the_documented_defaults():
    a, b = dyn.linearize_upright(RIGID)
    q = np.diag([10.0, 10.0, 1.0, 1.0])
    k, s = lqr_gain(RIGID)
    residual = a.T @ s + s @ a - s @ b @ b.T @ s + q  # R = 1
    assert np.abs(residual).max() < 1e-8 * np.abs(s).max()
    np.testing.assert_allclose(k, (b.T @ s).ravel(), rtol=1e-12)
    np.testing.assert_array_equal(LQR(RIGID).K, lqr_gain(RIGID, q, 1.0)[0])
    k2, s2 = lqr_gain(RIGID, q, 2.0)
    np.testing.assert_array_equal(k2, lqr_gain(RIGID, q, [[2.0]])[0])  # a scalar R is 1x1
    np.testing.assert_allclose(k2, (b.T @ s2).ravel() / 2.0, rtol=1e-12)
    for bad_q, bad_r in ((np.eye(3), 1.0), (np.eye(4), np.eye(2)), (np.eye(5), [[1.0]])):
        with pytest.raises(ValueError, match="Q must be 4x4"):
            lqr_gain(RIGID, bad_q, bad_r)


def test_torque_and_cost_to_go_use_wrapped_angles():
    ctrl = LQR(RIGID)
    for x in STATES:
        xw = _wrapped(x)
        assert ctrl(0.0, x) == pytest.approx(-(ctrl.K @ xw), rel=1e-12, abs=1e-12)
        assert ctrl.cost_to_go(x) == pytest.approx(xw @ ctrl.S @ xw, rel=1e-12)
    spec = ctrl.kernel_spec()
    assert KIND_NAMES[spec.kind] == "lqr"
    np.testing.assert_array_equal(spec.data, ctrl.K)


def test_the_hand_over_region_is_the_strict_sublevel_set_of_the_lqr_cost():
    """``x̃ᵀ S x̃ < threshold``: in just above the state's cost, out at it and just below."""
    from acrobot.controllers._quad import _cost

    ctrl = LQR(RIGID)
    for x in STATES:
        c = _cost(ctrl.S.ravel(), x[0], x[1], x[2], x[3])  # the region's own arithmetic
        assert c == pytest.approx(ctrl.cost_to_go(x), rel=1e-12)
        assert SpongSwingUp(RIGID, threshold=c * (1 + 1e-9)).in_lqr_region(x)
        assert not SpongSwingUp(RIGID, threshold=c).in_lqr_region(x)
        assert not SpongSwingUp(RIGID, threshold=c * (1 - 1e-9)).in_lqr_region(x)
    np.testing.assert_array_equal(SpongSwingUp(RIGID).S, ctrl.S)
