"""acrobot.dynamics against Drake's hand-derived ``pydrake.examples.AcrobotPlant``.

Drake measures θ1 from hanging down, with the same sense of rotation and the same relative
θ2 (``acrobot.conventions.to_hanging``: θ1 = θp + π, θ2 = θa). The shift is a constant, so
the mass matrix, the bias (Coriolis and gravity) and the state derivative are the same
numbers in both conventions. Drake's plant has viscous damping b1, b2 (default 0.1 N m s):
set to 0. It has no l2 (the distal length does not enter the dynamics).
"""

from __future__ import annotations

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot.conventions import to_hanging
from acrobot.dynamics import bias, forward_dynamics, mass_matrix

examples = pytest.importorskip("pydrake.examples")

N_STATES = 200
# Same closed-form equations evaluated by two programs: the differences are roundoff, a few
# ulps of the largest term (|M| <= 17 kg m^2, |b| <= ~750 N m, |q̈| <= ~500 rad/s^2 here;
# measured 4e-13 at worst). 1e-9, the requirement of issue 5, is a margin of 1e3 and far
# below any modelling difference (Drake's default damping of 0.1 N m s alone moves q̈ by
# more than 1e-2 at these rates: test_drake_input_sign_and_damping).
TOL = 1e-9


def _drake(params: AcrobotParams):
    """An AcrobotPlant with ``params`` and no damping, and its context."""
    plant = examples.AcrobotPlant()
    context = plant.CreateDefaultContext()
    dp = plant.get_mutable_parameters(context)
    dp.set_m1(params.mp)
    dp.set_m2(params.ma)
    dp.set_l1(params.lp)
    dp.set_lc1(params.lcp)
    dp.set_lc2(params.lca)
    dp.set_Ic1(params.Ip)
    dp.set_Ic2(params.Ia)
    dp.set_b1(0.0)
    dp.set_b2(0.0)
    dp.set_gravity(params.g)
    return plant, context


def _cases(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random states over the whole circle, rates up to 10 rad/s, torques ±50 N m."""
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(-np.pi, np.pi, (n, 2)), rng.uniform(-10.0, 10.0, (n, 2))])
    return x, rng.uniform(-50.0, 50.0, n)


@pytest.mark.parametrize("name", ["spong", "paper", "gymnasium"])
def test_dynamics_equal_drake_acrobot_plant(name):
    """Spong's parameters (Drake's defaults, damping removed), and the paper's point masses
    (Ic1 = Ic2 = 0 is accepted by Drake), and Gymnasium's."""
    params = AcrobotParams.preset(name)
    plant, context = _drake(params)
    dp = plant.get_parameters(context)
    got = (dp.m1(), dp.m2(), dp.l1(), dp.lc1(), dp.lc2(), dp.Ic1(), dp.Ic2(), dp.gravity())
    p = params
    assert got == (p.mp, p.ma, p.lp, p.lcp, p.lca, p.Ip, p.Ia, p.g)  # the parameters were set
    assert dp.b1() == dp.b2() == 0.0
    port = plant.get_input_port(0)
    worst = {"xdot": 0.0, "M": 0.0, "bias": 0.0}
    xs, taus = _cases(N_STATES, seed=11)
    for x, tau in zip(xs, taus, strict=True):
        context.SetContinuousState(to_hanging(x))
        port.FixValue(context, [tau])
        xdot = plant.EvalTimeDerivatives(context).CopyToVector()
        ours = forward_dynamics(params, x, tau)
        worst["xdot"] = max(worst["xdot"], np.abs(xdot - ours).max())
        worst["M"] = max(
            worst["M"], np.abs(plant.MassMatrix(context) - mass_matrix(params, x[:2])).max()
        )
        worst["bias"] = max(
            worst["bias"],
            np.abs(plant.DynamicsBiasTerm(context) - bias(params, x[:2], x[2:])).max(),
        )
    assert all(v < TOL for v in worst.values()), worst


def test_drake_input_sign_and_damping(spong_plant):
    """Differentiating in τ: Drake's B = (0, 1) and ours agree (the sign of τa). And the
    comparison can fail: Drake's default damping (b1 = b2 = 0.1 N m s) is seen."""
    plant, context = _drake(spong_plant)
    x = np.array([0.4, -1.1, 7.0, -5.0])
    context.SetContinuousState(to_hanging(x))
    port = plant.get_input_port(0)
    d = []
    for tau in (0.0, 1.0):
        port.FixValue(context, [tau])
        d.append(plant.EvalTimeDerivatives(context).CopyToVector())
    ours = forward_dynamics(spong_plant, x, 1.0) - forward_dynamics(spong_plant, x, 0.0)
    want = np.linalg.solve(mass_matrix(spong_plant, x[:2]), [0.0, 1.0])  # M⁻¹ (0, 1)
    np.testing.assert_allclose(d[1] - d[0], ours, rtol=0, atol=TOL)
    np.testing.assert_allclose(ours[2:], want, rtol=0, atol=TOL)
    damped = examples.AcrobotPlant()
    dctx = damped.CreateDefaultContext()
    assert damped.get_parameters(dctx).b1() > 0.0  # Drake's default plant (Spong's values)
    dctx.SetContinuousState(to_hanging(x))
    damped.get_input_port(0).FixValue(dctx, [0.0])
    xdot = damped.EvalTimeDerivatives(dctx).CopyToVector()
    assert np.abs(xdot - forward_dynamics(spong_plant, x, 0.0)).max() > 1e-2
