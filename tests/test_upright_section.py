"""The upright section's economies change no result: designs whose runs are identical are run
once, and the best design's sets on the SIMD kernel are spot-checked on the exact one."""

from __future__ import annotations

import numpy as np
import pytest

from acrobot.analysis.almost_global import (
    SetResult,
    evaluate_set,
    random_states,
    spot_check,
    torus_states,
    verify_design,
)
from acrobot.design import load
from acrobot.paper.upright import DESIGNS_DIR, _effective_limit, _run_key, keeps_state, load_designs
from acrobot.paper.upright_planning import _set_states, planning_cells, planning_sets


def _by_name():
    return {f"{d.family}_{d.torque_limit:g}": d for d in load_designs(DESIGNS_DIR)}


def test_designs_under_the_same_binding_limit_share_a_key_and_their_runs():
    d = _by_name()
    hi, lo = d["spong_1000"], d["spong_500"]  # same values, own clip 500 N m binds in both
    assert hi.values == lo.values and _effective_limit(hi) == _effective_limit(lo) == 500.0
    assert _run_key(hi) == _run_key(lo)
    assert _run_key(d["spong_300"]) != _run_key(lo)  # the same values under a tighter clip
    assert _run_key(d["energy_lqr_300"]) != _run_key(d["energy_lqr_1000"])  # no own clip
    x0 = torus_states(6)
    a = evaluate_set("a", hi.params, hi.controller, x0, 25.0, torque_limit=hi.torque_limit,
                     precision="fast")  # fmt: skip
    b = evaluate_set("b", lo.params, lo.controller, x0, 25.0, torque_limit=lo.torque_limit,
                     precision="fast")  # fmt: skip
    assert np.array_equal(a.converged, b.converged) and a.converged.any()
    assert np.array_equal(a.settle_time, b.settle_time, equal_nan=True)
    assert np.array_equal(a.max_abs_torque, b.max_abs_torque)


def test_the_planning_designs_are_told_apart_without_compiling_them():
    designs = load_designs(DESIGNS_DIR)
    assert {d.family for d in designs if keeps_state(d)} == {"mpc"}


def test_torus_on_the_exact_kernel_and_a_spot_check_of_the_other_sets():
    d = _by_name()["comsip_then_lqr_500"]
    kw = dict(torque_limit=500.0, n_torus=3, n_slice=3, rates=((1.0, 0.0),), n_random=6,
              t_final=6.0)  # fmt: skip
    ver = verify_design(d.params, d.controller, precision="fast", torus_precision="exact", **kw)
    exact = verify_design(d.params, d.controller, **kw)
    assert ver.info["torus_precision"] == "exact" and ver.info["precision"] == "fast"
    assert np.array_equal(ver.sets[0].settle_time, exact.sets[0].settle_time, equal_nan=True)
    same, n = spot_check(d.params, d.controller, ver.sets[1:], 5, t_final=6.0,
                         torque_limit=500.0)  # fmt: skip
    assert n == 5 and same == 5
    # a doctored outcome is caught: every row flipped
    flipped = [type(s)(s.name, s.x0s, ~s.converged, s.settle_time, s.max_abs_torque, s.kind)
               for s in ver.sets[1:]]  # fmt: skip
    assert spot_check(d.params, d.controller, flipped, 5, t_final=6.0, torque_limit=500.0)[0] == 0


def test_a_sets_outcomes_round_trip_through_its_arrays_and_name_their_states():
    """A planning design's committed sweep is read back as the set it was run on: the per-row
    arrays round-trip (:meth:`SetResult.arrays` / :meth:`SetResult.from_arrays`), the states
    are rebuilt from the set's label, and the elbow's travel is read from the arrays."""
    d = _by_name()["comsip_then_lqr_500"]
    x0 = torus_states(3, (1.0, 0.0))
    res = evaluate_set("slice 3², (θ̇p, θ̇a) = (1, 0) rad/s", d.params, d.controller, x0, 25.0,
                       torque_limit=500.0)  # fmt: skip
    assert res.converged.any() and res.helicopter is not None
    back = SetResult.from_arrays(res.name, _set_states(res.name), res.arrays())
    assert np.array_equal(back.x0s, x0)
    for k in ("converged", "helicopter", "theta_a_range", "settle_time", "max_abs_torque", "kind"):
        np.testing.assert_array_equal(getattr(back, k), getattr(res, k), err_msg=k)
    tr = back.travel()
    c = res.converged
    assert tr["no_helicopter"] == np.mean(c & ~res.helicopter)
    assert tr["range_median"] == np.median(res.theta_a_range[c])
    assert planning_cells(back) == planning_cells(res)
    # the other labels the sweeps use name their states too
    assert np.array_equal(_set_states("torus 4² at rest"), torus_states(4))
    assert np.array_equal(_set_states("20 random 4-D states, |θ̇| ≤ 3 rad/s (seed 0)"),
                          random_states(20, 3.0, 0))  # fmt: skip
    with pytest.raises(ValueError, match="outcomes for states"):
        SetResult.from_arrays(res.name, x0[:-1], res.arrays())


def test_every_planning_design_with_a_committed_sweep_reads_it():
    """The committed sweeps (``docs/reproduction/planning/data``) are found by design file,
    the torus at rest first, each with its limit and the engine it was computed at."""
    for f in sorted(DESIGNS_DIR.glob("mpc_*.json")):
        sets = planning_sets(f)
        if not sets:
            continue
        assert all(m["limit"] == load(f).torque_limit for _, m in sets)
        assert sets[0][0].name.startswith("torus ")
        assert all(len(m["engine"]) == 16 for _, m in sets)
