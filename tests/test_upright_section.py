"""The upright section's economies change no result: designs whose runs are identical are run
once, and the best design's sets on the SIMD kernel are spot-checked on the exact one."""

from __future__ import annotations

import numpy as np

from acrobot.analysis.almost_global import evaluate_set, spot_check, torus_states, verify_design
from acrobot.paper.upright import DESIGNS_DIR, _effective_limit, _run_key, keeps_state, load_designs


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
