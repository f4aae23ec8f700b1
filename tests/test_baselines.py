"""Baselines: compiled twins equal their Python forms; Spong's swing-up works."""

from __future__ import annotations

import numpy as np
import pytest

from acrobot import AcrobotParams, ConvergenceCriterion, from_hanging, simulate
from acrobot.batch import simulate_many
from acrobot.controllers import (
    LQR,
    ComSip,
    ComSipThenLQR,
    NonCollocatedPFL,
    Saturated,
    SpongSwingUp,
)

PAPER = AcrobotParams.paper()
SPONG = AcrobotParams.spong()


def _controllers():
    return {
        "spong": (SPONG, SpongSwingUp(SPONG)),
        "ncpfl": (PAPER, NonCollocatedPFL(PAPER)),
        "comsip_then_lqr": (PAPER, ComSipThenLQR.from_params(PAPER)),
        "saturated_spong": (SPONG, Saturated(SpongSwingUp(SPONG, torque_limit=np.inf), 15.0)),
    }


@pytest.mark.parametrize("name", list(_controllers()))
def test_compiled_twin_equals_python_form(name):
    params, ctrl = _controllers()[name]
    rng = np.random.default_rng(40)
    x0s = np.column_stack([rng.uniform(-0.3, 0.3, (4, 2)), rng.uniform(-0.5, 0.5, (4, 2))])
    res = simulate_many(params, ctrl, x0s, t_final=1.5, dt=1e-3, record_every=10)
    assert res.info["engine"] == "compiled"
    for i, x0 in enumerate(x0s):
        try:
            tr = simulate(params, ctrl, x0, 1.5, dt=1e-3, engine="python")
        except Exception:  # a row that blows up must be flagged by the batch too
            assert res.diverged[i]
            continue
        # the twin calls the same compiled core in the same order: equal to rounding
        np.testing.assert_allclose(res.x[i], tr.x[::10], rtol=0, atol=1e-10)
        np.testing.assert_allclose(res.u[i], tr.u[::10], rtol=0, atol=1e-10)


def test_spong_swing_up_reaches_lqr_and_balances_within_20s():
    ctrl = SpongSwingUp(SPONG)
    x0 = from_hanging(np.array([0.1, 0.0, 0.0, 0.0]))  # 0.1 rad off hanging, at rest
    tr = simulate(SPONG, ctrl, x0, t_final=20.0, dt=1e-3, engine="compiled")
    converged, settle = ConvergenceCriterion().evaluate(tr.t, tr.x)
    assert converged and settle < 18.0
    assert ctrl.in_lqr_region(tr.x[-1])
    assert np.abs(tr.u).max() <= 20.0


def test_ncpfl_imposes_passive_acceleration():
    ctrl = NonCollocatedPFL(PAPER, k_p=25.0, k_d=10.0)
    from acrobot.dynamics import forward_dynamics

    for x in np.random.default_rng(41).uniform(-0.5, 0.5, (20, 4)):
        acc = forward_dynamics(PAPER, x, ctrl(0.0, x))
        assert acc[2] == pytest.approx(-25.0 * x[0] - 10.0 * x[2], abs=1e-9)


def test_comsip_then_lqr_switches():
    ctrl = ComSipThenLQR.from_params(PAPER, threshold=50.0)
    near = np.radians([0.1, 0.0, 0.0, 0.0])
    far = np.radians([10.0, -35.0, 0.0, 0.0])
    assert ctrl.in_lqr_region(near) and not ctrl.in_lqr_region(far)
    assert ctrl(0, near) == pytest.approx(LQR(PAPER)(0, near), rel=1e-14)
    assert ctrl(0, far) == pytest.approx(ComSip(PAPER)(0, far), rel=1e-14)
    with pytest.raises(ValueError):
        ComSipThenLQR.from_params(PAPER, threshold=-1.0)
