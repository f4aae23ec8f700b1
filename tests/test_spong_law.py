"""Spong's swing-up (:mod:`acrobot.controllers.spong`) against an independent rewrite of its
module docstring on the public model (``mass_matrix``, ``bias``, ``total_energy``), and by
what the law is for: the collocated loop makes the elbow follow ``θ̈a = y``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot import dynamics as dyn
from acrobot.controllers import LQR, SpongSwingUp
from acrobot.controllers.base import KIND_NAMES

RIGID = AcrobotParams(lp=0.9, la=1.3, lcp=0.4, lca=0.7, mp=2.5, ma=3.5, Ip=0.21, Ia=0.34, g=9.7)
PLANTS = [AcrobotParams.spong(), RIGID]
#: Off-upright states, angles beyond one turn, every entry distinct.
STATES = np.array([
    [2.8, -0.5 + 2 * np.pi, 0.7, -1.1],
    [-2.2, 1.2, -0.4, 2.0],
    [1.4, -2.3 - 4 * np.pi, 1.9, 0.6],
    [math.pi, 0.3, 0.0, -0.9],
])  # fmt: skip


def reference(p: AcrobotParams, ke: float, kp: float, kd: float, x: np.ndarray) -> float:
    """``u_p + u_e`` of the module docstring, unclipped."""
    minv = np.linalg.inv(dyn.mass_matrix(p, x[:2]))
    bp, ba = dyn.bias(p, x[:2], x[2:])
    y = -kp * math.remainder(x[1], 2 * math.pi) - kd * x[3]
    u_p = (minv[0, 1] * bp + y) / minv[1, 1] + ba
    e_up = dyn.total_energy(p, np.zeros(4))
    return u_p - ke * (dyn.total_energy(p, x) - e_up) * x[3]


@pytest.mark.parametrize("p", PLANTS)
def test_torque_far_from_upright_is_the_rewrite_clipped(p):
    gains = {"k_e": 3.0, "k_p": 40.0, "k_d": 7.0}
    # never LQR, never clipped
    free = SpongSwingUp(p, **gains, threshold=0.0, torque_limit=math.inf)
    tight = SpongSwingUp(p, **gains, threshold=0.0, torque_limit=2.0)
    for x in STATES:
        want = reference(p, 3.0, 40.0, 7.0, x)
        assert free(0.0, x) == pytest.approx(want, rel=1e-9, abs=1e-9)
        assert abs(want) > 2.0  # these states saturate at 2 N m
        assert tight(0.0, x) == math.copysign(2.0, want)


@pytest.mark.parametrize("p", PLANTS)
def test_the_collocated_loop_makes_the_elbow_follow_y(p):
    """With ``k_e = 0`` the realised elbow acceleration is ``y = -k_p θa - k_d θ̇a``."""
    ctrl = SpongSwingUp(p, k_e=0.0, k_p=40.0, k_d=7.0, threshold=0.0, torque_limit=math.inf)
    for x in STATES:
        dda = dyn.forward_dynamics(p, x, ctrl(0.0, x))[3]
        y = -40.0 * math.remainder(x[1], 2 * math.pi) - 7.0 * x[3]
        assert dda == pytest.approx(y, rel=1e-9, abs=1e-9)


def test_inside_the_region_it_is_lqr_and_the_defaults_are_drake_s():
    p = AcrobotParams.spong()
    ctrl = SpongSwingUp(p)
    assert (ctrl.k_e, ctrl.k_p, ctrl.k_d, ctrl.threshold, ctrl.torque_limit) == (
        5.0, 50.0, 5.0, 1e3, 20.0)  # fmt: skip
    lqr = LQR(p)
    x = np.array([0.05, -0.1 + 2 * np.pi, 0.2, -0.3])
    assert lqr.cost_to_go(x) < 1e3 and ctrl.in_lqr_region(x)
    assert ctrl(0.0, x) == pytest.approx(lqr(0.0, x), rel=1e-12)
    spec = ctrl.kernel_spec()
    assert KIND_NAMES[spec.kind] == "spong"
    np.testing.assert_array_equal(spec.data[29:], [5.0, 50.0, 5.0, 1e3, 20.0])


@pytest.mark.parametrize(
    "kw, message",
    [({"k_e": math.nan}, "k_e must be finite"), ({"k_d": math.inf}, "k_d must be finite"),
     ({"threshold": math.inf}, "threshold must be finite"),
     ({"torque_limit": math.nan}, "torque_limit"),
     ({"torque_limit": 0.0}, "torque_limit must be positive"),
     ({"torque_limit": -1.0}, "torque_limit must be positive")],
)  # fmt: skip
def test_bad_parameters_are_refused(kw, message):
    with pytest.raises(ValueError, match=message):
        SpongSwingUp(AcrobotParams.spong(), **kw)
    assert SpongSwingUp(AcrobotParams.spong(), torque_limit=math.inf).torque_limit == math.inf
    assert SpongSwingUp(AcrobotParams.spong(), torque_limit=0.5).torque_limit == 0.5  # any > 0


def test_lqr_takes_over_strictly_inside_its_region():
    from acrobot.controllers._quad import _cost

    p = AcrobotParams.spong()
    lqr = LQR(p)
    x = np.array([0.05, -0.1, 0.2, -0.3])
    c = _cost(lqr.S.ravel(), x[0], x[1], x[2], x[3])  # the switch's own arithmetic
    assert SpongSwingUp(p, threshold=c * (1 + 1e-9))(0.0, x) == pytest.approx(lqr(0.0, x))
    swing = reference(p, 5.0, 50.0, 5.0, x)
    assert abs(swing - lqr(0.0, x)) > 1.0 and abs(swing) < 20.0
    assert SpongSwingUp(p, threshold=c)(0.0, x) == pytest.approx(swing, rel=1e-9)
