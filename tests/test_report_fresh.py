"""The committed reports are what ``acrobot reproduce`` computes now (cheap: reads files, hashes
sources, computes nothing).

Each report starts with a stamp (:func:`acrobot.paper.report.stamp`): both engine digests,
the configuration, the plant and the section keys. A report is stale when any of them differs
from the code's: the engine digests from :func:`~acrobot.analysis.basin.engine_digest`, the
configuration from the full run's default, the sections from :data:`acrobot.paper.ORDER`.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import pytest

from acrobot import AcrobotParams
from acrobot.paper import ORDER, REPORT_NAME, ReproConfig, Section
from acrobot.paper.report import STAMP_PREFIX, read_stamp, render, stale_reasons

REPORTS = Path(__file__).resolve().parents[1] / "docs" / "reproduction"
COMMITTED = sorted(REPORTS.rglob(REPORT_NAME))


@pytest.mark.parametrize("report", COMMITTED, ids=[str(p.relative_to(REPORTS)) for p in COMMITTED])
def test_committed_report_is_current(report):
    reasons = stale_reasons(report)
    if read_stamp(report) is None:
        # written before reports were stamped: stale by construction (the lead regenerates
        # them with `acrobot reproduce`); a stamped report must match below
        pytest.xfail(reasons[0])
    reasons += body_contradictions(report)
    assert reasons == [], (
        "\n".join(reasons) + "\nregenerate: acrobot reproduce --out " + str(report.parent)
    )


def body_contradictions(report: Path) -> list[str]:
    """Where the body of a stamped report disagrees with its stamp's section list: it must
    hold one numbered section (``## i. title``) and one line of contents (``i. [title]``)
    per key of the stamp, numbered 1 to n in order (a section cut out of the body by hand
    leaves the stamp as it was)."""
    text = report.read_text(encoding="utf-8")
    n = len(read_stamp(report)["sections"])
    want = list(range(1, n + 1))
    out = []
    headings = [int(i) for i in re.findall(r"^## (\d+)\. ", text, flags=re.MULTILINE)]
    contents = [int(i) for i in re.findall(r"^(\d+)\. \[", text, flags=re.MULTILINE)]
    if headings != want:
        out.append(f"{report}: body: sections numbered {headings}, the stamp has {n}")
    if contents != want:
        out.append(f"{report}: body: contents numbered {contents}, the stamp has {n}")
    return out


def test_there_is_a_committed_full_report():
    assert REPORTS / REPORT_NAME in COMMITTED


# ------------------------------------------------------------------- the test of the test
def _fresh_report(tmp_path: Path, cfg: ReproConfig | None = None, keys=None) -> Path:
    """A report as :func:`reproduce` renders it, of empty sections (nothing computed)."""
    cfg = ReproConfig.full() if cfg is None else cfg
    keys = [s.key for s in ORDER] if keys is None else keys
    sections = [Section(k, f"Section {k}", "(body)", elapsed=0.0) for k in keys]
    path = tmp_path / REPORT_NAME
    path.write_text(render(cfg, AcrobotParams.paper(), sections, 0.0), encoding="utf-8")
    return path


def _doctor(path: Path, **changes) -> None:
    lines = path.read_text(encoding="utf-8").split("\n")
    found = read_stamp(path)
    found.update(changes)
    lines[0] = STAMP_PREFIX + json.dumps(found, ensure_ascii=False) + " -->"
    path.write_text("\n".join(lines), encoding="utf-8")


def test_a_report_just_rendered_is_current(tmp_path):
    report = _fresh_report(tmp_path)
    assert report.read_text(encoding="utf-8").splitlines()[1].startswith("# Reproduction")
    assert stale_reasons(report) == []
    assert body_contradictions(report) == []


def _cut_section(path: Path, i: int) -> None:
    """Remove section ``i`` (its heading to the next ``## ``) from the body of ``path``."""
    text = path.read_text(encoding="utf-8")
    start = re.search(rf"^## {i}\. ", text, flags=re.MULTILINE).start()
    end = text.index("\n## ", start + 1) + 1
    path.write_text(text[:start] + text[end:], encoding="utf-8")


def test_a_report_with_a_section_cut_from_its_body_contradicts_its_stamp(tmp_path):
    report = _fresh_report(tmp_path)
    _cut_section(report, 3)
    assert stale_reasons(report) == []  # the stamp alone does not see it ...
    (reason,) = body_contradictions(report)  # ... the body check does
    assert "body: sections numbered [1, 2, 4," in reason


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        ({"engine": "6d7d1bd41ce54801"}, "engine sources (exact kernel)"),
        ({"engine_fast": "0" * 64}, "engine sources (SIMD kernel)"),
        ({"plant": {**AcrobotParams.paper().to_dict(), "mp": 7.5}}, "plant"),
    ],
)
def test_a_doctored_stamp_is_stale(tmp_path, change, reason):
    report = _fresh_report(tmp_path)
    _doctor(report, **change)
    reasons = stale_reasons(report)
    assert len(reasons) == 1 and f": {reason}: " in reasons[0], reasons


def test_a_report_of_another_configuration_is_stale(tmp_path):
    quick = _fresh_report(tmp_path, ReproConfig.quick_run())
    assert any("configuration: settings" in r and "rest_n" in r for r in stale_reasons(quick))
    tmp2 = tmp_path / "other"
    tmp2.mkdir()
    one = _fresh_report(tmp2, dataclasses.replace(ReproConfig.full(), upright_random=1000))
    assert stale_reasons(one) == [f"{one}: configuration: settings upright_random differ"]


def test_a_report_missing_a_section_or_in_another_order_is_stale(tmp_path):
    keys = [s.key for s in ORDER]
    report = _fresh_report(tmp_path, keys=[k for k in keys if k not in ("upright", "realaigym")])
    (reason,) = stale_reasons(report)
    assert "sections: missing ['upright', 'realaigym']" in reason
    swapped = [keys[1], keys[0], *keys[2:]]
    tmp2 = tmp_path / "swapped"
    tmp2.mkdir()
    assert stale_reasons(_fresh_report(tmp2, keys=swapped)) == [
        f"{tmp2 / REPORT_NAME}: sections: order"
    ]


def test_a_report_without_a_stamp_is_stale(tmp_path):
    report = tmp_path / REPORT_NAME
    report.write_text("# Reproduction\n\nengine sources sha256 `6d7d1bd41ce54801`\n")
    (reason,) = stale_reasons(report)
    assert "no stamp" in reason


@pytest.mark.parametrize("doctoring", ["engine", "config", "sections", "body"])
def test_a_doctored_copy_of_a_committed_report_is_stale(tmp_path, doctoring):
    """On the committed full report itself: a copy with another engine digest, another
    configuration, a section missing from its stamp or cut from its body fails the check
    :func:`test_committed_report_is_current` makes."""
    src = REPORTS / REPORT_NAME
    copy = tmp_path / REPORT_NAME
    copy.write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
    found = read_stamp(copy)
    if found is None:  # an unstamped one is stale already
        assert stale_reasons(copy)
        return
    assert stale_reasons(copy) == stale_reasons(src)
    if doctoring == "engine":
        _doctor(copy, engine="doctored")
        expected = "engine sources (exact kernel)"
    elif doctoring == "config":
        _doctor(copy, config={**found["config"], "rest_n": found["config"]["rest_n"] + 1})
        expected = "configuration: settings rest_n differ"
    elif doctoring == "sections":
        _doctor(copy, sections=found["sections"][:-1])
        expected = f"sections: missing ['{found['sections'][-1]}']"
    else:
        _cut_section(copy, 2)
        expected = "body: sections numbered [1, 3,"
    reasons = stale_reasons(copy) + body_contradictions(copy)
    assert any(expected in r for r in reasons), reasons
