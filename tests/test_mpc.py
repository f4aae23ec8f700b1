"""The receding-horizon iLQR controller ``mpc``: the torque box, warm against cold starts,
reproducibility, the per-row state and its reset, the registry family."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot.controllers import MPC, family
from acrobot.controllers import mpc as M
from acrobot.design import Design
from acrobot.params import AcrobotParams
from acrobot.simulate import simulate

PAPER = AcrobotParams.paper()
#: small settings: tests stay fast
SMALL = dict(horizon=60, dt_plan=0.02, guesses=2, cold_iterations=20)


def _run(ctrl, x0, t_final=1.0, limit=None):
    ctrl.reset()
    return simulate(PAPER, ctrl, np.asarray(x0, float), t_final, dt=1e-3, torque_limit=limit)


@pytest.mark.parametrize("limit", [20.0, 60.0])
def test_torque_box_is_never_exceeded(limit):
    ctrl = MPC(PAPER, torque_limit=limit, **SMALL)
    for x0 in ([-math.pi, 0.0, 0.0, 0.0], [2.0, -1.0, 1.0, -2.0]):
        tr = _run(ctrl, x0, 1.0)  # no run-wide clip: the controller's own box
        assert np.all(np.abs(tr.u) <= limit)
        assert np.abs(tr.u).max() > 0.5 * limit  # the box is active, so the test sees it
        assert np.all(np.isfinite(tr.x))


def test_same_seed_same_run_and_reset_restarts_the_row():
    a = MPC(PAPER, torque_limit=150.0, seed=3, **SMALL)
    b = MPC(PAPER, torque_limit=150.0, seed=3, **SMALL)
    x0 = [1.0, 2.0, 0.0, 0.0]
    ta, tb = _run(a, x0, 0.5), _run(b, x0, 0.5)
    assert np.array_equal(ta.x, tb.x) and np.array_equal(ta.u, tb.u)
    assert a.stats["cold_starts"] >= 1 and a.stats["updates"] > 0
    again = _run(a, x0, 0.5)  # _run resets: the same row again
    assert np.array_equal(again.x, ta.x)
    a.reset()
    assert not a._state.any()


def test_different_seed_draws_other_guesses():
    x0 = np.array([2.5, -2.0, 0.0, 0.0])
    plans = []
    for seed in (0, 1):
        c = MPC(PAPER, torque_limit=150.0, seed=seed, **dict(SMALL, cold_iterations=0))
        st = c.state0
        st[M._S_A0], st[M._S_FLAG] = x0[1], 1.0
        M._cold_start(c.data, st, x0)
        plans.append(M._views(c.data, st)[1].copy())
    assert not np.array_equal(plans[0], plans[1])


def test_warm_and_cold_start_agree_where_both_converge():
    """Near upright but outside the catch: a converged plan advanced by one knot and
    re-optimised (warm) equals a plan from scratch at the new state (cold)."""
    kw = dict(SMALL, cold_iterations=200, iterations=200)
    c = MPC(PAPER, torque_limit=150.0, **kw)
    x0 = np.array([0.02, -0.03, 0.0, 0.0])
    assert not c.in_lqr_region(x0)
    st = c.state0
    st[M._S_A0], st[M._S_FLAG] = x0[1], 1.0
    M._cold_start(c.data, st, x0)
    xs, us, _ = M._views(c.data, st)
    assert st[M._S_JN] < c.rho  # the plan reaches the catch
    x1 = xs[1].copy()  # one knot later, on the plan
    warm = st.copy()
    assert M._warm_update(c.data, warm, x1, 1)
    cold = c.state0
    cold[M._S_A0], cold[M._S_FLAG] = x0[1], 1.0
    M._cold_start(c.data, cold, x1)
    uw, uc = M._views(c.data, warm)[1], M._views(c.data, cold)[1]
    assert np.array_equal(warm[M._S_GOAL : M._S_GOAL + 4], cold[M._S_GOAL : M._S_GOAL + 4])
    assert abs(uw[0] - uc[0]) < 1e-3 * c.torque_limit
    assert np.max(np.abs(uw - uc)) < 1e-2 * c.torque_limit


def test_catch_is_lqr_inside_its_region():
    c = MPC(PAPER, torque_limit=150.0, **SMALL)
    x = np.array([1e-3, -1e-3, 0.0, 0.0])
    assert c.in_lqr_region(x)
    c.reset()
    assert c(0.0, x) == pytest.approx(-float(c.K @ x))
    assert c.stats["mode"] == 1.0


def test_elbow_goal_stays_within_the_bound():
    goal = np.empty(4)
    end = np.array([0.3, 14.0, 0.0, 0.0])  # nearest elbow copy 4π
    M._goal_from(end, 3.0, 1.5 * math.pi, goal)  # copies within 3 ± 1.5π: 0 and 2π
    assert goal[1] == pytest.approx(2 * math.pi) and goal[0] == 0.0
    M._goal_from(end, 3.0, 0.0, goal)
    assert goal[1] == pytest.approx(4 * math.pi)  # no bound: the nearest copy
    M._goal_from(end, 0.0, 1.5 * math.pi, goal)
    assert goal[1] == 0.0  # only the copy 0 is within 1.5π of θa(0) = 0


def test_a_run_from_t0_without_reset_starts_a_new_row():
    c = MPC(PAPER, torque_limit=150.0, **SMALL)
    x0 = np.array([1.0, 2.0, 0.0, 0.0])
    first = simulate(PAPER, c, x0, 0.3, dt=1e-3)
    second = simulate(PAPER, c, x0, 0.3, dt=1e-3)  # no reset in between
    assert np.array_equal(first.u, second.u)
    assert c.stats["cold_starts"] == 1.0


def test_family_builds_the_controller_and_a_design_loads():
    fam = family("mpc")
    ctrl = fam.build(PAPER, {"limit": 100.0, "horizon": 80.0})
    assert isinstance(ctrl, MPC) and ctrl.torque_limit == 100.0 and ctrl.horizon == 80
    d = Design.from_dict(
        Design("mpc", {"limit": 100.0, "horizon": 80.0}, PAPER, torque_limit=100.0).to_dict()
    )
    assert d.values["horizon"] == 80.0 and d.torque_limit == 100.0


def test_elbow_range_window_keeps_the_whole_range_below_the_bound():
    """With ``elbow_range`` W the allowed window is [max θa − W, min θa + W] of the angles
    measured so far; without it, the window is θa(0) ± elbow_bound (unchanged)."""
    w = 1.8 * math.pi
    c = MPC(PAPER, torque_limit=150.0, elbow_range=w, **SMALL)
    st = c.state0
    st[M._S_LO], st[M._S_HI] = -1.0, 2.0
    centre, half = M._elbow_window(c.data, st)
    assert centre - half == pytest.approx(2.0 - w) and centre + half == pytest.approx(-1.0 + w)
    st[M._S_LO], st[M._S_HI] = 0.0, 3.0 * w  # overrun: the window stays a window
    assert M._elbow_window(c.data, st)[1] == pytest.approx(0.25 * w)
    b = MPC(PAPER, torque_limit=150.0, elbow_bound=1.5 * math.pi, **SMALL)
    sb = b.state0
    sb[M._S_A0] = 0.7
    assert M._elbow_window(b.data, sb) == (0.7, 1.5 * math.pi)


def test_the_row_state_tracks_the_elbow_range_measured():
    c = MPC(PAPER, torque_limit=150.0, elbow_range=1.8 * math.pi, **SMALL)
    tr = _run(c, [2.5, -2.0, 0.0, 0.0], 0.4)
    assert c._state[M._S_LO] == pytest.approx(tr.x[:, 1].min())
    assert c._state[M._S_HI] == pytest.approx(tr.x[:, 1].max())


@pytest.mark.parametrize("kw", [{"elbow_range": -1.0}, {"elbow_range": 5.0, "elbow_bound": 4.0}])
def test_elbow_range_is_validated(kw):
    with pytest.raises(ValueError, match="elbow_range"):
        MPC(PAPER, torque_limit=150.0, **kw)


def test_a_warm_update_moves_a_goal_the_range_window_has_left():
    w = 1.9 * math.pi
    c = MPC(PAPER, torque_limit=150.0, elbow_range=w, **dict(SMALL, cold_iterations=5))
    x0 = np.array([2.5, -2.0, 0.0, 0.0])
    st = c.state0
    st[M._S_A0] = st[M._S_LO] = st[M._S_HI] = x0[1]
    st[M._S_FLAG] = 1.0
    M._cold_start(c.data, st, x0)
    g0 = st[M._S_GOAL + 1]
    centre, half = M._elbow_window(c.data, st)
    assert abs(g0 - centre) <= half  # chosen inside the window
    st[M._S_LO] = st[M._S_HI] = g0 + w + 1.0  # the window is now [g0 + 1, g0 + 2w + 1]
    M._warm_update(c.data, st, x0, 1)
    g1 = st[M._S_GOAL + 1]
    centre, half = M._elbow_window(c.data, st)
    assert g1 != g0 and abs(g1 - centre) <= half and g1 % (2 * math.pi) == pytest.approx(0.0)
