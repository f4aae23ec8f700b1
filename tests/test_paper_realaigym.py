"""The report's RealAIGym section and the committed RealAIGym designs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from acrobot.analysis import realaigym as rg
from acrobot.design import Design
from acrobot.paper import ORDER, ReproConfig
from acrobot.paper.realaigym import DESIGN_DIR, committed_designs, section_realaigym
from tests.test_realaigym_cli import _FAMILY


def test_committed_designs_reproduce_their_scores(realaigym_v2):
    """Every design file of ``designs/realaigym`` is on their v2 plant and its committed
    global-policy score is what the protocol gives on the same episodes."""
    designs = committed_designs()
    assert designs, f"no design files in {DESIGN_DIR}"
    for name, d in designs.items():
        assert d.params == realaigym_v2, name
        sc = d.scores["global_policy"]
        first = sc.get("first_scores")
        if first is not None:  # a slow planner: its first episodes, recorded one by one
            res = rg.global_policy(realaigym_v2, d.controller, len(first), sc["seed"])
            same = np.isclose(res.score, first, rtol=0, atol=1e-6)
            assert same.sum() >= len(first) - 1, (name, res.score, first)  # one may flip
            continue
        res = rg.global_policy(realaigym_v2, d.controller, sc["episodes"], sc["seed"])
        # The episodes are chaotic: a last-bit difference of libm's sin/cos between CPUs
        # (the exact kernel is bit-exact on one machine, not across processor models) can
        # flip an episode, so the committed score is checked to its standard error.
        se = sc["std"] / np.sqrt(sc["episodes"])
        assert res.mean == pytest.approx(sc["mean"], abs=2.0 * se + 1e-12), name
        assert res.std == pytest.approx(sc["std"], rel=0.25), name
    # the committed spong design is the v3 entry of the CLI: the two cannot drift apart
    v3 = {_FAMILY.get(k, k): v for k, v in rg.TUNED_SPONG["v3"].items()}
    assert {k: designs["global_spong"].values[k] for k in v3} == v3


def test_section_tables_put_ours_beside_theirs(realaigym_v2):
    cfg = replace(ReproConfig.quick_run(), realaigym_episodes=2, realaigym_seed=3)
    spong = rg.make_entry("spong", realaigym_v2, "v3")
    res = rg.global_policy(realaigym_v2, spong, 2, 3)
    values = {_FAMILY.get(k, k): v for k, v in rg.TUNED_SPONG["v3"].items()}
    d = Design("spong", values, realaigym_v2, 6.0,
               scores={"global_policy": {"seed": 3, "episodes": 2, "mean": res.mean,
                                         "std": res.std}})  # fmt: skip
    sec = section_realaigym(cfg, {"mine": d})
    assert sec.key == "realaigym" and "realaigym_global.png" in sec.figures
    for v in ("v1", "v2", "v3"):
        for name, *_ in rg.PUBLISHED[v][1]:
            assert f"| {name} | published |" in sec.markdown
    assert "ilqr" not in sec.data["leaderboard"]["v1"]  # quick: no iLQR plan
    assert sec.data["leaderboard"]["v1"]["spong"] > 0.869  # above their best (mcpilco)
    assert sec.data["global"]["spong"]["mean"] == res.mean
    assert sec.data["global"]["design mine"]["mean"] == res.mean  # the same controller
    row = next(line for line in sec.markdown.splitlines() if "mine.json" in line)
    assert row.endswith("| yes |")
    # the design also runs the leaderboard of its own plant's version (v2), from hanging
    assert "design mine" not in sec.data["leaderboard"]["v1"]
    lb = rg.leaderboard_run(realaigym_v2, d.controller, "v2")
    assert sec.data["leaderboard"]["v2"]["design mine"] == lb.score
    assert "| design mine | this package |" in sec.markdown
    assert any(s.key == "realaigym" for s in ORDER)


def test_quick_run_keeps_the_section_small():
    full, quick = ReproConfig.full(), ReproConfig.quick_run()
    assert quick.realaigym_episodes < full.realaigym_episodes == 100
    assert full.realaigym_ilqr and not quick.realaigym_ilqr
