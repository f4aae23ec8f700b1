"""``simulate_many(..., precision="fast")`` (the SIMD kernel) against the exact kernel.

The fast kernel computes the same scheme with other roundings (fused multiply-adds, the
≤ 2 ulp polynomial trigonometry, ``sin(θp + θa)`` by addition), so its states are not
bit-identical. Tolerances:

- one step from the same state: ``REL_STEP = 1e-12`` of the state's size (each component
  against ``max(|x|, 1)`` in rad or rad/s; a relative error on a component passing through
  zero means nothing). Rounding differences of a few ulp in the stage accelerations give
  ~1e-14 (measured: 9e-15 for ComSip, 2e-15 for LQR), so 1e-12 leaves a factor 100 and
  still fails any difference in the scheme (a wrong stage is off by ~h² = 1e-6).
- along a trajectory the closed loop itself amplifies rounding (ComSip's gains are large):
  two *exact* runs from initial states one ulp apart differ by ~3e-11 after 1 s. The fast
  run may differ from the exact one by at most ``AMPLIFY = 10`` times that own sensitivity.
- outcomes (converged, helicopter, diverged): equal on every row of the small torus of the
  test (a chaotic row may flip; none does on these grids; the 73 x 73 torus is measured by
  ``bench/bench_simd.py --torus 73``).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from acrobot import LQR, AcrobotParams, ComSip, Push, Saturated
from acrobot.batch import simd, simulate_many
from acrobot.controllers import ComSipThenLQR, EnergyLQR, NonCollocatedPFL, SpongSwingUp

PARAMS = AcrobotParams.paper()
SPONG = AcrobotParams.spong()
REL_STEP = 1e-12  # see module docstring
AMPLIFY = 10.0  # see module docstring
DT = 1e-3  # [s]

CONTROLLERS = {
    "comsip": ComSip(PARAMS),
    "comsip-consistent": ComSip(PARAMS, gains=(300.0, 200.0, 100.0, 50.0), variant="consistent"),
    "lqr": LQR(PARAMS),
    "saturated-comsip": Saturated(ComSip(PARAMS), torque_limit=40.0),
    "comsip-then-lqr": ComSipThenLQR.from_params(PARAMS),
    "passive": None,
    "spong": SpongSwingUp(SPONG),
    # unlimited, its elbow runs away
    "ncpfl": Saturated(NonCollocatedPFL(PARAMS), torque_limit=30.0),
    "energy-lqr": EnergyLQR(PARAMS),
}
#: The plant each controller is tested on: its own model (Spong's gains are for his plant;
#: on the paper plant the loop is chaotic, see test_swing_ups_agree_on_a_torus).
PLANTS = {"spong": SPONG}


def _x0s(name: str, rows: int, seed: int = 0) -> np.ndarray:
    """Random states each controller survives for a second (LQR's basin is ~0.01 rad)."""
    rng = np.random.default_rng(seed)
    small = name == "lqr"
    scale = np.array([0.005, 0.005, 0.01, 0.01]) if small else np.array([0.3, 0.6, 1.0, 1.0])
    return rng.uniform(-1.0, 1.0, (rows, 4)) * scale


@pytest.mark.parametrize("name", ["comsip", "lqr", "spong", "ncpfl", "energy-lqr"])
def test_one_step_agrees_to_1e12_from_a_million_states(name):
    """From 1000 states, every state of 1 s of the exact run (10⁶ states), one fast step
    lands within REL_STEP of the exact kernel's next state."""
    ctrl = CONTROLLERS[name]
    plant = PLANTS.get(name, PARAMS)
    exact = simulate_many(plant, ctrl, _x0s(name, 1000), 1.0, DT, record_every=1)
    assert not exact.diverged.any()
    starts = exact.x[:, :-1].reshape(-1, 4)
    after = exact.x[:, 1:].reshape(-1, 4)
    fast = simulate_many(plant, ctrl, starts, DT, DT, record_every=1, precision="fast")
    assert fast.info["precision"] == "fast"
    err = np.abs(fast.x[:, 1] - after) / np.maximum(np.abs(after), 1.0)
    assert err.max() <= REL_STEP, f"{err.max():.3g} at state {starts[err.max(1).argmax()]}"
    assert err.max() > 0.0  # it is a different computation (else this test checks nothing)


@pytest.mark.parametrize("name", ["comsip", "lqr", "spong", "ncpfl", "energy-lqr"])
def test_trajectories_differ_by_no_more_than_the_loops_own_sensitivity(name):
    ctrl = CONTROLLERS[name]
    plant = PLANTS.get(name, PARAMS)
    x0 = _x0s(name, 200, seed=1)
    exact = simulate_many(plant, ctrl, x0, 1.0, DT, record_every=1)
    fast = simulate_many(plant, ctrl, x0, 1.0, DT, record_every=1, precision="fast")
    x1 = x0.copy()
    x1[:, 0] = np.nextafter(x1[:, 0], np.inf)  # one ulp of θp
    nudged = simulate_many(plant, ctrl, x1, 1.0, DT, record_every=1)
    scale = np.maximum(np.abs(exact.x), 1.0)
    own = np.max(np.abs(nudged.x - exact.x) / scale)
    diff = np.max(np.abs(fast.x - exact.x) / scale)
    assert 0.0 < own and diff <= AMPLIFY * own, (diff, own)


@pytest.mark.parametrize("name", list(CONTROLLERS))
@pytest.mark.parametrize("loaded", [False, True], ids=["free", "push+limit"])
def test_every_output_matches_the_exact_kernel(name, loaded):
    """Flags, settle times, peak torque, θa range and states; rows not a multiple of the
    block (padding) and two plants (one with friction) in one call. States and torques to
    1e-8 rad (1e-6 N m), or to AMPLIFY times the loop's own sensitivity to rounding where
    that is larger: the largest change of the exact run when θp(0) moves by one ulp or
    ``dt`` by one ulp (which perturbs every step by a rounding, as the fast kernel does; a
    single one-ulp nudge of x(0) can be absorbed by the first step's rounding). Spong's
    swing-up, saturated at ±20 N m, is that sensitive: ~2e-6 rad after 2.5 s with the push."""
    ctrl = CONTROLLERS[name]
    base = PLANTS.get(name, PARAMS)
    rows = 21
    x0s = _x0s(name, rows, seed=2)
    plants = [base if i % 3 else base.replace(damping_p=0.02, coulomb_a=0.05) for i in range(rows)]
    kw = {"push": Push(15.0, -5.0, 0.2, 0.35), "torque_limit": 25.0} if loaded else {}
    args = (plants, ctrl, x0s, 2.5, DT)
    exact = simulate_many(*args, record_every=50, **kw)
    fast = simulate_many(*args, record_every=50, precision="fast", **kw)
    x1 = x0s.copy()
    x1[:, 0] = np.nextafter(x1[:, 0], np.inf)  # one ulp of θp
    nudged = [
        simulate_many(plants, ctrl, x1, 2.5, DT, record_every=50, **kw),
        simulate_many(plants, ctrl, x0s, 2.5, np.nextafter(DT, 1.0), record_every=50, **kw),
    ]
    tol_x = max(1e-8, AMPLIFY * max(np.max(np.abs(r.x - exact.x)) for r in nudged))
    tol_u = max(1e-6, AMPLIFY * max(np.max(np.abs(r.u - exact.u)) for r in nudged))  # N m
    for f in ("converged", "diverged", "helicopter"):
        np.testing.assert_array_equal(getattr(fast, f), getattr(exact, f), err_msg=f)
    np.testing.assert_allclose(fast.settle_time, exact.settle_time, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.x_final, exact.x_final, rtol=0, atol=tol_x)
    np.testing.assert_allclose(fast.x, exact.x, rtol=0, atol=tol_x)
    np.testing.assert_allclose(fast.u, exact.u, rtol=0, atol=tol_u)
    np.testing.assert_allclose(fast.max_abs_torque, exact.max_abs_torque, rtol=1e-9)
    np.testing.assert_allclose(fast.theta_a_range, exact.theta_a_range, rtol=0, atol=tol_x)
    assert tol_x < 1e-4  # the loops here are not chaotic over 2.5 s (chaos: O(1))


def test_diverging_rows_stop_at_the_same_step_with_the_same_bad_state():
    """LQR without a limit from far away: its torque (K ~ 1e3) throws the rates past the
    runaway bound; the block's other lanes are unaffected."""
    x0s = np.array([[0.001, 0.0, 0.0, 0.0], [2.5, -2.0, 30.0, -40.0], [0.0, 0.002, 0.0, 0.0]])
    x0s = np.repeat(x0s, 3, axis=0)  # 9 rows: two blocks, padding in the second
    exact = simulate_many(PARAMS, LQR(PARAMS), x0s, 3.0, DT, record_every=10)
    fast = simulate_many(PARAMS, LQR(PARAMS), x0s, 3.0, DT, record_every=10, precision="fast")
    assert exact.diverged.any() and not exact.diverged.all()
    np.testing.assert_array_equal(fast.diverged, exact.diverged)
    np.testing.assert_array_equal(fast.t_diverged, exact.t_diverged)
    np.testing.assert_array_equal(np.isnan(fast.x), np.isnan(exact.x))
    bad = exact.diverged
    np.testing.assert_array_equal(np.isfinite(fast.x_final[bad]), np.isfinite(exact.x_final[bad]))
    np.testing.assert_allclose(fast.x_final[~bad], exact.x_final[~bad], rtol=0, atol=1e-10)
    np.testing.assert_allclose(fast.max_abs_torque, exact.max_abs_torque, rtol=1e-9)


def test_kinds_without_a_lane_form_run_on_the_exact_kernel(monkeypatch):
    """A kind added to the kernels without a lane form (here: Spong's and NCPFL's, their
    lane forms switched off) runs on the exact kernel, bit-identically, next to rows of
    kinds that run on lanes."""
    # lane_rows reads the tuple where it is defined (batch/simd/kinds.py): patching the
    # package's re-export, simd.SIMD_KINDS, switched nothing off once it moved there
    monkeypatch.setattr(simd.kinds, "SIMD_KINDS", (0, 1, 2, 5, 6))
    x0s = np.column_stack([np.linspace(2.5, 3.1, 6), np.zeros(6), np.zeros(6), np.zeros(6)])
    spong, ncpfl = SpongSwingUp(PARAMS), NonCollocatedPFL(PARAMS)
    mixed = [spong, ComSip(PARAMS), ncpfl, ComSip(PARAMS), spong, ncpfl]
    exact = simulate_many(PARAMS, mixed, x0s, 1.0, DT)
    fast = simulate_many(PARAMS, mixed, x0s, 1.0, DT, precision="fast")
    sw = [0, 2, 4, 5]
    np.testing.assert_array_equal(fast.x_final[sw], exact.x_final[sw])  # bit-identical
    assert not np.array_equal(fast.x_final[[1, 3]], exact.x_final[[1, 3]])  # ComSip: lanes
    np.testing.assert_allclose(fast.x_final, exact.x_final, rtol=0, atol=1e-8)


FLAGS = ("converged", "helicopter", "diverged")


def _outcomes(res) -> np.ndarray:
    return np.column_stack([getattr(res, f) for f in FLAGS])


def _torus(n: int) -> np.ndarray:
    ang = np.radians(np.linspace(-180.0, 180.0, n, endpoint=False))
    tp, ta = np.meshgrid(ang, ang, indexing="ij")
    return np.column_stack([tp.ravel(), ta.ravel(), np.zeros(tp.size), np.zeros(tp.size)])


@pytest.mark.parametrize(("name", "limit"), [("comsip", None), ("lqr", 30.0)])
def test_outcomes_and_basin_agree_on_a_torus(name, limit):
    """19 x 19 torus of initial angles at rest, 12 s: outcomes agree on ≥ 99.5 % of the rows,
    the basin fractions within 0.3 percentage points, settle times to rounding, and every
    row that differs is chaotic: its exact outcome itself changes when θp(0) or θa(0) moves
    by one ulp."""
    x0s = _torus(19)
    ctrl = CONTROLLERS[name]
    exact = simulate_many(PARAMS, ctrl, x0s, 12.0, DT, torque_limit=limit)
    fast = simulate_many(PARAMS, ctrl, x0s, 12.0, DT, torque_limit=limit, precision="fast")
    same = np.all(_outcomes(fast) == _outcomes(exact), axis=1)
    assert same.mean() >= 0.995
    assert abs(fast.converged.mean() - exact.converged.mean()) <= 0.003
    both = fast.converged & exact.converged
    np.testing.assert_allclose(fast.settle_time[both], exact.settle_time[both], rtol=0, atol=1e-12)
    for i in np.flatnonzero(~same):
        nudged = np.repeat(x0s[[i]], 4, axis=0)
        for j, (col, way) in enumerate([(0, 1), (0, -1), (1, 1), (1, -1)]):
            nudged[j, col] = np.nextafter(nudged[j, col], way * np.inf)
        alt = simulate_many(PARAMS, ctrl, nudged, 12.0, DT, torque_limit=limit)
        assert np.any(_outcomes(alt) != _outcomes(exact)[i]), f"row {i} differs, not chaotic"


def _nudged4(ctrl, plant, x0, t_final, limit):
    """The exact runs from ``x0`` (4,) with θp(0) or θa(0) moved by one ulp either way."""
    nudged = np.repeat(x0[None], 4, axis=0)
    for j, (col, way) in enumerate([(0, 1), (0, -1), (1, 1), (1, -1)]):
        nudged[j, col] = np.nextafter(nudged[j, col], way * np.inf)
    return simulate_many(plant, ctrl, nudged, t_final, DT, torque_limit=limit)


@pytest.mark.parametrize(
    ("name", "n", "limit"), [("spong", 19, None), ("energy-lqr", 13, 40.0), ("ncpfl", 13, None)]
)
def test_swing_ups_agree_on_a_torus(name, n, limit):
    """The swing-up kinds on an n x n torus of initial angles at rest plus 16 states near
    upright (inside the LQR region of those with one), 12 s: outcomes agree on ≥ 99.5 % of
    the rows and every row that differs is chaotic (its exact outcome changes under a
    one-ulp nudge of θp(0) or θa(0)); settle times agree to rounding, except on rows where
    the exact settle time itself moves under those nudges (a last exit from the box by a
    grazing sample). Spong's gains on the paper plant (not his) are such a chaotic loop:
    2 of 361 outcomes and 9 settle times (by 1-11 ms) differ, all of them chaotic rows."""
    ctrl = CONTROLLERS[name]
    plant = PLANTS.get(name, PARAMS)
    x0s = np.vstack([_torus(n), _x0s("lqr", 16, seed=3)])
    exact = simulate_many(plant, ctrl, x0s, 12.0, DT, torque_limit=limit)
    fast = simulate_many(plant, ctrl, x0s, 12.0, DT, torque_limit=limit, precision="fast")
    if name != "ncpfl":  # the others hand over to LQR there: that branch is exercised
        assert exact.converged[-16:].all()
    same = np.all(_outcomes(fast) == _outcomes(exact), axis=1)
    assert same.mean() >= 0.995
    both = fast.converged & exact.converged
    moved = both & (np.abs(fast.settle_time - exact.settle_time) > 1e-12)
    for i in np.flatnonzero(~same | moved):
        alt = _nudged4(ctrl, plant, x0s[i], 12.0, limit)
        if same[i]:
            assert np.any(alt.settle_time != exact.settle_time[i]), f"row {i}: settle time"
        else:
            assert np.any(_outcomes(alt) != _outcomes(exact)[i]), f"row {i} differs, not chaotic"
    assert moved.sum() <= 0.05 * both.sum() + 1


def test_unlimited_lqr_far_from_upright_is_decided_by_rounding_in_both_kernels():
    """Without a torque limit, LQR from most of the torus applies ~1e6 N m and spins at rates
    near the runaway bound; whether a row crosses the bound is decided by rounding: a one-ulp
    nudge of θp(0) flips ~2.5 % of the exact kernel's outcomes on this grid. The fast kernel
    may differ from the exact one on no more rows than twice that (plus one)."""
    x0s = _torus(19)
    ctrl = CONTROLLERS["lqr"]
    exact = simulate_many(PARAMS, ctrl, x0s, 12.0, DT)
    fast = simulate_many(PARAMS, ctrl, x0s, 12.0, DT, precision="fast")
    x1 = x0s.copy()
    x1[:, 0] = np.nextafter(x1[:, 0], np.inf)
    nudged = simulate_many(PARAMS, ctrl, x1, 12.0, DT)
    own = np.any(_outcomes(nudged) != _outcomes(exact), axis=1).sum()
    diff = np.any(_outcomes(fast) != _outcomes(exact), axis=1).sum()
    assert own > 0 and diff <= 2 * own + 1, (diff, own)


def test_unknown_precision_is_an_error():
    with pytest.raises(ValueError, match="precision"):
        simulate_many(PARAMS, None, np.zeros((1, 4)), 0.01, precision="quick")


def test_the_kernel_is_vectorised_in_the_assembly():
    """Packed FMAs on ymm/zmm registers, and more packed than scalar arithmetic."""
    asm = simd.block_asm()
    census = simd.asm_census(asm)
    packed = census["packed_ymm"] + census["packed_zmm"]
    assert census["fma_ymm"] + census["fma_zmm"] >= 200, census
    scalar_math = len(re.findall(r"^\s+v(?:add|sub|mul|div|fn?m(?:add|sub)\d+)sd\s", asm, re.M))
    assert packed > 5 * scalar_math, (packed, scalar_math)
