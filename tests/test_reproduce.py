"""``acrobot reproduce``: the quick run end to end, and the report's numbers come from the code.

The end-to-end test runs the real console script once (``--quick``, a module fixture, about a
minute on two cores with a warm numba cache): CI runs this, so it is not marked slow. The
other tests check the pieces in-process: a section recomputed gives exactly the text of the
report; the window criteria and the continuation behind them; the linearisation's zero
eigenvalues against an independent linear model; the CLI's one-line errors.
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot.analysis.outcomes import CRITERIA, tail_pass, window_flags
from acrobot.analysis.structure import linear_eigs
from acrobot.batch import simulate_many
from acrobot.cli import main
from acrobot.controllers import LQR, ComSip
from acrobot.criteria import ConvergenceCriterion
from acrobot.dynamics import linearize_upright
from acrobot.paper import (
    ORDER,
    REPORT_NAME,
    ReproConfig,
    Section,
    SectionSpec,
    compute_order,
    figure_names,
    markdown,
)
from acrobot.paper.claims import NEEDS as claims_needs
from acrobot.paper.denominator import section_denominator
from acrobot.paper.figs34 import section_fig3

_SCRIPT = Path(sys.executable).with_name("acrobot")
CLI = (
    [str(_SCRIPT)]
    if _SCRIPT.exists()
    else [sys.executable, "-c", "import sys; from acrobot.cli import main; sys.exit(main())"]
)
#: The quick run: a few minutes at most on a cold numba cache (compiling every kernel).
QUICK_TIMEOUT = 900.0
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def params() -> AcrobotParams:
    return AcrobotParams.paper()


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory) -> tuple[subprocess.CompletedProcess, Path]:
    out = tmp_path_factory.mktemp("repro")
    r = subprocess.run(
        [*CLI, "reproduce", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=QUICK_TIMEOUT,
    )
    return r, out


# ----------------------------------------------------------------------------- end to end
def test_quick_run_writes_the_report_and_every_figure_it_names(quick_report):
    r, out = quick_report
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    report = out / REPORT_NAME
    assert report.is_file()
    assert str(report) in r.stdout
    text = report.read_text(encoding="utf-8")
    names = figure_names(text)
    # every section that draws links its figures: Figs. 2-4 (two variants each), the maps...
    assert len(names) >= 15, names
    assert len(set(names)) == len(names)
    for name in names:
        f = out / name
        assert f.is_file(), name
        with open(f, "rb") as fh:
            assert fh.read(8) == PNG_MAGIC, name
    # one progress line per section start and end
    assert r.stderr.count(" done in ") == len(ORDER)
    for key in ("## Configuration", "Claims of the paper, tested", "## Wall time"):
        assert key in text


def test_every_section_is_in_the_report_in_order(quick_report):
    _, out = quick_report
    text = (out / REPORT_NAME).read_text(encoding="utf-8")
    positions = [text.index(f"## {i}. ") for i in range(1, len(ORDER) + 1)]
    assert positions == sorted(positions)
    assert f"## {len(ORDER) + 1}. " not in text


def test_claims_table_has_a_verdict_for_both_variants(quick_report):
    _, out = quick_report
    text = (out / REPORT_NAME).read_text(encoding="utf-8")
    block = text.split("## 1. Claims of the paper, tested", 1)[1].split("\n## 2.", 1)[0]
    rows = [ln for ln in block.splitlines() if ln.startswith("| ") and "---" not in ln][1:]
    assert len(rows) >= 20  # the claims of sections II-IV listed in section_claims
    verdicts = ("holds", "does not hold", "partly", "not ", "holds with another gain sign")
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split(" | ")]
        assert len(cells) == 6, row
        for verdict in cells[4:]:
            assert verdict.startswith(verdicts), row


# ----------------------------------------------------------------- numbers come from code
@pytest.mark.parametrize("key", ["denominator", "fig3"])
def test_a_recomputed_section_is_verbatim_in_the_report(quick_report, params, key):
    """The section's Markdown depends only on its data: recomputing it gives the report's text
    byte for byte (deterministic runs), so no number there was typed by hand."""
    _, out = quick_report
    text = (out / REPORT_NAME).read_text(encoding="utf-8")
    cfg = ReproConfig.quick_run()
    section = {"denominator": section_denominator, "fig3": section_fig3}[key](cfg, params)
    assert section.markdown in text
    # and its numbers are the data's: the denominator's minimum as printed
    if key == "denominator":
        assert markdown.g(section.data["min_refined"], 6) in section.markdown


def test_configuration_table_lists_every_setting(quick_report):
    _, out = quick_report
    text = (out / REPORT_NAME).read_text(encoding="utf-8")
    cfg = ReproConfig.quick_run()
    for name, value in cfg.rows():
        assert f"| {name} | {value} |" in text


def test_quick_is_a_smaller_version_of_the_full_run():
    full, quick = ReproConfig.full(), ReproConfig.quick_run()
    assert quick.quick and not full.quick
    for f in fields(ReproConfig):
        a, b = getattr(quick, f.name), getattr(full, f.name)
        if f.name.endswith(("_n", "_t", "_states", "_budget", "_samples")):
            assert a <= b, f.name
    assert full.rest_n >= 73  # the "full run at least 73 x 73"
    assert full.horizons == (30.0, 60.0, 120.0)


# ----------------------------------------------------------------------- window criteria
def test_window_flags_on_known_windows(params):
    r_des = params.r_upright
    n = 5
    upright = np.zeros((n, 4))
    tilted = np.zeros((n, 4))
    tilted[:, 0] = np.radians(3.0)  # θp = 3°: θs = 3° × (k1 + k2)/(k1 + k2) for θa = 0
    folded = np.zeros((n, 4))
    folded[:, 1] = np.radians(1.0)
    bad = upright.copy()
    bad[2, 0] = np.nan
    spin = np.zeros((n, 4))
    spin[:, 1] = np.linspace(0.0, 2.5 * math.pi, n)
    flags = window_flags(params, np.stack([upright, tilted, folded, bad, spin]), r_des)
    assert flags["joint_2"].tolist() == [True, False, True, False, False]
    assert flags["joint_5"].tolist() == [True, True, True, False, False]
    # θa = 0: the CoM is on the first link's line, θs = θp exactly
    assert flags["ths_max"][1] == pytest.approx(np.radians(3.0), rel=1e-12)
    assert flags["ths_2"].tolist()[:4] == [True, False, True, False]
    assert flags["ths_5"].tolist()[:4] == [True, True, True, False]
    assert flags["com_2"][0] and not flags["com_2"][1]
    assert flags["spin"].tolist() == [False, False, False, False, True]
    assert flags["rs_min"][0] == pytest.approx(r_des, rel=1e-12)


def test_window_joint_criterion_is_the_projects_criterion(params):
    """window_flags' "joint_2" on a recorded run's last 2 s is ConvergenceCriterion.evaluate."""
    ctrl = ComSip(params, (900.0, 900.0, -350.0, -900.0), "consistent")
    x0s = np.radians([[1.0, 0.0, 0.0, 0.0], [10.0, -35.0, 0.0, 0.0], [0.5, 0.5, 0.0, 0.0]])
    res = simulate_many(params, ctrl, x0s, 12.0, record_every=1)
    crit = ConvergenceCriterion()
    last = res.t >= res.t[-1] - crit.hold - 1e-9
    flags = window_flags(params, res.x[:, last], ctrl.r_des)
    expected = [crit.evaluate(res.t, res.x[i])[0] for i in range(len(x0s))]
    assert flags["joint_2"].tolist() == expected
    assert flags["joint_2"].tolist() == res.converged.tolist()


def test_tail_pass_is_the_continuation_of_the_run(params):
    """Continuing from the state at T gives the samples of [T, T + hold] of a longer run, bit
    for bit (the closed loop is autonomous), so the window judged is the longer run's."""
    ctrl = ComSip(params, variant="literal")
    x0s = np.radians([[10.0, -35.0, 0.0, 0.0], [120.0, 30.0, 0.0, 0.0]])
    t, hold, dt = 3.0, 0.5, 1e-3
    short = simulate_many(params, ctrl, x0s, t, dt)
    long = simulate_many(params, ctrl, x0s, t + hold, dt, record_every=1)
    tail = tail_pass(params, ctrl, short.x_final, np.ones(2, bool), hold, dt, ctrl.r_des)
    window = long.x[:, long.t >= t - 1e-9]
    direct = window_flags(params, window, ctrl.r_des)
    for name in (*CRITERIA, "spin"):
        assert tail[name].tolist() == direct[name].tolist(), name
    for name in ("ths_max", "rs_min", "rs_max", "tha_min", "tha_max", "rate_max"):
        np.testing.assert_array_equal(tail[name], direct[name])  # same bits


def test_tail_pass_skips_rows_not_valid(params):
    ctrl = ComSip(params)
    x = np.zeros((2, 4))
    out = tail_pass(params, ctrl, x, np.array([True, False]), 0.2, 1e-3, ctrl.r_des)
    assert out["joint_2"].tolist() == [True, False]
    assert math.isnan(out["rs_min"][1]) and not math.isnan(out["rs_min"][0])


# ----------------------------------------------------------------------- linearisation
def test_linear_eigs_finds_no_zero_for_lqr(params):
    """LQR's closed loop is A − B K of the plant's own linearisation: no zero eigenvalue, and
    the finite-difference spectrum equals the linear one. Central differences at step 1e-6
    err by ~1e-10 in the Jacobian (rounding 1e-16 |f| / 1e-6); this LQR has a nearly double
    pair (−3.0009 ± 0.0024j), which moves by about √(1e-10 · |J|) ~ 1e-5 at most."""
    lqr = LQR(params)
    ev, zero = linear_eigs(params, lqr)
    a, b = linearize_upright(params)
    exact = np.linalg.eigvals(a - b @ np.atleast_2d(lqr.K))
    assert not zero.any()
    np.testing.assert_allclose(np.sort_complex(ev), np.sort_complex(exact), atol=1e-5)


def test_linear_eigs_finds_the_double_zero_of_the_comsip_loop(params):
    """The radial terms are second order at upright (docs/reading.md, defect 13): two zero
    eigenvalues, the other two independent of the finite-difference step."""
    from acrobot.analysis.linear import closed_loop_jacobian

    ctrl = ComSip(params)
    ev, zero = linear_eigs(params, ctrl)
    assert int(zero.sum()) == 2
    assert np.all(ev[zero] == 0)
    other = np.sort_complex(np.linalg.eigvals(closed_loop_jacobian(params, ctrl, eps=1e-4)))
    nonzero = np.sort_complex(ev[~zero])
    # the two true eigenvalues: at step 1e-4 within O(step²) = 1e-8 (relative, generous 1e-6)
    for e in nonzero:
        assert np.min(np.abs(other - e)) < 1e-6 * abs(e)


# ------------------------------------------------------------------------ formatting
def test_table_escapes_pipes_and_figure_names():
    t = markdown.table(["a", "b"], [["|θp| < 2°", 1]])
    assert "\\|θp\\| < 2°" in t
    assert t.splitlines()[1] == "|---|---|"
    md = "x ![one](a.png) y ![two](b_c.png)"
    assert figure_names(md) == ["a.png", "b_c.png"]


def test_anchor_matches_github_style():
    assert markdown.anchor(3, "Fig. 3: from θp = 10°, θa = −35°") == "3-fig-3-from-θp--10-θa--35"


def test_verdict_wording():
    assert markdown.verdict(True) == "holds"
    assert markdown.verdict(False) == "does not hold"
    assert markdown.verdict(False, ["(1, 2, 3, 4)"]).startswith("holds with another gain sign")
    assert markdown.verdict(False, partly="x") == "partly: x"


# ------------------------------------------------------------------------------ CLI
def test_cli_rejects_an_output_that_is_a_file(tmp_path, capsys):
    f = tmp_path / "not_a_dir"
    f.write_text("x")
    code = main(["reproduce", "--quick", "--out", str(f), "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2
    assert err.count("\n") == 1 and "not a directory" in err
    assert "Traceback" not in err


def test_cli_only_computes_the_named_sections_and_refuses_unknown_ones(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["reproduce", "--quick", "--out", str(out), "--quiet", "--only", "fig3"]) == 0
    text = (out / REPORT_NAME).read_text(encoding="utf-8")
    assert "Fig. 3" in text and "Kapitza" not in text.split("## Configuration")[0]
    assert main(["reproduce", "--quick", "--out", str(out), "--only", "fig9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown section fig9" in err[0]


def test_cli_help_names_the_options(capsys):
    code = main(["reproduce", "--help"])
    out, _ = capsys.readouterr()
    assert code == 0
    for opt in ("--out", "--quick"):
        assert opt in out


# ------------------------------------------------------------------------ the builder
def test_compute_order_runs_what_a_section_needs_first():
    order = compute_order(ORDER)
    keys = [s.key for s in order]
    assert sorted(keys) == sorted(s.key for s in ORDER)
    for i, spec in enumerate(order):
        assert set(spec.needs) <= set(keys[:i]), spec.key
    # the claims table reads every other group of the paper (RealAIGym is not one)
    assert [k for k in keys if k != "realaigym"][-1] == "claims"
    # the claims table reads every group of the paper (RealAIGym is not one of its claims)
    assert set(claims_needs) == {s.key for s in ORDER} - {"claims", "tune", "realaigym"}


def test_a_new_section_is_one_spec_in_the_order():
    """A section is a spec (key, build, needs): appended to the order it runs after what it
    needs, and the builder checks unknown needs and cycles."""
    new = SectionSpec("extra", lambda ctx: Section("extra", "t", "m"), needs=("fig2",))
    keys = [s.key for s in compute_order((new, *ORDER))]
    assert keys.index("extra") > keys.index("fig2")
    with pytest.raises(ValueError, match="unknown"):
        compute_order((SectionSpec("x", new.build, needs=("nope",)),))
    a = SectionSpec("a", new.build, needs=("b",))
    b = SectionSpec("b", new.build, needs=("a",))
    with pytest.raises(ValueError, match="cycle"):
        compute_order((a, b))


def test_upright_section_sets_the_planning_designs_apart(quick_report):
    """The committed ``mpc_*`` designs keep a plan between updates (a core-second of planning
    per run): the upright section does not rerun them on its sets but reads each one's
    committed sweeps (one outcome per state), spot-checks rows of them on the current engine,
    and lists them in a table of their own; the static designs' tables do not list them."""
    from acrobot.paper.upright import DESIGNS_DIR, keeps_state, load_designs
    from acrobot.paper.upright_planning import planning_sets

    designs = load_designs(DESIGNS_DIR)
    planning = [d for d in designs if keeps_state(d)]
    assert {d.family for d in planning} == {"mpc"}
    assert all(not keeps_state(d) for d in designs if d.family != "mpc")
    _, out = quick_report
    text = (out / REPORT_NAME).read_text(encoding="utf-8")
    block = text.split(". What brings the paper's Acrobot to upright\n", 1)[1].split("\n## ", 1)[0]
    static, plan = block.split("**Planning designs**", 1)
    assert not [ln for ln in static.splitlines() if ln.startswith("| mpc ")]
    rows = [ln for ln in plan.splitlines() if ln.startswith("| mpc ")]
    files = sorted(DESIGNS_DIR.glob("mpc_*.json"))
    # one table row per committed sweep of each planning design
    assert len(rows) == sum(len(planning_sets(f)) for f in files) > 0
    # the quick run reruns no row (a cold mpc kernel compiles for half a minute): it says so;
    # the spot check itself is tests/test_designs_committed.py's, the full run's 16 rows each
    assert "no row is drawn in this run (`planning_spot` = 0)" in plan
