"""Stateful controllers and a control period, in every engine.

A compiled controller that counts its own updates (``state[0] += 1``) and returns a torque
proportional to the count reports, through its state or its torque, how often each engine
updated it; its stateless twin computes the same count from the clock, so that every
protocol built on the engines (compare, robustness, basin) must give it the same results,
bit for bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from acrobot import LQR, AcrobotParams, simulate
from acrobot.analysis.basin import basin_map
from acrobot.analysis.compare import compare_controllers
from acrobot.analysis.realaigym import GlobalPolicyConfig, global_policy
from acrobot.analysis.robustness import RobustnessConfig, robustness_benchmark
from acrobot.batch import engine, simulate_many
from acrobot.batch.metrics import run_metrics
from acrobot.batch.perturbed import run_perturbed
from acrobot.controllers import Compiled, ControllerError, KernelSpec, Sampled, Saturated
from acrobot.kernels import controller_spec

PARAMS = AcrobotParams.paper()
DT = 1e-3
SCALE = 1e-4  # [N m] per update: the torque tells the count without moving the plant much


@numba.njit(cache=True)
def counter(data, state, t, thp, tha, dthp, dtha):
    """Counts its updates in state[0]; τa = data[0] × count."""
    state[0] += 1.0
    return data[0] * state[0]


@numba.njit(cache=True)
def clock(data, t, thp, tha, dthp, dtha):
    """The counter's stateless twin: the count of updates at t from the clock (updates at
    the steps 0, p, 2p, ... of dt = data[1], p = data[2])."""
    return data[0] * (np.round(t / (data[1] * data[2])) + 1.0)


def _counter(period: int = 1) -> Compiled:
    return Compiled(counter, [SCALE], state0=[0.0], period=period, name="counter")


def _clock(period: int = 1) -> Compiled:
    return Compiled(clock, [SCALE, DT, float(period)], period=period, name="clock")


def _x0s(n: int) -> np.ndarray:
    rng = np.random.default_rng(3)
    x = np.zeros((n, 4))
    x[:, 0] = rng.uniform(-0.05, 0.05, n)
    x[:, 1] = rng.uniform(-0.1, 0.1, n)
    return x


def _updates(n: int, period: int) -> int:
    """Control updates over samples 0..n (the last one included when on the grid)."""
    return n // period + 1


# ------------------------------------------------------------------ the declaration
def test_compiled_declares_state_and_period():
    c = _counter(3)
    spec = c.kernel_spec()
    assert spec.period == 3 and np.array_equal(spec.state0, [0.0])
    assert c.stateful and c.control_period == 3
    row = controller_spec(Saturated(c, 1.0))
    assert row.period == 3 and np.array_equal(row.state0, [0.0]) and row.torque_limit == 1.0
    assert "state0=[0]" in repr(c) and "period=3" in repr(c)
    with pytest.raises(ControllerError, match="period"):
        Compiled(counter, [SCALE], state0=[0.0], period=0)
    with pytest.raises(ControllerError, match="state0"):
        Compiled(counter, [SCALE], state0=[math.nan])
    with pytest.raises(ValueError, match="period"):
        KernelSpec(kind=2, data=np.zeros(4), period=1.5)
    with pytest.raises(ValueError, match="period"):
        Sampled(LQR(PARAMS), 0)


def test_python_path_resets_and_counts():
    c = _counter()
    assert c(0.0, np.zeros(4)) == SCALE and c(0.0, np.zeros(4)) == 2 * SCALE
    c.reset()
    assert np.array_equal(c.state, [0.0])
    n = 250
    tr = simulate(PARAMS, c, _x0s(1)[0], n * DT, DT)  # resets first
    assert np.array_equal(c.state, [n + 1])
    assert np.array_equal(tr.u, SCALE * np.arange(1, n + 2))


# ------------------------------------------------------------------ one trajectory
@pytest.mark.parametrize("period", [1, 3, 7])
def test_period_holds_the_torque_exactly_k_steps(period):
    n = 200
    x0 = _x0s(1)[0]
    py = simulate(PARAMS, _counter(period), x0, n * DT, DT, engine="python")
    cc = simulate(PARAMS, _counter(period), x0, n * DT, DT, engine="compiled")
    count = np.arange(n + 1) // period + 1  # the update in charge of each sample
    assert np.array_equal(py.u, SCALE * count)
    assert np.array_equal(cc.u, py.u) and np.array_equal(cc.x, py.x)  # Python = compiled
    assert cc.info["controller_state"] == [_updates(n, period)]
    lqr = simulate(PARAMS, Sampled(LQR(PARAMS), period), x0, n * DT, DT, engine="compiled")
    lqr_py = simulate(PARAMS, Sampled(LQR(PARAMS), period), x0, n * DT, DT)
    assert np.array_equal(lqr.x, lqr_py.x) and np.array_equal(lqr.u, lqr_py.u)
    blocks = lqr.u[: n // period * period].reshape(-1, period)
    assert np.all(blocks == blocks[:, :1])  # held within each period
    if period > 1:
        assert np.all(np.diff(blocks[:, 0]) != 0)  # and updated at each period's start


# ------------------------------------------------------------------ the batch engines
@pytest.mark.parametrize("precision", ["exact", "fast"])
def test_simulate_many_counts_per_row(precision):
    n, period = 300, 4
    x0s = _x0s(11)
    ctrls = [_counter(period) if i % 2 else _clock(period) for i in range(11)]
    res = simulate_many(PARAMS, ctrls, x0s, n * DT, DT, record_every=1, precision=precision)
    st = res.controller_state
    assert st.shape == (11, 1)
    assert np.array_equal(st[1::2, 0], np.full(5, _updates(n, period)))
    assert np.array_equal(st[0::2, 0], np.zeros(6))  # stateless rows: zero-padded
    assert np.array_equal(res.u[1], res.u[0])  # the counter's torques are its twin's
    for i in range(11):  # the same torques as the Python path, sample for sample
        py = simulate(PARAMS, ctrls[i], x0s[i], n * DT, DT)
        assert np.array_equal(res.x[i], py.x) and np.array_equal(res.u[i], py.u), i


def test_sampled_builtin_kind_on_the_simd_kernel():
    n, period = 400, 3
    x0s = _x0s(13)
    spong = AcrobotParams.spong()  # LQR balances it from a few degrees off
    ctrl = Sampled(LQR(spong), period)
    ex = simulate_many(spong, ctrl, x0s, n * DT, DT, record_every=1)
    fa = simulate_many(spong, ctrl, x0s, n * DT, DT, record_every=1, precision="fast")
    assert fa.info["precision"] == "fast" and not ex.diverged.any()
    np.testing.assert_allclose(fa.x, ex.x, rtol=1e-9, atol=1e-12)
    for u in (ex.u, fa.u):
        blocks = u[:, : n // period * period].reshape(13, -1, period)
        assert np.all(blocks == blocks[:, :, :1])
    one = simulate_many(spong, LQR(spong), x0s, n * DT, DT, precision="fast")
    assert not np.array_equal(one.x_final, fa.x_final)  # the period acted


def test_state_survives_time_blocks(monkeypatch):
    """A long run cut into compiled calls updates the controller as one call does."""
    n, period = 3000, 3
    x0s = _x0s(2)
    whole = simulate_many(PARAMS, _counter(period), x0s, n * DT, DT, record_every=6)
    monkeypatch.setattr(engine, "TIME_INVARIANT_KINDS", engine.TIME_INVARIANT_KINDS | {7})
    monkeypatch.setattr(engine, "BLOCK_STEPS", 700)
    assert engine.plan_blocks(2, n, 2, 6, True, period)[1] < n
    split = simulate_many(PARAMS, _counter(period), x0s, n * DT, DT, record_every=6)
    assert np.array_equal(split.controller_state, whole.controller_state)
    assert whole.controller_state[0, 0] == _updates(n, period)
    for k in ("x_final", "max_abs_torque", "x", "u", "theta_a_range"):
        assert np.array_equal(getattr(split, k), getattr(whole, k)), k


@pytest.mark.parametrize("precision", ["exact", "fast"])
def test_metrics_and_perturbed_kernels_count(precision):
    n, period = 250, 6
    x0s = np.repeat(_x0s(3), 2, axis=0)  # each start under the counter and under its twin
    p_rows = PARAMS.plant_array()[None, :]
    specs = [controller_spec(_counter(period)), controller_spec(_clock(period))]
    c_idx = np.array([0, 1] * 3)
    z = np.zeros(6, dtype=np.int64)
    want = np.where(c_idx == 0, _updates(n, period), 0)
    m = run_metrics(p_rows, z, specs, c_idx, x0s, n, DT, 1e5, 0.1, 0.1, precision=precision)
    assert np.array_equal(m["controller_state"][:, 0], want)
    for key in ("x_final", "max_abs_torque", "effort", "smoothness"):
        assert np.array_equal(m[key][0::2], m[key][1::2]), key
    rng = np.random.default_rng(0)
    kw = dict(delays=np.array([0, 0, 2, 2, 1, 1]), lags=0.5, precision=precision,
              tnoise=rng.normal(0, 0.1, (1, n + 1)),
              vnoise=rng.normal(0, 0.1, (1, n + 1, 2)))  # fmt: skip
    r = run_perturbed(p_rows, specs, x0s, n, DT, c_idx=c_idx, **kw)
    assert np.array_equal(r["controller_state"][:, 0], want)
    for key in ("x_final", "max_abs_torque", "effort", "max_dev"):
        assert np.array_equal(r[key][0::2], r[key][1::2]), key


def test_protocols_run_the_counter_as_its_clock_twin():
    """compare (metrics kernel), robustness (perturbed kernel) and basin (simulate_many):
    the counter and its stateless twin give the same results everywhere."""
    period = 4
    x0s = _x0s(3)
    cmp = compare_controllers(PARAMS, {"counter": _counter(period), "clock": _clock(period)},
                              x0s, 0.5)  # fmt: skip
    for k, v in cmp.rows["counter"].items():
        assert np.array_equal(v, cmp.rows["clock"][k], equal_nan=True), k
    assert np.all(cmp.rows["counter"]["max_abs_torque"] == SCALE * _updates(500, period))
    cfg = RobustnessConfig.quick(t_final=1.5)
    rob = robustness_benchmark(PARAMS, {"counter": _counter(period), "clock": _clock(period)},
                               cfg, seed=2)  # fmt: skip
    sel = rob.runs["controller"] == "counter"
    assert sel.sum() == (~sel).sum() > 0
    for k in ("held", "diverged", "max_dev_deg", "max_abs_torque", "effort"):
        assert np.array_equal(rob.runs[k][sel], rob.runs[k][~sel], equal_nan=True), k
    grid = dict(thp_deg=(-2.0, 2.0, 2), tha_deg=(-2.0, 2.0, 2), t_final=0.3)
    a = basin_map(PARAMS, _counter(period), **grid)
    b = basin_map(PARAMS, _clock(period), **grid)
    for v in ("converged", "x_final", "max_abs_torque"):
        assert np.array_equal(a[v].values, b[v].values, equal_nan=True), v
    assert np.all(a["max_abs_torque"].values == SCALE * _updates(300, period))


# ------------------------------------------------------------------ RealAIGym's resets
@pytest.mark.parametrize("period", [1, 3])
def test_global_policy_resets_the_state(period):
    cfg = GlobalPolicyConfig(n_disturbances=3, t_final=4.0)
    ctrl = _counter(period)
    cc = global_policy(PARAMS, ctrl, n_episodes=1, seed=5, cfg=cfg, engine="compiled")
    py = global_policy(PARAMS, ctrl, n_episodes=1, seed=5, cfg=cfg, engine="python")
    assert np.array_equal(cc.uptime, py.uptime) and np.array_equal(cc.resets, py.resets)
    assert np.array_equal(cc.record.u, py.record.u) and np.array_equal(cc.record.x, py.record.x)
    u = cc.record.u
    free = u[:, 0] == 0.0  # no shoulder torque: the swing-up controller is in charge
    assert cc.resets[0] == 3 and not free.all()
    # each stretch in charge restarts the count at 1 and updates it every `period` steps
    starts = np.flatnonzero(free & ~np.r_[False, free[:-1]])
    for s in starts:
        e = s
        while e < free.size and free[e]:
            e += 1
        want = SCALE * (np.arange(e - s) // period + 1)
        np.testing.assert_array_equal(u[s:e, 1], np.minimum(want, 6.0))
    assert ctrl.state[0] == (e - starts[-1] + period - 1) // period  # the Python path's
