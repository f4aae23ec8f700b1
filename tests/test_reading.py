"""The reading of the paper ships with the repository, and nothing refers outside it.

``docs/reading.md`` is the project's own reading of the paper; code, tests, README and the
reproduction report cite it ("defect N"). These tests read the tracked files with
``git grep`` (skipped outside a git checkout, e.g. from an sdist).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
READING = ROOT / "docs" / "reading.md"

pytestmark = pytest.mark.skipif(
    shutil.which("git") is None or not (ROOT / ".git").exists(),
    reason="needs a git checkout of the project",
)

# References to files outside the repository: the steering repository's notes, or any path
# that climbs out of the repository.
# the steering folder's name is assembled, so that this test is not itself a reference to it
_S = "sha" + "red"
_OUTSIDE = rf"{_S}/paper|CONTROLLER\.md|\.\./{_S}|/work/{_S}"


def _git_grep(pattern: str) -> list[str]:
    """Lines ``path:line:text`` of tracked files matching the extended regex ``pattern``."""
    out = subprocess.run(
        ["git", "grep", "-n", "-I", "-E", pattern, "--", ".", ":!tests/test_reading.py"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode in (0, 1), out.stderr  # 1: no match
    return out.stdout.splitlines()


def test_nothing_refers_to_files_outside_the_repository():
    hits = _git_grep(_OUTSIDE)
    assert hits == [], "references outside the repository:\n" + "\n".join(hits)


def test_every_cited_defect_is_numbered_and_anchored_in_the_reading():
    text = READING.read_text(encoding="utf-8")
    anchored = {int(n) for n in re.findall(r'<a id="defect-(\d+)"></a>', text)}
    defects = text.split("## Defects of the paper", 1)[1]
    listed = [int(n) for n in re.findall(r"^(\d+)\. \*\*", defects, flags=re.MULTILINE)]
    # Numbered 1, 2, ... without gaps, each with its stable anchor.
    assert listed == list(range(1, len(listed) + 1))
    assert anchored == set(listed)
    assert len(listed) >= 7  # the original list of seven is kept
    cited = set()
    for line in _git_grep(r"[Dd]efects? [0-9]+"):
        cited.update(int(n) for n in re.findall(r"[Dd]efects? (\d+)", line))
    assert cited, "the code cites defects by number"
    assert cited <= anchored, f"cited but not in docs/reading.md: {sorted(cited - anchored)}"


def test_every_equation_group_of_the_reading_is_present():
    text = READING.read_text(encoding="utf-8")
    for tag in ("(1)", "(6)", "(10)", "(17)", "(18)", "(21)", "(25)", "(26)", "(27)", "(47)"):
        assert tag in text, tag
    for name in ("literal", "consistent"):
        assert f"**`{name}`**" in text
