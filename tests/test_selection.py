"""Choosing a search's design on held-out states (:mod:`acrobot.analysis.selection`) and
the warm start of ``acrobot tune``: short runs on a handful of states, checking the
machinery (the committed designs are re-scored in ``test_designs_committed.py``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot.analysis.selection import SLICE_RATES, combine, select_design, validation_states
from acrobot.analysis.tune import Score, design_set, evaluate, tune_design
from acrobot.design import load

PAPER = AcrobotParams.paper()
KW = dict(sampler="cmaes", torque_limit=300.0, t_final=3.0, search=("Kpt", "threshold"))


@pytest.fixture(scope="module")
def search():
    x0s = design_set("torus", n=2)
    return x0s, tune_design("comsip_then_lqr", PAPER, x0s, 4, seed=1, **KW)


def test_validation_states_are_the_slices_and_a_seeded_sample():
    v = validation_states(("slices", "random"), 3)
    assert len(v) == len(SLICE_RATES) + 1 and all(x.shape[1] == 4 for x in v.values())
    slices = list(v.values())[: len(SLICE_RATES)]
    for x, (rp, ra) in zip(slices, SLICE_RATES, strict=True):
        assert x.shape == (9, 4) and np.all(x[:, 2] == rp) and np.all(x[:, 3] == ra)
    rand = list(v.values())[-1]
    assert rand.shape == (9, 4) and np.abs(rand[:, 2:]).max() <= 3.0
    np.testing.assert_array_equal(rand, list(validation_states(("random",), 3).values())[0])
    with pytest.raises(ValueError, match="unknown validation set"):
        validation_states(("velocity",), 3)
    with pytest.raises(ValueError, match="n >= 1"):
        validation_states(("slices",), 0)


def test_combine_sums_counts_and_takes_the_peak_torque():
    a = Score(n=4, converged=2, settle_steps=300, steps=1000, mean_settle=0.15, max_torque=5.0,
              diverged=1)  # fmt: skip
    b = Score(n=6, converged=1, settle_steps=600, steps=1000, mean_settle=0.6, max_torque=9.0)
    c = combine([a, b], 1e-3)
    assert (c.n, c.converged, c.settle_steps, c.max_torque, c.diverged) == (10, 3, 900, 9.0, 1)
    assert c.mean_settle == pytest.approx(0.3)
    assert math.isnan(combine([Score(2, 0, 0, 1000, math.nan, 1.0)], 1e-3).mean_settle)
    with pytest.raises(ValueError, match="different lengths"):
        combine([a, Score(1, 0, 0, 10, math.nan, 1.0)], 1e-3)


def test_selection_chooses_the_best_candidate_on_the_union(search):
    x0s, res = search
    val = validation_states(("slices",), 2)
    out = select_design(res, PAPER, x0s, val, top=3)
    sel = out.info["selection"]
    assert len(sel["candidates"]) == 3 and sum(c["chosen"] for c in sel["candidates"]) == 1
    assert sel["search_best_trial"] == res.trial and sel["sets"]["design set"] == len(x0s)
    # each candidate's union count is its exact scores on every set, recomputed here
    p = res.info["problem"]
    keys = []
    for c in sel["candidates"]:
        row = next(r for r in res.top if r["trial"] == c["trial"])
        parts = [evaluate("comsip_then_lqr", PAPER, row["values"], x, p["t_final"],
                          torque_limit=300.0, graded=False)
                 for x in [x0s, *val.values()]]  # fmt: skip
        assert c["converged"] == sum(s.converged for s in parts)
        keys.append((*combine(parts, p["dt"]).key, c["trial"]))
    chosen = next(c for c in sel["candidates"] if c["chosen"])
    assert (*keys[sel["candidates"].index(chosen)][:3], chosen["trial"]) == min(keys)
    assert out.trial == chosen["trial"] and out.top[0]["trial"] == chosen["trial"]
    assert out.values == next(r for r in res.top if r["trial"] == out.trial)["values"]
    assert len(out.top) == len(res.top)


def test_without_validation_sets_the_search_best_stays_unless_exact_scores_differ(search):
    x0s, res = search
    out = select_design(res, PAPER, x0s, {}, top=1)
    assert out.trial == res.trial and out.converged == res.converged


def test_cli_validate_and_warm_start_write_a_chosen_design(tmp_path, capsys):
    from acrobot.cli import main

    first = tmp_path / "a.json"
    base = ["tune", "--controller", "comsip_then_lqr", "--sampler", "cmaes", "--set",
            "torus", "--n", "2", "--t-final", "2.5", "--budget", "2", "--search",
            "Kpt,threshold"]  # fmt: skip
    assert main([*base, "--torque-limit", "400", "--write-design", str(first)]) == 0
    capsys.readouterr()
    second = tmp_path / "b.json"
    code = main([*base, "--torque-limit", "300", "--warm-start", str(first), "--validate",
                 "slices", "--validate-n", "2", "--write-design", str(second)])  # fmt: skip
    text = capsys.readouterr().out
    assert code == 0 and "chosen:" in text and "validation:" in text
    a, b = load(first), load(second)
    assert b.torque_limit == 300.0 and "selection" in b.found_for
    assert "chosen on validation sets" in b.found_for["search"]
    # trial 0 of the warm search is the first design, every value of it
    import optuna

    db = tmp_path / "w.db"
    assert main([*base, "--torque-limit", "300", "--warm-start", str(first), "--study",
                 str(db)]) == 0  # fmt: skip
    study = optuna.load_study(study_name="acrobot-tune", storage=f"sqlite:///{db}")
    t0 = min(study.trials, key=lambda t: t.number)
    assert t0.user_attrs["reference"] and t0.user_attrs["values"] == a.values


def test_cli_refuses_bad_validation_and_warm_start_in_one_line(tmp_path, capsys):
    from acrobot.cli import main

    base = ["tune", "--controller", "comsip_then_lqr", "--set", "torus", "--n", "2",
            "--t-final", "2.5", "--budget", "1"]  # fmt: skip
    assert main([*base, "--validate", "velocity"]) == 2
    assert "expected some of slices,random" in capsys.readouterr().err
    spong = tmp_path / "s.json"
    assert (
        main(
            [
                "tune",
                "--controller",
                "spong",
                "--set",
                "torus",
                "--n",
                "2",
                "--t-final",
                "2.5",
                "--budget",
                "1",
                "--search",
                "k_e",
                "--write-design",
                str(spong),
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert main([*base, "--warm-start", str(spong)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is a spong design" in err[0]
    assert main([*base, "--warm-start", str(tmp_path / "missing.json")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_sigma0_is_a_cmaes_setting_that_changes_the_search():
    x0s = design_set("torus", n=2)
    a = tune_design("comsip_then_lqr", PAPER, x0s, 3, seed=1, **KW)
    b = tune_design("comsip_then_lqr", PAPER, x0s, 3, seed=1, sigma0=0.05, **KW)
    step = np.abs(b.history["vectors"][1:] - b.history["vectors"][0]).max()
    assert step < np.abs(a.history["vectors"][1:] - a.history["vectors"][0]).max()
    with pytest.raises(ValueError, match="needs sampler='cmaes'"):
        tune_design("comsip_then_lqr", PAPER, x0s, 1, sigma0=0.1, t_final=3.0)
    with pytest.raises(ValueError, match="sigma0 must be positive"):
        tune_design("comsip_then_lqr", PAPER, x0s, 1, sigma0=-1.0, **KW)


def test_early_stopped_trials_score_as_the_full_runs():
    """``stop=True``: the same converged count, settle steps and closeness as the full fast
    runs (a stopped row has converged), and refused on the exact kernel."""
    x0s = design_set("torus", n=4)
    d = load("designs/paper/comsip_then_lqr_500.json")
    kw = dict(torque_limit=500.0, options=d.options, precision="fast")
    full = evaluate("comsip_then_lqr", PAPER, d.values, x0s, 20.0, **kw)
    cut = evaluate("comsip_then_lqr", PAPER, d.values, x0s, 20.0, stop=True, **kw)
    assert full.converged >= 8
    assert (cut.converged, cut.settle_steps, cut.closeness) == (
        full.converged, full.settle_steps, full.closeness)  # fmt: skip
    with pytest.raises(ValueError, match="needs precision='fast'"):
        evaluate("comsip_then_lqr", PAPER, d.values, x0s, 3.0, stop=True)
    with pytest.raises(ValueError, match="needs precision='fast'"):
        tune_design("comsip_then_lqr", PAPER, x0s, 1, stop=True, **KW)


def test_cli_stop_needs_fast(capsys):
    from acrobot.cli import main

    assert main(["tune", "--controller", "comsip_then_lqr", "--set", "torus", "--n", "2",
                 "--t-final", "2.5", "--budget", "1", "--stop"]) == 2  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs --fast" in err[0]
