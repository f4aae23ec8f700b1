"""RealAIGym's protocols on this package's plant: leaderboard run and global-policy test."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot.analysis import realaigym as rg
from acrobot.controllers.spong import SpongSwingUp
from acrobot.dynamics import _accel_tq, bias, mass_matrix
from acrobot.params import AcrobotParams

SHORT = rg.GlobalPolicyConfig(n_disturbances=2, t_final=6.0)


def test_shoulder_torque_acceleration_is_the_solve(realaigym_v2):
    rng = np.random.default_rng(3)
    for x in rng.uniform(-3, 3, (10, 4)):
        tp, ta = rng.uniform(-6, 6, 2)
        want = np.linalg.solve(
            mass_matrix(realaigym_v2, x), np.array([tp, ta]) - bias(realaigym_v2, x[:2], x[2:])
        )
        got = _accel_tq(realaigym_v2.plant_array(), *x, tp, ta, 0.0, 0.0)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_leaderboard_run_layout_and_swingup(realaigym_v2):
    run = rg.leaderboard_run(realaigym_v2, SpongSwingUp(realaigym_v2, torque_limit=6.0), "v2")
    tr = run.trajectory
    assert tr.t.shape == (5000,) and tr.t[0] == 0.0 and tr.t[-1] == pytest.approx(9.998)
    np.testing.assert_array_equal(tr.x[0], [-math.pi, 0, 0, 0])
    assert np.all(tr.u[:, 0] == 0.0) and np.max(np.abs(tr.u[:, 1])) <= 6.0
    assert run.criteria.success == 1  # Spong's default gains swing their plant up and hold
    assert run.score == rg.real_ai_score(run.criteria, "v2")
    with pytest.raises(ValueError, match="v1 or v2"):
        rg.leaderboard_run(realaigym_v2, None, "v3")


def test_reset_draws():
    cfg = rg.GlobalPolicyConfig()
    goals, times = rg.draw_resets(cfg, seed=5, n_episodes=50)
    assert goals.shape == (50, 15, 2) and times.shape == (50, 16)
    assert np.all(goals[..., 0] >= -2 * np.pi) and np.all(goals[..., 0] < 0)  # q1 in [-π, π)
    assert np.all(np.abs(goals[..., 1]) <= np.pi)
    base = np.linspace(3.75, 56.25, 15)
    assert np.all(np.abs(times[:, :15] - base) <= 1.0) and np.all(np.isinf(times[:, 15]))
    again, _ = rg.draw_resets(cfg, seed=5, n_episodes=50)
    np.testing.assert_array_equal(goals, again)
    # legacy: exactly their draws after np.random.seed(seed)
    lg, lt = rg.draw_resets(cfg, seed=777, n_episodes=1, legacy=True)
    np.random.seed(777)  # noqa: NPY002 (their global seeding, deliberately)
    states = np.random.uniform(0.0, 2 * np.pi, (151, 4)) - np.pi  # noqa: NPY002
    jitter = np.linspace(3.75, 56.25, 15) + 2.0 * (np.random.rand(15) - 0.5)  # noqa: NPY002
    np.testing.assert_array_equal(lg[0, :, 0], states[:15, 0] - np.pi)
    np.testing.assert_array_equal(lt[0, :15], jitter)


def test_global_policy_compiled_equals_python(realaigym_v2):
    ctrl = SpongSwingUp(realaigym_v2, torque_limit=6.0)
    a = rg.global_policy(realaigym_v2, ctrl, n_episodes=2, seed=4, cfg=SHORT, engine="compiled")
    b = rg.global_policy(realaigym_v2, ctrl, n_episodes=2, seed=4, cfg=SHORT, engine="python")
    np.testing.assert_array_equal(a.uptime, b.uptime)
    np.testing.assert_array_equal(a.record.x, b.record.x)
    np.testing.assert_array_equal(a.record.u, b.record.u)
    t, n = 0.0, 0
    while t < SHORT.t_final:  # their clock: accumulated, so 6 s is 3001 steps of 2 ms
        t, n = t + SHORT.dt, n + 1
    assert a.record.t.shape == (n,) == (3001,)
    # the uptime is their get_uptime on the record
    assert a.uptime[0] == pytest.approx(rg.uptime(realaigym_v2, a.record), abs=1e-9)


def test_global_policy_resets_drive_both_joints_for_their_length(realaigym_v2):
    """Passive plant: the only torques are the resets' PID + gravity compensation, on both
    joints, for ``reset_length`` (101 steps of 2 ms: the timer must exceed 0.2 s)."""
    res = rg.global_policy(realaigym_v2, None, n_episodes=1, seed=2, cfg=SHORT, engine="python")
    on = np.any(res.record.u != 0.0, axis=1)
    edges = np.flatnonzero(np.diff(on.astype(int)))
    assert res.resets[0] == 2 and len(edges) == 4
    _, times = rg.draw_resets(SHORT, seed=2, n_episodes=1)
    starts = res.record.t[edges[::2] + 1]
    np.testing.assert_allclose(starts, times[0, :2], atol=0.002 + 1e-9)
    assert list(edges[1::2] - edges[::2]) == [101, 101]
    assert np.max(np.abs(res.record.u)) <= 6.0
    with pytest.raises(ValueError, match="compiled"):
        rg.global_policy(realaigym_v2, lambda t, x: 0.0, n_episodes=1, engine="compiled")


def test_planned_swingup_is_followed_exactly_and_swings_up(realaigym_v2):
    """The iLQR plan is made on the protocol's own step, so the closed loop reproduces it
    (TVLQR corrections zero); it ends near upright and LQR holds it."""
    from acrobot.controllers.planning import planned_swingup

    warm = rg.leaderboard_run(realaigym_v2, rg.make_entry("spong", realaigym_v2, "v2"), "v2")
    ctrl = planned_swingup(
        realaigym_v2, t_plan=2.0, r=8.0, torque_limit=2.5, us0=warm.trajectory.u[:1000, 1]
    )
    assert ctrl.info["cost"][-1] < ctrl.info["cost"][0]
    run = rg.leaderboard_run(realaigym_v2, ctrl, "v2")
    x = run.trajectory.x[:1001]
    np.testing.assert_allclose(x, ctrl.xs, atol=1e-9)
    assert np.max(np.abs(run.trajectory.u[:, 1])) <= 2.5
    assert run.criteria.success == 1 and run.criteria.swingup_time < 2.0
    with pytest.raises(ValueError, match="leaderboard"):
        rg.make_entry("ilqr", realaigym_v2, "v3")


@pytest.mark.parametrize("entry, version", [("spong", "v1"), ("ilqr", "v1"), ("ilqr", "v2")])
def test_our_entries_beat_their_best_published_score(entry, version):
    """The claim of the README: on their plant and protocol, above every published row."""
    params = AcrobotParams.realaigym(version)
    best = max(float(cells[-1]) for *_, cells in rg.PUBLISHED[version][1])
    run = rg.leaderboard_run(params, rg.make_entry(entry, params, version), version)
    assert run.criteria.success == 1
    assert round(run.score, 3) > best
