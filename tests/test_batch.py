"""The batch engine against the reference simulator.

Every row of :func:`acrobot.batch.simulate_many` must be the trajectory of
``simulate(..., method="rk4", engine="python")`` from the same initial state: the kernel does
the same floating-point operations in the same order through the same compiled model core, so
the results are expected to be bit-identical. The tolerance used, ``TOL = 1e-10`` (absolute,
on angles in rad and rates in rad/s of order 1-10), only leaves room for a different but
equally correct rounding (e.g. a fused multiply-add chosen by LLVM); any difference in the
scheme itself (stage times, hold, push window, clipping) is of the order of the RK4 local
error h^5 ~ 1e-15 per step growing to > 1e-8 over a run, or far larger, and fails it.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from acrobot import (
    LQR,
    AcrobotParams,
    ComSip,
    ConvergenceCriterion,
    Push,
    Saturated,
    SimulationError,
    kernels,
    simulate,
)
from acrobot.batch import CONTROL_KINDS, simulate_many
from acrobot.batch import engine as batch_engine
from acrobot.controllers import Compiled, ComSipThenLQR, EnergyLQR, NonCollocatedPFL, SpongSwingUp
from acrobot.controllers.base import KIND_NAMES


@numba.njit
def _user_lqr(data, t, thp, tha, dthp, dtha):
    """A user's function for kind 7 (acrobot.controllers.Compiled): τa = -K x."""
    return -(data[0] * thp + data[1] * tha + data[2] * dthp + data[3] * dtha)


TOL = 1e-10  # see module docstring
PARAMS = AcrobotParams.paper()
T_FINAL = 1.0  # [s]: 1000 steps, enough for the push window and the limits to act

CONTROLLERS = {
    "comsip-literal": ComSip(PARAMS),
    "comsip-consistent": ComSip(PARAMS, gains=(300.0, 200.0, 100.0, 50.0), variant="consistent"),
    "lqr": LQR(PARAMS),
    "saturated-comsip": Saturated(ComSip(PARAMS), torque_limit=40.0),
    "passive": None,
}


def _x0s(name: str, rows: int = 4, seed: int = 0) -> np.ndarray:
    """Random initial states each controller survives for T_FINAL (LQR's basin on the
    point-mass plant is small: about 0.01 rad; the others tolerate large angles)."""
    rng = np.random.default_rng(seed)
    scale = np.array([0.005, 0.005, 0.01, 0.01]) if name == "lqr" else np.array([0.3, 0.6, 1, 1])
    return rng.uniform(-1.0, 1.0, (rows, 4)) * scale


def _reference(controller, x0s, t_final, **kw):
    return [
        simulate(PARAMS, controller, x0, t_final, method="rk4", engine="python", **kw) for x0 in x0s
    ]


@pytest.mark.parametrize("name", list(CONTROLLERS))
@pytest.mark.parametrize("loaded", [False, True], ids=["free", "push+limit"])
def test_rows_equal_reference(name, loaded):
    """Final states, recorded states and torques, peak torque and flags equal the reference."""
    ctrl = CONTROLLERS[name]
    x0s = _x0s(name)
    kw = {"push": Push(15.0, -5.0, 0.2, 0.35), "torque_limit": 25.0} if loaded else {}
    crit = ConvergenceCriterion()
    res = simulate_many(PARAMS, ctrl, x0s, T_FINAL, criterion=crit, record_every=1, **kw)
    refs = _reference(ctrl, x0s, T_FINAL, **kw)
    for i, tr in enumerate(refs):
        np.testing.assert_allclose(res.x_final[i], tr.x[-1], rtol=0, atol=TOL)
        np.testing.assert_allclose(res.x[i], tr.x, rtol=0, atol=TOL)
        np.testing.assert_allclose(res.u[i], tr.u, rtol=0, atol=TOL)
        assert res.max_abs_torque[i] == pytest.approx(np.max(np.abs(tr.u)), abs=TOL)
        assert res.helicopter[i] == (np.ptp(tr.x[:, 1]) > 2 * math.pi)
        conv, settle = crit.evaluate(tr.t, tr.x)
        assert res.converged[i] == conv
        assert (math.isnan(settle) and math.isnan(res.settle_time[i])) or (
            res.settle_time[i] == settle
        )
    np.testing.assert_array_equal(res.t, refs[0].t)
    assert not res.diverged.any()
    if loaded and ctrl is not None:  # the limit must have been reached to test clipping
        assert res.max_abs_torque.max() == pytest.approx(25.0, abs=TOL)


def test_saturated_tighter_limit_wins():
    """Saturated(limit 10) inside torque_limit 25: the tighter 10 applies, as in simulate."""
    ctrl = Saturated(ComSip(PARAMS), torque_limit=10.0)
    x0s = _x0s("comsip-literal", rows=2, seed=5)
    res = simulate_many(PARAMS, ctrl, x0s, 0.3, torque_limit=25.0, record_every=1)
    for i, tr in enumerate(_reference(ctrl, x0s, 0.3, torque_limit=25.0)):
        np.testing.assert_allclose(res.x[i], tr.x, rtol=0, atol=TOL)
    assert res.max_abs_torque.max() == pytest.approx(10.0, abs=TOL)


def test_convergence_equals_criterion_evaluate():
    """In-kernel settle tracking equals ConvergenceCriterion.evaluate on the full trajectory,
    on a batch mixing rows that start inside, settle late, and do not settle in time."""
    lqr = CONTROLLERS["lqr"]
    crit = ConvergenceCriterion(angle_tol_deg=2.0, rate_tol=0.05, hold=0.5)
    rng = np.random.default_rng(1)
    x0s = np.vstack(
        [
            np.zeros(4),  # inside from the start: settle time 0
            np.array([0.0, 0.0, 0.01, -0.01]),  # inside, rates small
            rng.uniform(-1, 1, (4, 4)) * [0.001, 0.001, 0.002, 0.002],
            rng.uniform(-1, 1, (4, 4)) * [0.01, 0.01, 0.02, 0.02],
        ]
    )
    for t_final in (0.7, 1.5):
        res = simulate_many(PARAMS, lqr, x0s, t_final, criterion=crit)
        for i, tr in enumerate(_reference(lqr, x0s, t_final)):
            conv, settle = crit.evaluate(tr.t, tr.x)
            assert res.converged[i] == conv
            if conv:
                assert res.settle_time[i] == settle
            else:
                assert math.isnan(res.settle_time[i])
        if t_final == 1.5:  # the batch must exercise both outcomes and a late settle
            assert res.converged.any() and not res.converged.all()
            assert res.settle_time[0] == 0.0
            assert np.nanmax(res.settle_time) > 0.1  # one row enters the box late


def test_diverging_row_is_flagged_and_isolated():
    """A row that runs away is flagged at the time the reference raises; the others are
    exactly their single-row results."""
    lqr = CONTROLLERS["lqr"]
    x0s = np.array([[0.004, -0.003, 0.0, 0.01], [2.5, 1.0, 3.0, 0.0], [-0.002, 0.004, 0.01, 0.0]])
    res = simulate_many(PARAMS, lqr, x0s, T_FINAL, record_every=10)
    with pytest.raises(SimulationError) as err:
        simulate(PARAMS, lqr, x0s[1], T_FINAL)
    assert res.diverged.tolist() == [False, True, False]
    assert res.t_diverged[1] == pytest.approx(err.value.t, abs=1e-12)  # same sample time
    assert 0.01 < err.value.t < T_FINAL  # a genuine runaway over several steps
    np.testing.assert_allclose(res.x_final[1], err.value.x, rtol=TOL)  # |x| ~ 1e5 rad/s
    k = int(round(err.value.t / 1e-3)) // 10  # recorded samples from there on are NaN
    assert np.isnan(res.x[1, k + 1 :]).all() and np.isfinite(res.x[1, : k + 1]).all()
    assert not res.converged[1] and math.isnan(res.settle_time[1])
    assert np.isnan(res.t_diverged[[0, 2]]).all()
    for i in (0, 2):
        one = simulate_many(PARAMS, lqr, x0s[i : i + 1], T_FINAL, record_every=10)
        np.testing.assert_array_equal(res.x_final[i], one.x_final[0])
        np.testing.assert_array_equal(res.x[i], one.x[0])
        np.testing.assert_allclose(
            res.x_final[i], simulate(PARAMS, lqr, x0s[i], T_FINAL).x[-1], rtol=0, atol=TOL
        )


def test_absurd_gains_blow_up_in_one_step():
    """ComSip with gains 1e9 runs away at the first step; the passive row next to it is fine."""
    wild = ComSip(PARAMS, gains=(1e9, 1e9, 1e9, 1e9))
    x0s = np.array([[0.3, -0.5, 0.0, 0.0], [0.3, -0.5, 0.0, 0.0]])
    res = simulate_many(PARAMS, [wild, None], x0s, 0.2)
    assert res.diverged.tolist() == [True, False]
    assert res.t_diverged[0] == pytest.approx(1e-3, abs=1e-15)
    np.testing.assert_allclose(
        res.x_final[1], simulate(PARAMS, None, x0s[1], 0.2).x[-1], rtol=0, atol=TOL
    )


def test_helicopter_flag():
    """ComSip from (0.3, -0.5) spins the elbow (θa sweeps several turns) within 1.5 s."""
    tr = simulate(PARAMS, CONTROLLERS["comsip-literal"], [0.3, -0.5, 0.0, 0.0], 1.5)
    res = simulate_many(
        PARAMS, CONTROLLERS["comsip-literal"], [[0.3, -0.5, 0.0, 0.0], [0.01, 0.0, 0.0, 0.0]], 1.5
    )
    assert np.ptp(tr.x[:, 1]) > 2 * math.pi
    assert res.theta_a_range[0] == pytest.approx(np.ptp(tr.x[:, 1]), abs=TOL)
    assert res.helicopter.tolist() == [True, False]


def test_compiled_simulate_equals_python():
    """simulate(engine="compiled"/"auto") returns the reference Trajectory."""
    x0 = np.array([0.2, -0.4, 0.3, -0.2])
    for name, ctrl in CONTROLLERS.items():
        x = x0 * 0.02 if name == "lqr" else x0
        kw = {"push": (10.0, 3.0, 0.1, 0.25), "torque_limit": 30.0}
        ref = simulate(PARAMS, ctrl, x, T_FINAL, engine="python", **kw)
        for engine in ("compiled", "auto"):
            tr = simulate(PARAMS, ctrl, x, T_FINAL, engine=engine, **kw)
            np.testing.assert_array_equal(tr.t, ref.t)
            np.testing.assert_allclose(tr.x, ref.x, rtol=0, atol=TOL)
            np.testing.assert_allclose(tr.u, ref.u, rtol=0, atol=TOL)
            assert tr.info == ref.info


def test_compiled_simulate_raises_like_python():
    """A runaway raises the same SimulationError (message and time) on both engines."""
    x0 = [2.5, 1.0, 3.0, 0.0]
    errs = []
    for engine in ("python", "compiled"):
        with pytest.raises(SimulationError) as e:
            simulate(PARAMS, CONTROLLERS["lqr"], x0, T_FINAL, engine=engine)
        errs.append(e.value)
    assert str(errs[0]).split(" at t")[0] == str(errs[1]).split(" at t")[0]
    assert errs[0].t == errs[1].t


def test_engine_selection():
    """'auto' falls back to Python for other controllers and zoh=False; 'compiled' refuses."""

    def plain(t, x):
        return -5.0 * x[0]

    x0 = [0.1, 0.0, 0.0, 0.0]
    ref = simulate(PARAMS, plain, x0, 0.2)
    np.testing.assert_array_equal(simulate(PARAMS, plain, x0, 0.2, engine="auto").x, ref.x)
    for bad in (
        {"controller": plain},
        {"controller": Saturated(plain, 3.0)},
        {"controller": None, "zoh": False},
        {"controller": None, "method": "adaptive"},
    ):
        kw = dict(bad)
        ctrl = kw.pop("controller")
        with pytest.raises(ValueError, match="compiled"):
            simulate(PARAMS, ctrl, x0, 0.2, engine="compiled", **kw)
    with pytest.raises(ValueError, match="engine"):
        simulate(PARAMS, None, x0, 0.2, engine="fast")


def test_python_fallback_for_other_controllers():
    """A plain callable runs through simulate row by row, with the same results as the
    compiled run of the built-in controller it wraps (same compiled core)."""
    cs = CONTROLLERS["comsip-literal"]

    def wrapped(t, x):
        return cs(t, x)

    x0s = _x0s("comsip-literal", rows=2, seed=2)
    a = simulate_many(PARAMS, wrapped, x0s, 0.3, record_every=3)
    b = simulate_many(PARAMS, cs, x0s, 0.3, record_every=3)
    assert a.info["engine"] == "python" and b.info["engine"] == "compiled"
    for f in ("x_final", "x", "u", "max_abs_torque", "theta_a_range", "converged", "diverged"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=TOL)


def test_per_row_params_controllers_and_pushes():
    """Sequences of N plants, controllers and pushes: row i is the run with the i-th of each."""
    plants = [PARAMS, AcrobotParams.spong(), PARAMS]
    ctrls = [ComSip(PARAMS), LQR(AcrobotParams.spong()), Saturated(ComSip(PARAMS), 20.0)]
    pushes = [None, Push(1.0, 0.0, 0.1, 0.2), (5.0, 0.0, 0.0, 0.1)]
    x0s = np.array([[0.1, -0.2, 0.0, 0.0], [0.01, 0.0, 0.0, 0.0], [-0.2, 0.3, 0.1, 0.0]])
    res = simulate_many(plants, ctrls, x0s, 0.5, push=pushes, record_every=5)
    for i in range(3):
        tr = simulate(plants[i], ctrls[i], x0s[i], 0.5, push=pushes[i])
        np.testing.assert_allclose(res.x[i], tr.x[::5], rtol=0, atol=TOL)


def test_blocks_workers_and_record_stride(monkeypatch):
    """Splitting into blocks, the thread count and a stride not dividing n change nothing."""
    x0s = _x0s("comsip-literal", rows=5, seed=4)
    ctrl = CONTROLLERS["comsip-literal"]
    whole = simulate_many(PARAMS, ctrl, x0s, 0.3, record_every=7)
    monkeypatch.setattr(batch_engine, "BLOCK_ROWS", 2)
    blocked = simulate_many(PARAMS, ctrl, x0s, 0.3, record_every=7, workers=1)
    for f in ("x_final", "x", "u", "max_abs_torque"):
        np.testing.assert_array_equal(getattr(whole, f), getattr(blocked, f))
    tr = simulate(PARAMS, ctrl, x0s[3], 0.3)
    np.testing.assert_array_equal(whole.t, tr.t[::7])
    np.testing.assert_allclose(whole.x[3], tr.x[::7], rtol=0, atol=TOL)
    assert whole.info["steps"] == 5 * 300 and whole.steps_per_second > 0


def test_registry_is_wired():
    """Every registered kind dispatches through _control to its own function, and every kind
    the controllers know (KIND_NAMES) is registered under the same name."""
    rng = np.random.default_rng(7)
    datas = {
        0: np.zeros(1),
        1: ComSip(PARAMS, variant="consistent").kernel_spec().data,
        2: LQR(PARAMS).kernel_spec().data,
        3: SpongSwingUp(PARAMS).kernel_spec().data,
        4: NonCollocatedPFL(PARAMS).kernel_spec().data,
        5: ComSipThenLQR.from_params(PARAMS).kernel_spec().data,
        6: EnergyLQR(PARAMS).kernel_spec().data,
        7: kernels.controller_spec(Compiled(_user_lqr, LQR(PARAMS).K))[1],
    }
    assert set(CONTROL_KINDS) == set(datas)  # a new kind needs a case here too
    st = np.zeros(0)  # a stateless row's state
    for kind, (_, fn) in CONTROL_KINDS.items():
        for x in rng.uniform(-1, 1, (5, 4)):
            args = (datas[kind], st) if kind in kernels.STATEFUL_KINDS else (datas[kind],)
            assert kernels.control_torque(kind, datas[kind], st, 0.0, *x) == fn(*args, 0.0, *x)
    for kind, name in KIND_NAMES.items():
        assert CONTROL_KINDS[kind][0] == name
    assert math.isnan(kernels.control_torque(99, datas[1], st, 0.0, 0.1, 0.1, 0.0, 0.0))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"x0s": np.zeros(4)}, "shape"),
        ({"x0s": np.zeros((3, 5))}, "shape"),
        ({"x0s": np.zeros((0, 4))}, "shape"),
        ({"x0s": [[0.0, np.nan, 0.0, 0.0]]}, "finite"),
        ({"x0s": [[0.0, np.inf, 0.0, 0.0]]}, "finite"),
        ({"x0s": [["a", 0, 0, 0]]}, "numbers"),
        ({"dt": 0.0}, "dt"),
        ({"dt": -1e-3}, "dt"),
        ({"dt": math.nan}, "dt"),
        ({"t_final": 0.0}, "t_final"),
        ({"t_final": 1e-5}, "shorter"),
        ({"torque_limit": -1.0}, "torque limit"),
        ({"record_every": 0}, "record_every"),
        ({"record_every": 2.5}, "record_every"),
        ({"workers": 0}, "workers"),
        ({"workers": 10_000}, "workers"),
        ({"criterion": "tight"}, "criterion"),
        ({"controller": [None, None]}, "every row"),
        ({"push": [None] * 5}, "every row"),
        ({"params": "paper"}, "params"),
    ],
)
def test_bad_input_raises(kwargs, match):
    args = {"params": PARAMS, "controller": None, "x0s": np.zeros((3, 4)), "t_final": 0.1}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        simulate_many(**args)
