"""``ComSipThenLQR`` (:mod:`acrobot.controllers.switching`) is exactly one of its two laws:
LQR strictly inside ``x̃ᵀ S x̃ < threshold``, the CoM-SIP law elsewhere."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot.controllers import LQR, ComSip, ComSipThenLQR
from acrobot.controllers._quad import _cost
from acrobot.controllers.base import KIND_NAMES
from acrobot.controllers.com_sip import PAPER_GAINS

P = AcrobotParams.paper()
STATES = np.array([
    [0.004, -0.003 + 2 * np.pi, 0.01, -0.02],
    [0.3, -0.5, 0.7, -1.1],
    [-0.02, 0.05, -0.04, 0.03],
])  # fmt: skip


def test_it_is_lqr_strictly_inside_the_region_and_comsip_elsewhere():
    comsip = ComSip(P, gains=(120.0, 35.0, 80.0, 15.0), variant="consistent", theta_des=0.02,
                    r_des=0.9)  # fmt: skip
    lqr = LQR(P)
    for x in STATES:
        c = _cost(lqr.S.ravel(), x[0], x[1], x[2], x[3])  # the switch's own arithmetic
        assert c == pytest.approx(lqr.cost_to_go(x), rel=1e-12)
        for thr, inside in ((c * (1 + 1e-9), True), (c, False), (c * (1 - 1e-9), False)):
            ctrl = ComSipThenLQR(comsip, lqr, threshold=thr)
            want = lqr(0.0, x) if inside else comsip(0.0, x)
            assert ctrl(0.0, x) == pytest.approx(want, rel=1e-12, abs=1e-12)
            assert lqr(0.0, x) != pytest.approx(comsip(0.0, x), rel=1e-6)  # they differ
            assert ctrl.in_lqr_region(x) == (lqr.cost_to_go(x) < thr)
        assert ComSipThenLQR(comsip, lqr, threshold=lqr.cost_to_go(x)).in_lqr_region(x) is False


def test_defaults_spec_and_refusals():
    ctrl = ComSipThenLQR.from_params(P)
    assert ctrl.comsip.gains == PAPER_GAINS and ctrl.comsip.variant == "literal"
    assert ctrl.threshold == 50.0 == ComSipThenLQR(ctrl.comsip, ctrl.lqr).threshold
    spec = ctrl.kernel_spec()
    assert KIND_NAMES[spec.kind] == "comsip_then_lqr"
    np.testing.assert_array_equal(spec.data[16:20], ctrl.lqr.K)
    assert spec.data[-1] == 50.0
    for thr in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="threshold must be positive and finite"):
            ComSipThenLQR(ctrl.comsip, ctrl.lqr, threshold=thr)
    assert ComSipThenLQR(ctrl.comsip, ctrl.lqr, threshold=0.5).threshold == 0.5  # any > 0
