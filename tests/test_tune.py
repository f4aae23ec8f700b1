"""Gain design: the design set, the lexicographic objective, the resumable TPE search, the CLI.

Searches here are tiny (9 initial states, 3 s runs, 3-6 trials, 2 startup trials so that
TPE itself proposes from trial 2 on): they test the machinery, not the gains found. Most
CLI runs call :func:`acrobot.cli.main` in-process (it returns the exit code; an uncaught
exception fails the test where a subprocess would print a traceback); one runs the real
console script.
"""

from __future__ import annotations

import math
import re
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from acrobot.analysis.tune import (
    PAPER_GAINS,
    Score,
    design_set,
    evaluate_gains,
    from_search,
    score,
    to_search,
    tune_gains,
)
from acrobot.cli import main
from acrobot.params import AcrobotParams

optuna = pytest.importorskip("optuna")

#: The tiny search of these tests: 3 x 3 grid of (θp, θa) in [-30, 30]° at rest, 3 s runs.
TINY = ["--n", "3", "--t-final", "3", "--seed", "7", "--startup", "2"]
T_FINAL = 3.0
DT = 1e-3


def cli(capsys, *args: str) -> tuple[int, str, str]:
    """Run ``acrobot <args>`` in-process; (exit code, stdout, stderr)."""
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def tiny_search(storage: str | None, budget: int, **kw):
    x0s = design_set(n=3)
    kw = {"seed": 7, "t_final": T_FINAL, "dt": DT, "n_startup": 2} | kw
    return tune_gains(AcrobotParams.paper(), x0s, budget, storage=storage, **kw)


def sqlite_url(path: Path) -> str:
    return f"sqlite:///{path}"


def trials_of(result) -> list[tuple]:
    """(trial, gains, value) of every complete trial, in trial order."""
    h = result.history
    return [
        (int(t), tuple(g), float(v))
        for t, g, v in zip(h["trial"], h["gains"], h["value"], strict=True)
    ]


@pytest.fixture(scope="module")
def straight5(tmp_path_factory):
    """A straight 5-trial search in its own SQLite file (shared by several tests)."""
    path = tmp_path_factory.mktemp("straight") / "s5.db"
    return tiny_search(sqlite_url(path), 5)


# ------------------------------------------------------------------------- design set
def test_grid_is_n_by_n_at_rest_in_radians():
    x = design_set("grid", thp_deg=(-30, 30), tha_deg=(-10, 20), n=4)
    assert x.shape == (16, 4)
    assert np.all(x[:, 2:] == 0.0)
    # θp varies slowest; both axes include their ends (linspace). Tolerances: one degree-to-
    # radian-and-back rounding, a few ulps.
    np.testing.assert_allclose(np.degrees(np.unique(x[:, 0])), [-30, -10, 10, 30], rtol=1e-12)
    np.testing.assert_allclose(np.degrees(x[:4, 1]), [-10, 0, 10, 20], rtol=0, atol=1e-12)
    assert np.all(x[:4, 0] == x[0, 0])


def test_grid_spans_every_axis_with_a_range():
    x = design_set("grid", thp_deg=(0, 10), tha_deg=(5, 5), dthp_deg=(-20, 20), n=3)
    assert x.shape == (9, 4)  # θp x θ̇p, θa fixed, θ̇a fixed at 0
    assert np.all(x[:, 1] == math.radians(5))
    assert set(np.round(np.degrees(x[:, 2]), 9)) == {-20.0, 0.0, 20.0}


def test_random_set_is_seeded_and_inside_the_box():
    a = design_set("random", thp_deg=(-30, 30), tha_deg=(0, 45), dtha_deg=(-10, 10), n=50, seed=3)
    b = design_set("random", thp_deg=(-30, 30), tha_deg=(0, 45), dtha_deg=(-10, 10), n=50, seed=3)
    c = design_set("random", thp_deg=(-30, 30), tha_deg=(0, 45), dtha_deg=(-10, 10), n=50, seed=4)
    assert a.shape == (50, 4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    d = np.degrees(a)
    assert d[:, 0].min() >= -30 and d[:, 0].max() <= 30
    assert d[:, 1].min() >= 0 and d[:, 1].max() <= 45
    assert np.all(d[:, 2] == 0) and np.abs(d[:, 3]).max() <= 10


@pytest.mark.parametrize(
    "kw",
    [
        {"kind": "sobol"},
        {"thp_deg": (10, -10)},
        {"dtha_deg": (1, float("nan"))},
        {"n": 1},
        {"kind": "random", "n": 0},
    ],
)
def test_design_set_rejects_bad_input(kw):
    with pytest.raises(ValueError):
        design_set(**kw)


# -------------------------------------------------------------------------- objective
def test_symlog_coordinate_round_trips_four_digit_gains():
    for k in [*PAPER_GAINS, 0.0, 1.234, -0.5, 1999.0, -1234.0]:
        assert from_search(to_search(k)) == k  # rounding to 4 digits makes it exact
    assert to_search(-2000.0) == -to_search(2000.0)
    assert to_search(0.0) == 0.0


def _score(k: int, settle_steps: int, tau: float, n: int = 49, steps: int = 20000) -> Score:
    return Score(
        n=n,
        converged=k,
        settle_steps=settle_steps,
        steps=steps,
        mean_settle=math.nan,
        max_torque=tau,
    )


def test_objective_is_lexicographic_fraction_then_settle_then_torque():
    # hand-built cases, best first, including the edge cases of the proof in the module
    # docstring: one more converged state against the worst possible penalties; one step
    # less settle time (summed over the converged) against the worst torque; equal settle
    # times ordered by torque alone; k = 0 ordered by torque.
    n, steps = 49, 20000
    worst_settle = 11 * (steps - 2000)  # 11 states settled at the last possible sample
    cases = [
        _score(11, worst_settle, 1e12),  # one more converged beats everything below
        _score(10, 0, 0.0),  # settled immediately, no torque
        _score(10, 100, 1e12),  # 100 steps of total settle time, huge torque
        _score(10, 101, 0.0),  # one step more settle time: worse, whatever the torque
        _score(10, 101, 10.0),  # same settle time, more torque
        _score(10, 101, 11.0),
        _score(0, 0, 5.0),  # nothing converged: by torque only
        _score(0, 0, math.inf),  # torque unknown counts as the worst
    ]
    values = [c.value for c in cases]
    assert values == sorted(values, reverse=True)
    assert len(set(values)) == len(values)  # strict: no tie is lost in floating point
    keys = [c.key for c in cases]
    assert keys == sorted(keys)
    # the value of a gain set stays within (fraction - 1/N, fraction]
    for c in cases:
        assert c.fraction - 1.0 / n < c.value <= c.fraction


def test_score_counts_settle_times_in_whole_steps():
    conv = np.array([True, False, True, True])
    settle = np.array([0.5, np.nan, 1.25, 0.0])
    tau = np.array([10.0, np.nan, 30.0, 20.0])  # NaN (unknown) entries are ignored
    s = score(conv, settle, tau, t_final=4.0, dt=1e-3, diverged=np.array([0, 1, 0, 0], bool))
    assert (s.n, s.converged, s.settle_steps, s.steps) == (4, 3, 1750, 4000)
    assert s.mean_settle == pytest.approx(1.75 / 3, rel=1e-15)  # rounding only
    assert s.max_torque == 30.0 and s.diverged == 1 and s.fraction == 0.75


def test_evaluate_gains_matches_a_direct_batch_run(paper):
    from acrobot.batch import simulate_many
    from acrobot.controllers import ComSip

    x0s = design_set(n=3)
    s = evaluate_gains(paper, PAPER_GAINS, x0s, T_FINAL, DT, variant="consistent")
    r = simulate_many(paper, ComSip(paper, PAPER_GAINS, "consistent"), x0s, T_FINAL, DT)
    assert s.converged == int(r.converged.sum()) and s.n == 9
    assert s.max_torque == float(np.max(r.max_abs_torque))


# ------------------------------------------------------------------------------ search
def test_the_paper_gains_are_trial_0(straight5):
    r = straight5
    assert r.n_trials == 5 and r.resumed_from == 0
    assert r.history["trial"].tolist() == [0, 1, 2, 3, 4]
    assert r.history["reference"].tolist() == [True, False, False, False, False]
    assert r.reference is not None and r.reference["trial"] == 0
    assert r.reference["gains"] == PAPER_GAINS  # exactly, not through the rounding
    direct = evaluate_gains(AcrobotParams.paper(), PAPER_GAINS, design_set(n=3), T_FINAL, DT)
    assert r.reference["converged"] == direct.converged
    assert r.reference["value"] == direct.value


def test_result_tables_are_consistent(straight5):
    r = straight5
    top = r.top
    assert [row["rank"] for row in top] == list(range(1, len(top) + 1))
    assert len(top) == min(10, r.n_trials)
    keys = [(-row["converged"], row["mean_settle"], row["max_torque"]) for row in top]
    assert keys == sorted(keys, key=lambda k: (k[0], math.inf if math.isnan(k[1]) else k[1], k[2]))
    best = top[0]
    assert (r.gains, r.trial, r.fraction, r.value) == (
        best["gains"],
        best["trial"],
        best["fraction"],
        best["value"],
    )
    # best so far: non-decreasing value, ending at the best trial's
    assert np.all(np.diff(r.history["best_value"]) >= 0)
    assert r.history["best_value"][-1] == r.value
    assert r.history["best_fraction"][-1] == r.fraction


def test_fresh_runs_with_one_seed_are_identical(tmp_path, straight5):
    again = tiny_search(sqlite_url(tmp_path / "again.db"), 5)
    assert trials_of(again) == trials_of(straight5)
    assert again.gains == straight5.gains
    other = tiny_search(None, 5, seed=8)  # another seed: other trials (the reference aside)
    assert trials_of(other)[1:] != trials_of(straight5)[1:]


def test_a_resumed_study_equals_a_straight_run(tmp_path, straight5):
    # TPE is re-seeded from (seed, number of complete trials) before every trial, so the
    # resumed study proposes exactly what the straight run proposed: bit for bit, TPE
    # phase included (trials 2-4 here, after 2 startup trials).
    url = sqlite_url(tmp_path / "resumed.db")
    first = tiny_search(url, 3)
    assert first.n_trials == 3
    resumed = tiny_search(url, 5)
    assert resumed.resumed_from == 3 and resumed.n_trials == 5
    assert trials_of(resumed) == trials_of(straight5)
    assert resumed.gains == straight5.gains
    again = tiny_search(url, 4)  # budget already met: nothing runs, nothing is removed
    assert again.n_trials == 5 and trials_of(again) == trials_of(straight5)


def test_trials_are_the_calls_own_and_resume_the_same(tmp_path, straight5):
    # trials=k: k more complete trials, whatever the study held; the same trials as a
    # straight run, since a trial's seed is its place in the study
    url = sqlite_url(tmp_path / "own.db")
    first = tiny_search(url, None, trials=3)
    assert first.n_trials == 3 and first.info["ran"] == [0, 1, 2] and first.budget is None
    more = tiny_search(url, None, trials=2)
    assert more.resumed_from == 3 and more.n_trials == 5 and more.info["ran"] == [3, 4]
    assert trials_of(more) == trials_of(straight5)
    # with the study's budget too: whichever comes first
    assert tiny_search(url, 6, trials=4).n_trials == 6
    assert tiny_search(url, 9, trials=1).n_trials == 7


@pytest.mark.parametrize(
    ("budget", "trials", "match"),
    [(None, None, "give a budget"), (0, None, "budget must be a positive"),
     (None, 0, "trials must be a positive"), (3, 1.5, "trials must be a positive"),
     (True, None, "budget must be a positive")],
)  # fmt: skip
def test_budgets_are_positive_integers_and_one_is_given(budget, trials, match):
    with pytest.raises(ValueError, match=match):
        tiny_search(None, budget, trials=trials)


def test_a_study_made_for_another_problem_is_refused(tmp_path):
    url = sqlite_url(tmp_path / "s.db")
    tiny_search(url, 1)
    with pytest.raises(ValueError, match="another problem .*variant"):
        tiny_search(url, 2, variant="consistent")
    with pytest.raises(ValueError, match="another problem .*design set"):
        tune_gains(
            AcrobotParams.paper(),
            design_set(n=4),
            2,
            seed=7,
            t_final=T_FINAL,
            n_startup=2,
            storage=url,
        )


def test_reference_outside_the_ranges_is_refused_or_dropped():
    ranges = ((0, 2000), (0, 2000), (0, 2000), (0, 2000))  # Kdr = -900 is outside
    with pytest.raises(ValueError, match="outside the search ranges of Kdr"):
        tiny_search(None, 2, ranges=ranges)
    r = tiny_search(None, 2, ranges=ranges, reference=None)
    assert r.reference is None and not r.history["reference"].any()
    for row in r.top:
        assert all(lo <= g <= hi for g, (lo, hi) in zip(row["gains"], ranges, strict=True))


def test_two_processes_share_a_study_and_stop_at_the_budget(tmp_path):
    r = tiny_search(sqlite_url(tmp_path / "par.db"), 4, processes=2)
    assert r.n_trials == 4 and r.info["processes"] == 2
    assert r.history["reference"][0]
    # the call's own trials are counted over all its processes: 3 more, not 3 each
    more = tiny_search(sqlite_url(tmp_path / "par.db"), None, trials=3, processes=2)
    assert more.n_trials == 7 and len(more.info["ran"]) == 3 and more.info["processes"] == 2


# --------------------------------------------------------------------------------- CLI
def _without_paths(out: str, *paths: Path) -> str:
    for p in paths:
        out = out.replace(str(p), "<path>")
    return out


def test_cli_runs_are_reproducible(capsys, tmp_path):
    a, b = tmp_path / "a.db", tmp_path / "b.db"
    code_a, out_a, err_a = cli(capsys, "tune", *TINY, "--budget", "4", "--study", str(a))
    code_b, out_b, err_b = cli(capsys, "tune", *TINY, "--budget", "4", "--study", str(b))
    assert code_a == code_b == 0, err_a + err_b
    assert err_a == err_b == ""  # no progress bar off a TTY, no Optuna logging
    assert _without_paths(out_a, a) == _without_paths(out_b, b)
    assert "(new), 4 complete trials" in out_a
    assert re.search(r"^paper: +trial 0, Kpθ,Kdθ,Kpr,Kdr = 900, 900, 350, -900:", out_a, re.M)
    assert re.search(r"^best: +trial \d, Kpθ,Kdθ,Kpr,Kdr = ", out_a, re.M)
    table = out_a.split("top 4:\n", 1)[1].strip().splitlines()
    assert table[0].split()[:2] == ["rank", "trial"] and len(table) == 5
    assert any(line.endswith("(paper's gains)") for line in table)


def _complete_in(path: Path) -> int:
    with sqlite3.connect(path) as db:
        return db.execute("select count(*) from trials where state = 'COMPLETE'").fetchone()[0]


@pytest.mark.parametrize("resume", [["--study-budget", "4"], ["--budget", "2"]])
def test_cli_resume_continues_to_the_budget(capsys, tmp_path, resume):
    # an interrupted study (2 of 4) is finished by --study-budget 4, or by --budget 2 (two
    # more of this worker's own): the same study as a straight run of --budget 4
    s, r = tmp_path / "s.db", tmp_path / "r.db"
    code, out_straight, _ = cli(capsys, "tune", *TINY, "--budget", "4", "--study", str(s))
    assert "budget:      4 trials of this worker\n" in out_straight
    assert cli(capsys, "tune", *TINY, "--budget", "2", "--study", str(r))[0] == 0
    code, out, err = cli(capsys, "tune", *TINY, *resume, "--study", str(r))
    assert code == 0, err
    assert "(continued from 2 complete trials), 4 complete trials" in out
    assert "this worker: 2 trials (2, 3)" in out
    # everything from the best trial on is the same as a straight run
    assert out.split("best:", 1)[1] == out_straight.split("best:", 1)[1]
    assert _complete_in(r) == 4


def test_cli_budget_is_the_workers_own_and_study_budget_the_studys(capsys, tmp_path):
    s = tmp_path / "s.db"
    assert cli(capsys, "tune", *TINY, "--budget", "2", "--study", str(s))[0] == 0
    # --budget on a continued study: that many more
    code, out, err = cli(capsys, "tune", *TINY, "--budget", "2", "--study", str(s))
    assert code == 0 and "(continued from 2 complete trials), 4 complete trials" in out, err
    # --study-budget on a study that holds it: nothing runs
    code, out, err = cli(capsys, "tune", *TINY, "--study-budget", "3", "--study", str(s))
    assert code == 0, err
    assert "budget:      until the study holds 3 complete trials\n" in out
    assert "4 complete trials; it already held more than the --study-budget of 3" in out
    assert "this worker: 0 trials\n" in out
    # both: whichever comes first
    code, out, err = cli(capsys, "tune", *TINY, "--budget", "1", "--study-budget", "9",
                         "--study", str(s))  # fmt: skip
    assert code == 0 and "this worker: 1 trials (4)" in out, err
    assert "1 trials of this worker, or until the study holds 9 complete trials, whichever" in out
    code, out, err = cli(capsys, "tune", *TINY, "--budget", "5", "--study-budget", "6",
                         "--study", str(s))  # fmt: skip
    assert code == 0 and "this worker: 1 trials (5)" in out, err
    assert _complete_in(s) == 6


def test_cli_writes_the_history_plot(capsys, tmp_path):
    png = tmp_path / "history.png"
    code, out, err = cli(capsys, "tune", *TINY, "--budget", "3", "--plot", str(png))
    assert code == 0, err
    assert f"wrote {png}" in out
    # a PNG, and not an empty canvas: axes, dots, legend at 960 x 540 px take well over 10 kB
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_plot_history_draws_into_given_axes(straight5):
    from acrobot.viz.plots import new_figure
    from acrobot.viz.tune import plot_history

    fig = new_figure()
    ax = fig.add_subplot()
    assert plot_history(straight5, ax=ax) is fig
    labels = ax.get_legend_handles_labels()[1]
    assert "paper's gains (900, 900, 350, -900)" in labels and "best so far" in labels


@pytest.fixture
def not_a_db(tmp_path) -> Path:
    p = tmp_path / "junk.db"
    p.write_text("this is not an SQLite file\n" * 100)
    return p


BAD = [
    ["--budget", "0"],
    ["--budget", "x"],
    ["--budget", "-3"],
    ["--budget", "2.5"],
    ["--study-budget", "0"],
    ["--study-budget", "x"],
    ["--study-budget", "-1"],
    ["--gain-range", "5,5"],
    ["--gain-range", "10,-10"],
    ["--kdr-range", "1,0"],
    ["--variant", "sideways"],
    ["--set", "sobol"],
    ["--thp", "10,-10"],
    ["--tha", "10"],
    ["--n", "1"],
    ["--t-final", "1.5"],  # shorter than the 2 s hold
    ["--processes", "2"],  # without --study
    ["--workers", "2"],  # tune runs processes: --processes (--workers is threads elsewhere)
    ["--study", "/no/such/dir/s.db"],
    ["--study", "STUDY.txt"],
    ["--plot", "h.jpg"],
    ["--gain-range", "0,2000"],  # excludes the paper's Kdr = -900 (trial 0)
]


@pytest.mark.parametrize("args", BAD, ids=[" ".join(a) for a in BAD])
def test_cli_bad_input_is_one_line_and_exit_2(capsys, args):
    code, out, err = cli(capsys, "tune", *TINY, "--budget", "2", *args)
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith("acrobot"), err


def test_cli_unreadable_or_mismatched_study_is_one_line_and_exit_2(capsys, tmp_path, not_a_db):
    code, _, err = cli(capsys, "tune", *TINY, "--budget", "1", "--study", str(not_a_db))
    assert code == 2 and len(err.splitlines()) == 1 and "cannot open" in err, err
    s = tmp_path / "s.db"
    assert cli(capsys, "tune", *TINY, "--budget", "1", "--study", str(s))[0] == 0
    code, _, err = cli(capsys, "tune", *TINY, "--budget", "2", "--study", str(s), "--n", "4")
    assert code == 2 and len(err.splitlines()) == 1 and "another problem" in err, err


def test_cli_no_reference_allows_one_sided_ranges(capsys):
    code, out, err = cli(
        capsys, "tune", *TINY, "--budget", "2", "--gain-range", "0,2000", "--no-reference"
    )
    assert code == 0, err
    assert "paper:" not in out and "(paper's gains)" not in out


def test_console_script_prints_no_traceback_and_no_bar_off_a_tty(tmp_path):
    exe = Path(sys.executable).with_name("acrobot")
    cmd = (
        [str(exe)]
        if exe.exists()
        else [sys.executable, "-c", "import sys; from acrobot.cli import main; sys.exit(main())"]
    )
    ok = subprocess.run(
        [*cmd, "tune", *TINY, "--budget", "2"], capture_output=True, text=True, timeout=120
    )
    assert ok.returncode == 0 and ok.stderr == "", ok.stderr
    assert "top 2:" in ok.stdout
    bad = subprocess.run(
        [*cmd, "tune", "--gain-range", "3,1"], capture_output=True, text=True, timeout=120
    )
    assert bad.returncode == 2 and len(bad.stderr.splitlines()) == 1
    assert "Traceback" not in bad.stderr


def test_ctrl_c_on_a_stored_study_says_how_to_continue_it(capsys):
    from acrobot.cli.tune import _named_errors

    with pytest.raises(KeyboardInterrupt), _named_errors("sqlite:///x.db", "x.db"):
        raise KeyboardInterrupt
    err = capsys.readouterr().err
    assert err.startswith("acrobot tune: study x.db keeps its complete trials")
    assert "--study-budget N stops when it holds N" in err and len(err.splitlines()) == 1
    with pytest.raises(KeyboardInterrupt), _named_errors(None, "in memory"):
        raise KeyboardInterrupt
    assert capsys.readouterr().err == ""  # nothing to continue
