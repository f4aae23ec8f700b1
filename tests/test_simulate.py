"""Integrators: invariants, convergence orders, the zero-order hold, pushes, errors, io."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams, ComSip, Push, SimulationError, Trajectory, simulate
from acrobot import dynamics as dyn

from .test_dynamics import RIGID

PAPER = AcrobotParams.paper()
X_PASSIVE = np.array([np.radians(120.0), np.radians(-70.0), 1.0, -2.0])


@pytest.mark.parametrize("params", [PAPER, RIGID])
def test_passive_energy_conserved_adaptive(params):
    tr = simulate(params, None, X_PASSIVE, t_final=10.0, dt=1e-2, method="adaptive",
                  rtol=1e-12, atol=1e-12)  # fmt: skip
    e = tr.energy
    scale = np.abs(dyn.kinetic_energy(params, tr.x)).max() + abs(e[0])
    # DOP853 at 1e-12 leaves ~1e-11 relative drift over 10 s of large chaotic motion
    assert np.abs(e - e[0]).max() / scale < 1e-9
    assert np.all(tr.u == 0.0)


def test_rk4_energy_error_is_fourth_order():
    dts = np.array([0.02, 0.01, 0.005, 0.0025])
    errs = []
    for dt in dts:
        tr = simulate(PAPER, None, X_PASSIVE, t_final=2.0, dt=dt)
        errs.append(np.abs(tr.energy - tr.energy[0]).max())
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    # classical RK4: global error O(dt^4); the fit over a factor 8 in dt lands within ±0.4
    assert 3.6 < slope < 4.4, (slope, errs)


def test_rk4_without_hold_agrees_with_adaptive():
    ctrl = ComSip(PAPER)
    x0 = np.radians([0.0, 5.0, 0.0, 0.0])
    ref = simulate(PAPER, ctrl, x0, 2.0, dt=1e-3, method="adaptive", rtol=1e-13, atol=1e-13)
    tr = simulate(PAPER, ctrl, x0, 2.0, dt=2.5e-4, zoh=False)
    # measured 8e-10 at dt = 0.25 ms (4th order: 2e-7 at 1 ms); the fast closed-loop pole
    # at −57/s sets the constant
    assert np.abs(tr.x[::4] - ref.x).max() < 1e-8


def test_zero_order_hold_difference_is_first_order_in_dt():
    ctrl = ComSip(PAPER)
    x0 = np.radians([0.0, 5.0, 0.0, 0.0])
    ref = simulate(PAPER, ctrl, x0, 2.0, dt=1e-3, method="adaptive", rtol=1e-12, atol=1e-12)
    dts = np.array([1e-3, 5e-4, 2e-4, 1e-4])
    diffs = []
    for dt in dts:
        tr = simulate(PAPER, ctrl, x0, 2.0, dt=dt)
        k = int(round(1e-3 / dt))
        diffs.append(np.abs(tr.x[::k] - ref.x).max())
    slope = np.polyfit(np.log(dts), np.log(diffs), 1)[0]
    # holding the torque over a step is an O(dt) perturbation of the continuous loop
    assert 0.9 < slope < 1.1, (slope, diffs)


def test_push_is_jt_f_by_virtual_work():
    """The push enters as Jᵀ F: its generalized force does the virtual work F · δtip."""
    f = np.array([5.0, -2.0])
    eps = 1e-6
    rng = np.random.default_rng(30)
    for _ in range(20):
        x = np.concatenate([rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2)])
        m = dyn.mass_matrix(RIGID, x[:2])
        dqdd = dyn.forward_dynamics(RIGID, x, 0.0, f)[2:] - dyn.forward_dynamics(RIGID, x)[2:]
        gen = m @ dqdd
        for k in range(2):
            e = np.zeros(2)
            e[k] = eps
            dtip = dyn.tip_position(RIGID, x[:2] + e)[1] - dyn.tip_position(RIGID, x[:2] - e)[1]
            assert gen[k] == pytest.approx(f @ dtip / (2 * eps), abs=1e-7)


def test_push_window_changes_motion_only_inside():
    x0 = np.zeros(4)
    tr = simulate(PAPER, None, x0, 1.0, dt=1e-3, push=Push(5.0, 0.0, 0.5, 0.8))
    k = np.searchsorted(tr.t, 0.5)
    assert np.all(tr.x[: k + 1] == 0.0)  # upright is an equilibrium until the push
    # pushed toward +x, the tip moves to +x (the joints may turn either way)
    assert dyn.tip_position(PAPER, tr.x[-1, :2])[1, 0] > 0.0
    assert tr.push == Push(5.0, 0.0, 0.5, 0.8)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"x0": [0.0, 0.0, 0.0]}, "4 entries"),
        ({"x0": [0.0, math.nan, 0.0, 0.0]}, "finite"),
        ({"dt": 0.0}, "dt"),
        ({"dt": -1e-3}, "dt"),
        ({"t_final": 0.0}, "t_final"),
        ({"method": "euler"}, "method"),
        ({"torque_limit": -1.0}, "torque limit"),
        ({"push": (1.0, 0.0, 2.0, 1.0)}, "t_start < t_end"),
    ],
)
def test_bad_arguments(kwargs, match):
    args = {"x0": np.zeros(4), "t_final": 1.0, "dt": 1e-3, "method": "rk4"}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        simulate(PAPER, ComSip(PAPER), **args)


@pytest.mark.parametrize("method", ["rk4", "adaptive"])
def test_blow_up_names_time_and_state(method):
    def wild(t, x):
        return 1e9 * math.exp(min(t, 50.0) * 20.0)

    with pytest.raises(SimulationError, match=r"at t = .* state = \["):
        simulate(PAPER, wild, np.zeros(4), 5.0, dt=1e-3, method=method, atol=1e-6, rtol=1e-6)


def test_torque_limit_clips():
    tr = simulate(PAPER, ComSip(PAPER), np.radians([10, -35, 0, 0]), 0.5, torque_limit=20.0)
    assert np.abs(tr.u).max() == pytest.approx(20.0)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_trajectory_round_trip(tmp_path, suffix):
    tr = simulate(PAPER, ComSip(PAPER), np.radians([10, -35, 0, 0]), 0.2,
                  push=(5.0, 0.0, 0.05, 0.1))  # fmt: skip
    back = Trajectory.load(tr.save(tmp_path / f"run{suffix}"))
    np.testing.assert_array_equal(back.t, tr.t)
    np.testing.assert_array_equal(back.x, tr.x)
    np.testing.assert_array_equal(back.u, tr.u)
    assert back.params == tr.params and back.push == tr.push
    np.testing.assert_allclose(back.r_s, tr.r_s)


def test_trajectory_load_errors(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        Trajectory.load(tmp_path / "none.npz")
    bad = tmp_path / "bad.csv"
    bad.write_text("nonsense\n1,2\n")
    with pytest.raises(ValueError, match="malformed"):
        Trajectory.load(bad)
    with pytest.raises(ValueError, match="format"):
        Trajectory.load(bad.rename(tmp_path / "bad.txt"))


def test_rk4_without_hold_follows_a_time_varying_torque():
    """``zoh=False`` evaluates the torque at each stage's own time (t, t + h/2, t + h): with
    τa(t) = 4 sin(5 t) it agrees with DOP853 to RK4's accuracy (a stage at the wrong time
    would be a first-order error, ~1e-4 here)."""

    def wave(t, x):
        return 4.0 * math.sin(5.0 * t)

    x0 = np.array([np.pi - 0.3, 0.4, 0.0, 0.0])  # swinging near hanging, not chaotic
    ref = simulate(PAPER, wave, x0, 1.0, dt=1e-2, method="adaptive", rtol=1e-12, atol=1e-12)
    tr = simulate(PAPER, wave, x0, 1.0, dt=2e-3, zoh=False)
    # measured 7.0e-9, 4.3e-10, 2.8e-11 at dt = 2, 1, 0.5 ms: fourth order
    assert np.abs(tr.x[::5] - ref.x).max() < 5e-8


def test_state_ok_bounds_rates_inclusively_and_refuses_any_non_finite_entry():
    from acrobot.integrate import state_ok, steps

    r = 50.0
    assert state_ok(0.1, -0.2, r, -r, r)  # "at most runaway": the bound itself is fine
    assert not state_ok(0.1, -0.2, math.nextafter(r, math.inf), 0.0, r)
    assert not state_ok(0.1, -0.2, 0.0, -math.nextafter(r, math.inf), r)
    for k in range(4):
        for bad in (math.nan, math.inf, -math.inf):
            x = [0.1, -0.2, 1.0, -1.0]
            x[k] = bad
            assert not state_ok(*x, math.inf), (k, bad)
    assert steps(2.0, 1e-3) == 2000 and steps(1.0, 0.3) == 3 and steps(1.0, 0.4) == 2
