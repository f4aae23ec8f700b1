"""``acrobot realaigym``: score of their CSV, leaderboard and global tables, one-line errors."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from acrobot.analysis import realaigym as rg
from acrobot.cli import main
from acrobot.params import AcrobotParams

DATA = Path(__file__).parent / "data" / "realaigym"

#: SpongSwingUp's keywords in ``TUNED_SPONG`` -> the ``spong`` family's value names.
_FAMILY = {"R": "r", "torque_limit": "limit"}


def run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_score_prints_every_criterion_and_their_row(capsys, tmp_path):
    png = tmp_path / "ts.png"
    f = DATA / "simulation_ilqr_tvlqr_sim_swingup.csv.gz"
    code, out, err = run(capsys, "realaigym", "score", str(f), "--plot", str(png))
    assert code == 0, err
    for name in rg.Criteria.__slots__:
        assert name in out
    assert "1/1, 3.98, 10.92, 5.0, 2.27, 2.47, 0.077, 100.34, 0.8)" in out  # their v1 row
    assert png.stat().st_size > 10_000


def test_leaderboard_csv_has_ours_and_theirs(capsys, tmp_path):
    args = [
        "--version",
        "v2",
        "--entries",
        "spong-drake",
        "--format",
        "csv",
        "--out",
        str(tmp_path),
    ]
    code, out, err = run(capsys, "realaigym", "leaderboard", *args)
    assert code == 0, err
    rows = list(csv.DictReader(io.StringIO(out)))
    ours = [r for r in rows if r["Source"] == "this package"]
    assert [r["Controller"] for r in ours] == ["spong-drake"]
    assert ours[0]["Swingup Success"] == "1/1"
    assert sum(r["Source"] == "published" for r in rows) == len(rg.PUBLISHED["v2"][1])
    scores = [float(r["RealAI Score"]) for r in rows]
    assert scores == sorted(scores, reverse=True)
    back = rg.read_csv(tmp_path / "spong-drake" / "sim_swingup.csv")  # their format, re-read
    c = rg.criteria(rg_plant(), back)
    assert rg.table_row(c, "v2")[-1] == ours[0]["RealAI Score"]
    assert (tmp_path / "leaderboard.md").read_text().startswith("| Controller |")


def rg_plant():
    from acrobot.params import AcrobotParams

    return AcrobotParams.realaigym("v2")


def test_global_small(capsys):
    code, out, err = run(capsys, "realaigym", "global", "--entries", "spong-drake",
                         "--episodes", "2", "--format", "md")  # fmt: skip
    assert code == 0, err
    ours = [line for line in out.splitlines() if "this package" in line]
    assert len(ours) == 1 and "| 2 |" in ours[0]
    assert out.count("published") == len(rg.PUBLISHED["v3"][1])


def test_errors_are_one_line(capsys, tmp_path):
    code, out, err = run(capsys, "realaigym", "score", str(tmp_path / "nope.csv"))
    assert code == 2 and err.count("\n") == 1 and "not found" in err
    bad = tmp_path / "bad.csv"
    bad.write_text("time,x\n0,1\n")
    code, out, err = run(capsys, "realaigym", "score", str(bad))
    assert code == 2 and err.count("\n") == 1 and "state columns" in err
    code, out, err = run(capsys, "realaigym", "leaderboard", "--entries", "nope")
    assert code == 2 and err.count("\n") == 1
    code, out, err = run(capsys, "realaigym", "global", "--seed", "-1")
    assert code == 2 and err.count("\n") == 1 and "seed" in err


def test_global_takes_design_files(capsys, tmp_path):
    from acrobot.analysis.realaigym import TUNED_SPONG
    from acrobot.design import Design, save

    values = {_FAMILY.get(k, k): v for k, v in TUNED_SPONG["v3"].items()}
    path = save(Design("spong", values, AcrobotParams.realaigym("v2"), 6.0), tmp_path / "my.json")
    code, out, err = run(capsys, "realaigym", "global", "--entries", "spong", "--design",
                         str(path), "--episodes", "2", "--format", "csv")  # fmt: skip
    assert code == 0, err
    rows = {r.split(",")[0]: r.split(",") for r in out.splitlines()[1:]}
    assert rows["my"][1] == "this package" and rows["my"][2:] == rows["spong"][2:]  # same gains
    other = save(Design("spong", values, AcrobotParams.paper(), 6.0), tmp_path / "paper.json")
    code, out, err = run(capsys, "realaigym", "global", "--design", str(other))
    assert code == 2 and err.count("\n") == 1 and "another plant" in err
    code, out, err = run(capsys, "realaigym", "global", "--design", str(tmp_path / "no.json"))
    assert code == 2 and err.count("\n") == 1 and "cannot read" in err


def test_leaderboard_takes_design_files_on_its_versions_plant(capsys, tmp_path):
    """A design file as a leaderboard entry (issue 17: the planning designs on their
    leaderboard from hanging): the same gains as the built-in entry give its row; a design
    on the other version's plant is refused in one line."""
    from acrobot.analysis.realaigym import TUNED_SPONG
    from acrobot.design import Design, save

    values = {_FAMILY.get(k, k): v for k, v in TUNED_SPONG["v2"].items()}
    path = save(Design("spong", values, AcrobotParams.realaigym("v2"), 6.0), tmp_path / "my.json")
    code, out, err = run(capsys, "realaigym", "leaderboard", "--version", "v2", "--entries",
                         "spong", "--design", str(path), "--format", "csv")  # fmt: skip
    assert code == 0, err
    rows = {r.split(",")[0]: r.split(",") for r in out.splitlines()[1:]}
    assert rows["my"][1] == "this package" and rows["my"][2:] == rows["spong"][2:]
    code, out, err = run(capsys, "realaigym", "leaderboard", "--version", "v1", "--design",
                         str(path))  # fmt: skip
    assert code == 2 and err.count("\n") == 1 and "v1 plant" in err
