"""Every option does what it says (issue 20): the options that were silently ignored or
unchecked, each through the command line as a user types it (``acrobot.cli.main`` in-process,
its stderr captured): a refusal is ONE line ``acrobot CMD: error: ...``, exit 2, no traceback,
before any work; an accepted option shows in the printed run header.

The one rule of the controller options (:data:`acrobot.cli.validate.CONTROLLER_RULE`) is
checked by a Hypothesis test that generates option combinations.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acrobot.cli import main
from acrobot.cli.design import rows
from acrobot.cli.validate import CONTROLLER_RULE
from acrobot.design import load

ROOT = Path(__file__).resolve().parents[1]
D500 = ROOT / "designs" / "paper" / "comsip_then_lqr_500.json"
SPONG_RAG = ROOT / "designs" / "realaigym" / "global_spong.json"


def _refused(capsys, argv: list[str], match: str) -> str:
    """``argv`` exits 2 with one line ``acrobot CMD: error: ...`` matching ``match``."""
    assert main(argv) == 2
    cap = capsys.readouterr()
    lines = cap.err.splitlines()
    assert len(lines) == 1, cap.err
    assert lines[0].startswith(f"acrobot {argv[0]}: error: "), lines[0]
    assert "Traceback" not in cap.err and re.search(match, lines[0]), lines[0]
    assert cap.out == ""  # refused before any work (nothing printed)
    return lines[0]


def _design_file(tmp_path: Path, drop: tuple[str, ...] = (), plant_drop: str | None = None):
    data = json.loads(D500.read_text(encoding="utf-8"))
    for key in drop:
        if key in data["values"]:
            del data["values"][key]
        else:
            del data[key]
    if plant_drop is not None:
        del data["plant"][plant_drop]
    path = tmp_path / "d.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


# --------------------------------------------------------------------- design files
@pytest.mark.parametrize(
    "drop, plant_drop, match",
    [
        (("Kpt",), None, r"values lack Kpt .*takes no defaults"),
        (("q_da", "r"), None, r"values lack q_da, r"),
        (("torque_limit",), None, r"missing torque_limit"),
        (("options",), None, r"options lack variant"),
        ((), "damping_a", r"plant lacks damping_a"),
    ],
)
def test_design_file_missing_a_value_is_refused(tmp_path, capsys, drop, plant_drop, match):
    path = _design_file(tmp_path, drop, plant_drop)
    _refused(capsys, ["simulate", "--design", str(path)], match)


# ----------------------------------------------------------- the one controller rule
@pytest.mark.parametrize(
    "extra, match",
    [
        (["--design", str(D500), "--controller", "lqr"], r"--design and --controller: .*source"),
        (["--controller", "lqr", "--design", str(D500)], r"--design and --controller"),
        (["--design", str(D500), "--param", "Kpt=5"], r"--design and --param"),
        (["--gains", "1,2,3,4", "--param", "Kpt=5"], r"--param and --gains both set Kpt"),
        (["--param", "Kpt=5", "--gains", "1,2,3,4"], r"--param and --gains both set Kpt"),
        (["--param", "Kpt=5", "--param", "Kpt=6"], r"Kpt is set twice"),
        (["--controller", "comsip_then_lqr", "--param", "threshold=3", "--lqr-threshold", "4"],
         r"--param and --lqr-threshold both set threshold"),
        (["--controller", "lqr", "--controller-data", "1"], r"--controller-data applies to"),
    ],
)  # fmt: skip
def test_conflicting_controller_options_are_refused(capsys, extra, match):
    _refused(capsys, ["simulate", "--t-final", "0.01", *extra], match)


def test_the_rule_is_stated_in_help_and_the_docs(capsys):
    assert main(["simulate", "--help"]) == 0
    assert " ".join(capsys.readouterr().out.split()).count(CONTROLLER_RULE) == 1
    usage = " ".join((ROOT / "docs" / "usage.md").read_text(encoding="utf-8").split())
    assert CONTROLLER_RULE in usage


def test_design_torque_limit_override_applies_and_is_printed(capsys):
    """An explicit --torque-limit replaces the design's 500 N m: printed and applied."""
    base = ["simulate", "--design", str(D500), "--x0", "170,0,0,0", "--t-final", "1"]
    for extra, limit in (([], 500), (["--torque-limit", "1000"], 1000),
                         (["--torque-limit", "200"], 200)):  # fmt: skip
        assert main([*base, *extra]) == 0
        out = capsys.readouterr().out
        head, run = out.splitlines()[:2]
        assert "<=" not in head  # the limit is printed once, where it applies
        assert run.endswith(f"|τa| <= {limit} N m")
        peak = float(re.search(r"max \|τa\|:\s+(\S+) N m", out).group(1))
        assert peak == pytest.approx(limit)  # a hanging start saturates at the limit


def test_design_for_another_plant_is_refused(capsys):
    _refused(capsys, ["simulate", "--design", str(SPONG_RAG), "--preset", "paper"],
             r"another plant than --preset paper .*own plant \(drop --preset\)")  # fmt: skip
    # the same rule in compare (a design beside the families) and realaigym global
    _refused(capsys, ["compare", "--design", str(D500), "--preset", "spong"], "another plant")
    _refused(capsys, ["realaigym", "global", "--design", str(D500)], "another plant")
    assert main(["simulate", "--design", str(D500), "--preset", "paper", "--t-final", "0.01"]) == 0
    capsys.readouterr()


# ---------------------------------------------------------------- the run's duration
def test_dt_that_does_not_divide_the_run_is_refused_naming_one_that_does(capsys):
    line = _refused(capsys, ["simulate", "--dt", "0.003"], r"does not divide --t-final 10 s")
    assert "--dt 0.0025" in line and "--t-final 9.999" in line
    _refused(capsys, ["basin", "--t-final", "1", "--dt", "0.3", "--hold", "0.5"], "--dt 0.25")


def test_push_after_the_run_is_refused_and_a_cut_push_is_said(capsys):
    _refused(capsys, ["simulate", "--push", "5,0,20,30"], r"--push starts at 20 s, not before")
    assert main(["simulate", "--push", "5,0,0.5,3", "--t-final", "1"]) == 0
    run = capsys.readouterr().out.splitlines()[1]
    assert "0.5 <= t < 1 s (cut at the run's end" in run


# --------------------------------------------- the header reflects every accepted option
_FAMILIES = ("comsip", "comsip_then_lqr", "lqr", "ncpfl", "spong")
_OPTION = st.sampled_from(
    [
        ("--design", str(D500)),
        ("--controller", None),
        ("--gains", "1,2,3,4"),
        ("--param", "Kpt=5"),
        ("--param", "k_p=30"),
        ("--lqr-threshold", "77"),
        ("--variant", "consistent"),
        ("--torque-limit", "321"),
        ("--preset", "paper"),
        ("--preset", "spong"),
    ]
)


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(
    options=st.lists(_OPTION, min_size=1, max_size=4, unique=True),
    family=st.sampled_from(_FAMILIES),
)
def test_every_accepted_combination_shows_in_the_header(capsys, options, family):
    argv = ["simulate", "--t-final", "0.002", "--dt", "0.001"]
    for opt, value in options:
        argv += [opt, family if value is None else value]
    code = main(argv)
    cap = capsys.readouterr()
    if code != 0:
        assert code == 2 and len(cap.err.splitlines()) == 1 and cap.out == "", cap.err
        assert cap.err.startswith("acrobot simulate: error: ")
        return
    head, run = cap.out.splitlines()[:2]
    given_ = dict(options)
    if "--design" in given_:
        assert "comsip_then_lqr (literal, gains Kpθ,Kdθ,Kpr,Kdr = 1645" in head
        assert not ({"--controller", "--gains", "--param", "--variant"} & set(given_))
    else:
        name = family if "--controller" in given_ else "comsip"
        assert head.split(", ", 1)[1].startswith(f"{name} (")
    if "--gains" in given_:
        assert "Kpθ,Kdθ,Kpr,Kdr = 1, 2, 3, 4" in head
    for opt, value in options:
        if opt == "--param":
            k, v = value.split("=")
            shown = {"Kpt": f"Kpθ,Kdθ,Kpr,Kdr = {v},", "k_p": f"k_p = {v}"}[k]
            assert shown in head
    if "--lqr-threshold" in given_:
        assert "x̃ᵀ S x̃ < 77" in head
    if "--variant" in given_:
        assert "(consistent, gains" in head
    if "--torque-limit" in given_:
        assert run.endswith("|τa| <= 321 N m")
    elif "--design" in given_:
        assert run.endswith("|τa| <= 500 N m")
    if "--preset" in given_:
        assert head.startswith(f"acrobot simulate: params {given_['--preset']},")


# ------------------------------------------------------------------------------ tune
def test_tune_plot_is_written_by_a_family_search_too(tmp_path, capsys):
    pytest.importorskip("optuna")
    plot = tmp_path / "t.png"
    argv = ["tune", "--controller", "comsip_then_lqr", "--budget", "2", "--n", "2",
            "--t-final", "0.2", "--hold", "0.1", "--plot", str(plot)]  # fmt: skip
    assert main(argv) == 0
    assert f"wrote {plot}" in capsys.readouterr().out
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ------------------------------------------------------------------------- realaigym
def _their_csv(tmp_path: Path, name: str, edit) -> Path:
    import gzip

    src = ROOT / "tests" / "data" / "realaigym" / "simulation_ilqr_tvlqr_sim_swingup.csv.gz"
    lines = gzip.decompress(src.read_bytes()).decode("utf-8").splitlines()
    path = tmp_path / f"{name}.csv"
    path.write_text("\n".join(edit(lines)) + "\n", encoding="utf-8")
    return path


def _set(lines: list[str], row: int, col: int, value: str) -> list[str]:
    fields = lines[row].split(",")
    fields[col] = value
    return [*lines[:row], ",".join(fields), *lines[row + 1 :]]


@pytest.mark.parametrize(
    "name, edit, match",
    [
        ("reversed", lambda ls: [ls[0], *ls[:0:-1]], r"time must increase: line 3"),
        ("nan", lambda ls: _set(ls, 5, 3, "nan"), r"line 6: vel_meas1 is not finite \(nan\)"),
        ("inf", lambda ls: _set(ls, 9, 6, "inf"), r"line 10: tau_con2 is not finite"),
        ("gap", lambda ls: [*ls[:10], *ls[11:]], r"time must be uniformly sampled"),
        ("repeat", lambda ls: [*ls[:10], ls[9], *ls[10:]], r"time must increase"),
        ("fields", lambda ls: [*ls[:7], ls[7] + ",1", *ls[8:]], r"line 8 has 8 fields"),
        ("twice", lambda ls: [ls[0].replace("vel_meas2", "vel_meas1"), *ls[1:]], "named twice"),
    ],
)  # fmt: skip
def test_realaigym_score_refuses_what_their_scoring_cannot_read(tmp_path, capsys, name, edit,
                                                                  match):  # fmt: skip
    path = _their_csv(tmp_path, name, edit)
    _refused(capsys, ["realaigym", "score", str(path)], match)


def test_realaigym_score_of_their_file_runs_and_velocity_cost_is_one_unit(tmp_path, capsys):
    from acrobot.analysis.realaigym import CRITERIA

    path = _their_csv(tmp_path, "good", lambda ls: ls)
    assert main(["realaigym", "score", str(path)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"velocity_cost\s+\S+\s+rad²/s", out)
    # their tables' title (kept, it is theirs) is explained where a table is printed
    assert "m²/s²" in CRITERIA["velocity_cost"]
    assert main(["realaigym", "leaderboard", "--entries", "spong"]) == 0
    assert "units: Velocity Cost is Σ q̇ᵀq̇ Δt in rad²/s" in capsys.readouterr().out


def test_realaigym_global_is_bounded_before_work(capsys):
    _refused(capsys, ["realaigym", "global", "--episodes", "100000000"],
             r"2e\+08 episodes.*more than --max-memory")  # fmt: skip
    _refused(capsys, ["realaigym", "global", "--episodes", "200000", "--max-memory", "8G"],
             r"trajectory-steps\) is more than 5e\+09")  # fmt: skip


def test_realaigym_subcommands_have_descriptions(capsys):
    for action in ("score", "leaderboard", "global"):
        assert main(["realaigym", action, "--help"]) == 0
        usage, _, rest = capsys.readouterr().out.partition("\n\n")
        assert (
            rest.split("\n\n")[0].strip()
            and not rest.startswith("positional")
            and not (rest.startswith("options"))
        ), action


# --------------------------------------------------------- --controller module:function
def test_user_function_reading_past_its_data_is_refused_and_cwd_is_importable(
    tmp_path, monkeypatch, capsys
):
    """``myctrl_issue20.py`` in the current directory, imported as ``python -m`` would; a
    law that reads two values refused with fewer, run with two."""
    import sys

    (tmp_path / "myctrl_issue20.py").write_text(
        "import numba\n\n@numba.njit\ndef pd(data, t, thp, tha, dthp, dtha):\n"
        "    return -(data[0] * tha + data[1] * dtha)\n",
        encoding="utf-8",
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", list(sys.path))  # restored after the test
    base = ["simulate", "--controller", "myctrl_issue20:pd", "--t-final", "0.01"]
    _refused(capsys, base, r"reads past its data \(0 values from --controller-data\)")
    _refused(capsys, [*base, "--controller-data", "3"], r"reads past its data \(1 value ")
    assert main([*base, "--controller-data", "10,1"]) == 0
    assert "myctrl_issue20:pd, data=[10, 1]" in capsys.readouterr().out


# ------------------------------------------------------------------------------ basin
def test_basin_plot_and_html_are_all_or_none_when_interrupted(tmp_path, monkeypatch, capsys):
    import acrobot.viz.html as html

    def interrupted(*a, **k):
        raise KeyboardInterrupt  # Ctrl-C during the page step

    monkeypatch.setattr(html, "basin_page", interrupted)
    plot, page = tmp_path / "p.png", tmp_path / "p.html"
    argv = ["basin", "--thp", "0,10,2", "--tha", "0,10,2", "--t-final", "0.2", "--hold", "0.1",
            "--plot", str(plot), "--html", str(page)]  # fmt: skip
    assert main(argv) == 130
    assert "interrupted" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # neither file, nor a temporary


# ----------------------------------------------------------------------- design files
def test_design_show_is_a_table_of_everything_in_the_file(capsys):
    assert main(["design", "show", str(D500)]) == 0
    out = capsys.readouterr().out
    table = {tuple(line.split(None, 2)[:2]): line.split(None, 2)[2] for line in
             out.splitlines()[2:] if len(line.split(None, 2)) == 3}  # fmt: skip
    data = json.loads(D500.read_text(encoding="utf-8"))
    assert table[("design", "family")] == "comsip_then_lqr (variant = literal)"
    assert re.search(r"design\s+torque limit\s+500 N m\n", out)
    for k, v in data["values"].items():
        assert table[("values", k)].startswith(f"{v:.6g} ")  # every value, with its unit
    assert table[("plant", "preset")] == "paper" and table[("plant", "mp")] == "7 kg"
    assert re.search(r"found for\s+criterion.hold_s\s+2\n", out)
    assert re.search(r"found for\s+t_final\s+30 s\n", out)
    assert "design_set.thp" not in out  # a torus: the unused ranges of old files are not shown
    assert table[("scores", "converged")] == str(data["scores"]["converged"])


def test_design_diff_lists_the_entries_that_differ(capsys):
    other = ROOT / "designs" / "paper" / "comsip_then_lqr_1000.json"
    assert main(["design", "diff", str(D500), str(other)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert re.match(r"acrobot design: A = .*, B = .*: \d+ of \d+ entries differ", out[0])
    limit = next(line for line in out if "torque limit" in line)
    assert re.search(r"torque limit\s+500 N m\s+1000 N m$", limit)
    assert not any(line.split()[0] == "plant" for line in out[2:])  # same plant: not listed
    assert main(["design", "diff", str(D500), str(D500)]) == 0
    n = len(rows(load(D500), docs=False))
    assert capsys.readouterr().out.splitlines() == [
        f"acrobot design: A = {D500}, B = {D500}: 0 of {n} entries differ"
    ]


def test_write_design_is_mode_0644_and_records_names_and_units(tmp_path, capsys):
    pytest.importorskip("optuna")
    import os
    import stat

    out = tmp_path / "best.json"
    argv = ["tune", "--controller", "ncpfl", "--set", "torus", "--n", "2", "--budget", "1",
            "--t-final", "0.2", "--hold", "0.1", "--write-design", str(out)]  # fmt: skip
    assert main(argv) == 0
    capsys.readouterr()
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask  # as every other output
    found = json.loads(out.read_text(encoding="utf-8"))["found_for"]
    assert found["criterion"] == {"angle_tol_deg": 2.0, "rate_tol_rad_s": 0.05, "hold_s": 0.1}
    assert "thp" not in found["design_set"] and "from -180°" in found["design_set"]["angles"]
    assert main(["design", "show", str(out)]) == 0  # and it reads back
    assert "criterion.hold_s" in capsys.readouterr().out


# ------------------------------------------------------------------------------ kapitza
def test_kapitza_prediction_names_the_reason_it_decided(capsys):
    """The default case (the paper's Fig. 2) has its tangential minimum far from upright, at
    the edge of the visited range: the verdict says that, not "within 2° of upright"."""
    assert main(["kapitza"]) == 0
    out = capsys.readouterr().out
    tang = re.search(r"tangential:\s+U_eff min at θs = (\S+)°", out)
    pred = next(line for line in out.splitlines() if line.startswith("prediction:"))
    where = f"minimum at θs = {tang.group(1)}°"
    if pred.startswith("prediction:     stable"):
        assert abs(float(tang.group(1))) < 2.0 and where in pred
    else:
        assert where in pred or "no fast forcing" in pred
        assert "within 2° of upright)" not in pred


def test_design_torque_limit_override_is_printed_by_compare_and_robustness(capsys):
    base = ["--design", str(D500), "--controllers", "lqr", "--t-final", "0.2", "--hold", "0.1"]
    for limit in ("1000", None):
        extra = [] if limit is None else ["--torque-limit", limit]
        assert main(["compare", "--set", "random", "--n", "2", *base, *extra]) == 0
        head = capsys.readouterr().out.splitlines()[0]
        assert head.endswith(f"|τa| <= {limit or 500} N m")
    rob = ["robustness", "--quick", "--design", str(D500), "--controllers", "lqr",
           "--n-starts", "1", "--t-final", "0.2", "--categories", "delay",
           "--torque-limit", "1000"]  # fmt: skip
    assert main(rob) == 0
    assert capsys.readouterr().out.splitlines()[0].endswith("|τa| <= 1000 N m")
