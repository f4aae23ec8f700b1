"""One small study through every public entry point (issue 22, "What it must show").

The same inputs, given once in SI (the plant, a controller, initial states on a grid whose
axes include both ends, a torque limit in N m, a duration and a step in s), go through
``simulate``, ``simulate_many``, ``basin_map``, ``compare_grid``, ``tune_design``,
``verify_design``, the Gym environment and RealAIGym's scorer; the grids, the units, the
torque limit that applies and the results must agree between them (bit for bit where the
same RK4 step runs, which is everywhere here).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams, simulate
from acrobot.analysis.almost_global import torus_states, verify_design
from acrobot.analysis.basin import basin_map
from acrobot.analysis.compare import compare_grid, grid_states
from acrobot.analysis.tune import design_set, evaluate, tune_design
from acrobot.batch import simulate_many
from acrobot.controllers import Saturated, make_controller
from acrobot.grids import torus

PAPER = AcrobotParams.paper()
#: The ``lqr`` family at its defaults: the controller every entry point runs.
CTRL = make_controller("lqr", PAPER)
#: The run's torque limit [N m]: low enough that the larger tilts of the grid reach it.
TORQUE_LIMIT = 40.0
T_FINAL, DT = 4.0, 1e-3  # [s]; the criterion holds over the last 2 s
#: One axis for both angles [deg], both ends included: -1.5°, 0°, 1.5°.
AXIS = (-1.5, 1.5, 3)


@pytest.fixture(scope="module")
def x0s():
    """The grid's states by hand (θp slowest, θa fastest) [rad]: the reference of every
    entry point's grid."""
    deg = np.array([-1.5, 0.0, 1.5])
    p, a = np.meshgrid(np.radians(deg), np.radians(deg), indexing="ij")
    return np.column_stack([p.ravel(), a.ravel(), np.zeros(9), np.zeros(9)])


@pytest.fixture(scope="module")
def batch(x0s):
    return simulate_many(PAPER, CTRL, x0s, T_FINAL, dt=DT, torque_limit=TORQUE_LIMIT)


def test_every_grid_is_the_same_states(x0s):
    states, grid = grid_states(AXIS, AXIS)
    np.testing.assert_array_equal(states, x0s)
    np.testing.assert_array_equal(grid["theta_p_deg"], [-1.5, 0.0, 1.5])  # both ends
    lo, hi, n = AXIS
    np.testing.assert_array_equal(design_set("grid", (lo, hi), (lo, hi), n=n), x0s)
    # the whole turn by name: the torus of verify_design, 180° not repeated. (At n = 4 the
    # two computations agree bit for bit; torus_states' -180 + 360 k / n and Torus's
    # linspace differ in the last bit for most n, 37 and 73 included: left as it is, both
    # feed committed reports.)
    ring = torus_states(4)
    by_name, _ = grid_states(torus(4), torus(4))
    np.testing.assert_array_equal(by_name, ring)
    assert np.degrees(ring[:, 0]).max() == 90.0


def test_the_torque_limit_applies_and_is_reached(batch):
    assert batch.max_abs_torque.max() == TORQUE_LIMIT  # reached by the larger tilts
    assert np.all(batch.max_abs_torque <= TORQUE_LIMIT)
    assert batch.converged.any()


def test_simulate_is_a_row_of_simulate_many(x0s, batch):
    i = 8  # (1.5°, 1.5°): a row that reaches the limit
    run = simulate(PAPER, CTRL, x0s[i], T_FINAL, DT, torque_limit=TORQUE_LIMIT)
    assert np.max(np.abs(run.u)) == batch.max_abs_torque[i] == TORQUE_LIMIT
    np.testing.assert_allclose(run.x[-1], batch.x_final[i], rtol=0, atol=1e-10)


def test_basin_map_agrees(batch):
    ds = basin_map(PAPER, Saturated(CTRL, TORQUE_LIMIT), thp_deg=AXIS, tha_deg=AXIS,
                   rates=[(0.0, 0.0)], t_final=T_FINAL, dt=DT, progress=False)  # fmt: skip
    np.testing.assert_array_equal(ds.theta_p.values, [-1.5, 0.0, 1.5])
    assert ds.theta_p.attrs["units"] == "deg" and ds.dthp.attrs["units"] == "rad/s"
    np.testing.assert_array_equal(ds.converged.values.ravel(), batch.converged)
    np.testing.assert_array_equal(ds.settle_time.values.ravel(), batch.settle_time)
    np.testing.assert_array_equal(ds.max_abs_torque.values.ravel(), batch.max_abs_torque)


def test_compare_grid_agrees(batch):
    res = compare_grid(PAPER, {"lqr": CTRL}, thp_deg=AXIS, tha_deg=AXIS, t_final=T_FINAL, dt=DT,
                       torque_limit=TORQUE_LIMIT)  # fmt: skip
    rows = res.rows["lqr"]
    np.testing.assert_array_equal(rows["converged"], batch.converged)
    np.testing.assert_array_equal(rows["settle_time"], batch.settle_time)
    np.testing.assert_array_equal(rows["max_abs_torque"], batch.max_abs_torque)


def test_tune_and_evaluate_agree(x0s, batch):
    pytest.importorskip("optuna")
    score = evaluate("lqr", PAPER, None, x0s, T_FINAL, DT, torque_limit=TORQUE_LIMIT)
    assert score.converged == int(batch.converged.sum()) and score.n == 9
    assert score.max_torque == TORQUE_LIMIT  # the peak used: the run's limit, reached
    # a search (one trial: the family's defaults) under the same limit, re-scored by
    # evaluate and re-run by simulate_many: the same count and peak torque
    fam = "comsip_then_lqr"
    res = tune_design(fam, PAPER, x0s, 1, torque_limit=TORQUE_LIMIT, t_final=T_FINAL, dt=DT)
    assert res.info["problem"]["torque_limit"] == TORQUE_LIMIT
    again = evaluate(fam, PAPER, res.values, x0s, T_FINAL, DT, torque_limit=TORQUE_LIMIT)
    rerun = simulate_many(PAPER, make_controller(fam, PAPER, values=res.values), x0s, T_FINAL,
                          dt=DT, torque_limit=TORQUE_LIMIT)  # fmt: skip
    assert res.converged == again.converged == int(rerun.converged.sum())
    assert res.max_torque == again.max_torque == rerun.max_abs_torque.max() <= TORQUE_LIMIT


def test_verify_design_agrees_with_basin_map_on_the_torus():
    ver = verify_design(PAPER, CTRL, torque_limit=TORQUE_LIMIT, n_torus=4, rates=[],
                        n_random=0, t_final=T_FINAL, dt=DT)  # fmt: skip
    (rest,) = ver.sets
    ds = basin_map(PAPER, Saturated(CTRL, TORQUE_LIMIT), thp_deg=torus(4), tha_deg=torus(4),
                   t_final=T_FINAL, dt=DT, progress=False)  # fmt: skip
    np.testing.assert_array_equal(ds.theta_p.values, [-180.0, -90.0, 0.0, 90.0])
    np.testing.assert_array_equal(rest.converged, ds.converged.values.ravel())
    np.testing.assert_array_equal(rest.max_abs_torque, ds.max_abs_torque.values.ravel())
    assert rest.max_abs_torque.max() <= TORQUE_LIMIT


def test_the_gym_env_runs_the_same_steps(x0s):
    gym = pytest.importorskip("acrobot.gym")
    # the elbow swings ~45 times the tilt: no termination at 60° for this comparison
    env = gym.BalanceEnv(PAPER, torque_limit=TORQUE_LIMIT, dt=DT, frame_skip=1, init_noise=0.0,
                         terminate_deg=180.0)  # fmt: skip
    i = 8
    run = simulate(PAPER, CTRL, x0s[i], 0.2, DT, torque_limit=TORQUE_LIMIT)
    _, info = env.reset(options={"state": x0s[i]})
    for _ in range(run.t.size - 1):
        tau = CTRL(info["t"], info["state"])
        _, _, term, _, info = env.step(np.array([tau], dtype=np.float32))
        assert not term
        assert abs(info["torque"]) <= TORQUE_LIMIT
    assert info["torque"] == pytest.approx(run.u[-2], abs=1e-4)  # float32 action
    np.testing.assert_allclose(info["state"], run.x[-1], atol=1e-5)
    # an action beyond the box is the limit
    env.reset(options={"state": np.zeros(4)})
    assert env.step(np.array([10 * TORQUE_LIMIT], dtype=np.float32))[4]["torque"] == TORQUE_LIMIT
    assert env.action_space.high[0] == TORQUE_LIMIT
    assert math.isclose(gym.BalanceEnv().init_noise, math.radians(1.0))  # radians


def test_realaigym_scores_the_run(x0s, batch):
    from acrobot.analysis import realaigym as rg

    i = 8
    run = simulate(PAPER, CTRL, x0s[i], T_FINAL, DT, torque_limit=TORQUE_LIMIT)
    c = rg.criteria(PAPER, run)  # a simulated run, converted implicitly
    assert c.max_tau == batch.max_abs_torque[i] == TORQUE_LIMIT
    # their integrated torque [N m s] of the elbow torque held over each step
    assert c.integ_tau == pytest.approx(np.sum(np.abs(run.u[:-1])) * DT, rel=1e-12)
