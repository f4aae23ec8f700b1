"""``acrobot reproduce --only KEY --update``: recompute a few sections into an existing report.

What it is for: a changed input of one section (a committed design file read by the
RealAIGym section, say) without recomputing the others. What must hold: the recomputed
sections are exactly what a run of them alone computes, every other section is kept as it
was (text and wall time), the stamp is the same, and a report that is not current (other
engine, configuration or plant) or lacks a section is refused before any work, in one line.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from acrobot import AcrobotParams
from acrobot.cli import main
from acrobot.paper import REPORT_NAME, ReproConfig
from acrobot.paper.report import (
    ORDER,
    STAMP_PREFIX,
    STAMP_SUFFIX,
    read_sections,
    render,
    reproduce,
    stale_reasons,
)
from acrobot.paper.section import Section

QUICK = ReproConfig.quick_run()
KEYS = ["fig3", "fig4"]  # two cheap sections (a second each on the quick configuration)


@pytest.fixture()
def report(tmp_path) -> Path:
    out = tmp_path / "r"
    reproduce(out, config=QUICK, only=KEYS)
    return out / REPORT_NAME


def _doctor(report: Path, key_index: int, note: str) -> str:
    """Append ``note`` to one section's body by hand; the report text as written."""
    text = report.read_text(encoding="utf-8")
    titles, bodies, _ = read_sections(text)
    i = text.index(bodies[key_index], text.index(f"## {key_index + 1}. {titles[key_index]}"))
    text = text[: i + len(bodies[key_index])] + note + text[i + len(bodies[key_index]) :]
    report.write_text(text, encoding="utf-8")
    return text


def test_read_sections_inverts_render():
    secs = [Section(key="a", title="One", markdown="x\n\n| a | b |\n|---|---|\n| 1 | 2 |",
                    elapsed=1.5),
            Section(key="b", title="Two: … or velocity", markdown="## not a section\ny\n",
                    elapsed=0.04)]  # fmt: skip
    text = render(QUICK, AcrobotParams.paper(), secs, 2.25)
    titles, bodies, times = read_sections(text)
    assert titles == ["One", "Two: … or velocity"]
    assert bodies == [s.markdown for s in secs]
    assert times == [1.5, 0.0, 2.2]  # as printed, one decimal (2.25 rounds to even)


def test_update_replaces_the_named_section_and_keeps_the_others(report, capsys):
    before = report.read_text(encoding="utf-8")
    _doctor(report, 0, "\n\nHAND-EDITED FIG3")
    doctored = _doctor(report, 1, "\n\nHAND-EDITED FIG4")
    code = main(["reproduce", "--quick", "--out", str(report.parent), "--quiet", "--only", "fig3",
                 "--update"])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    after = report.read_text(encoding="utf-8")
    assert after.splitlines()[0] == before.splitlines()[0]  # the same stamp
    assert stale_reasons(report, QUICK, order=[s for s in ORDER if s.key in KEYS]) == []
    _, b_before, t_before = read_sections(before)
    _, b_doct, t_doct = read_sections(doctored)
    _, b_after, t_after = read_sections(after)
    assert b_after[0] == b_before[0] and "HAND-EDITED FIG3" not in after  # recomputed
    assert b_after[1] == b_doct[1] and "HAND-EDITED FIG4" in after  # kept as it was
    assert t_after[1] == t_doct[1]  # the kept section's wall time
    assert t_after[2] == pytest.approx(t_doct[2] + t_after[0] - t_doct[0], abs=0.11)


def test_update_is_refused_before_any_work(report, tmp_path, capsys):
    out = str(report.parent)
    cases = [
        (["--only", "fig3", "--update"], "stale"),  # the full configuration, not the quick
        (["--quick", "--only", "fig2", "--update"], "no section fig2"),
        (["--quick", "--update"], "--update needs --only"),
        (["--quick", "--only", "fig3", "--update", "--out", str(tmp_path / "none")],
         "there is no report"),
    ]  # fmt: skip
    text = report.read_text(encoding="utf-8")
    for args, what in cases:
        code = main(["reproduce", "--quiet", "--out", out, *args])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and what in err, (args, err)
        assert report.read_text(encoding="utf-8") == text  # untouched
    stamp = json.loads(text.splitlines()[0][len(STAMP_PREFIX) : -len(STAMP_SUFFIX)])
    stamp["engine"] = "0" * 64  # another engine
    report.write_text(STAMP_PREFIX + json.dumps(stamp) + STAMP_SUFFIX + "\n" +
                      text.split("\n", 1)[1], encoding="utf-8")  # fmt: skip
    code = main(["reproduce", "--quiet", "--quick", "--out", out, "--only", "fig3", "--update"])
    err = capsys.readouterr().err
    assert code == 2 and "stale" in err and "engine" in err
