"""The committed design files (``designs/``): each loads, builds, and still achieves the
converged count it records on its own design set (the search is not redone: one batch run per
file, a few seconds on 2 cores)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from acrobot.analysis.almost_global import torus_states
from acrobot.batch import simulate_many
from acrobot.criteria import ConvergenceCriterion
from acrobot.design import load

ROOT = Path(__file__).resolve().parents[1] / "designs"
FILES = sorted(ROOT.rglob("*.json")) if ROOT.is_dir() else []


def test_there_are_committed_designs():
    assert FILES, f"no design files under {ROOT}"


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_design_reproduces_its_recorded_score(path):
    d = load(path)
    f = d.found_for
    if f.get("design_set", {}).get("kind") != "torus":
        pytest.skip(f"{path.name}: its design set is not a torus grid")
    n = int(f["design_set"]["n"])
    rates = f["design_set"].get("rates_rad_s", f["design_set"].get("rates", (0.0, 0.0)))
    c = f["criterion"]  # named (angle_tol_deg, rate_tol_rad_s, hold_s) or, older, a list
    crit = ConvergenceCriterion(*(c.values() if isinstance(c, dict) else c))

    def run(x0s):
        return simulate_many(d.params, d.controller, x0s, f["t_final"], dt=f["dt"],
                             criterion=crit, torque_limit=d.torque_limit)  # fmt: skip

    x0s = torus_states(n, rates)
    res = run(x0s)
    assert np.nanmax(res.max_abs_torque) <= (d.torque_limit or np.inf) + 1e-9
    # Rows on a basin's edge are chaotic: a last-bit difference of libm's sin/cos between
    # processor models (the exact kernel is bit-exact on one machine, not across CPUs) flips
    # some of them, so the recorded count is checked to 1 % of the set (at least 2 rows) ...
    now, recorded = int(res.converged.sum()), int(d.scores["converged"])
    tol = max(2, int(np.ceil(0.01 * len(res.converged))))
    if abs(now - recorded) <= tol:
        return
    # ... or, for a design with many such rows, to the noise of a last bit measured here: the
    # same set with every initial state one ulp away. With F rows whose outcome differs
    # between the two runs, F estimates the variance of the count between two last-bit
    # realisations (each row flips with probability 2q(1-q)), so the recorded count must lie
    # within 3 standard deviations, 3 sqrt(F). The spong designs at 100-300 N m are such
    # (on an AMD EPYC: 75-88 of their 256 rows flip; spong_100 converges 117, 129 and 125
    # from the set and its two one-ulp neighbours, and 129 is recorded); the code that wrote
    # them (7990d69) re-scores the same 117 here, so this is the plant's chaos, not a change.
    flipped = int((run(np.nextafter(x0s, np.inf)).converged != res.converged).sum())
    noise = int(np.ceil(3.0 * np.sqrt(flipped)))
    assert abs(now - recorded) <= max(tol, noise), (
        f"{path.name}: {now} converged, recorded {recorded}; {flipped} rows flip under a "
        f"last-bit change of the initial states (noise bound {noise})"
    )


def test_a_planning_designs_committed_sweep_is_spot_checked_on_the_current_engine():
    """The upright section's spot check of a planning design (``planning_rows``): rows drawn
    from its committed sweeps rerun now on the exact kernel, each with the committed outcome
    (here, after the mpc designs above compiled the kernel; a doctored set is caught by
    spot_check in tests/test_upright_section.py)."""
    import dataclasses

    from acrobot.paper.config import ReproConfig
    from acrobot.paper.upright_planning import planning_rows

    path = ROOT / "paper" / "mpc_150.json"
    d = load(path)
    cfg = dataclasses.replace(ReproConfig.quick_run(), planning_spot=2)
    (row,) = planning_rows(cfg, d.params, [(path, d)])
    assert row["sets"] and row["spot"] == (2, 2)
    assert row["engines"] and all(len(e) == 16 for e in row["engines"])
