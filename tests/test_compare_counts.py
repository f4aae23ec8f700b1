"""Issue 13, defect 13: ``compare``'s table counted a row both as diverged and as
helicopter; the quick start's ``fig3.png`` was left untracked in the checkout."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from acrobot import LQR
from acrobot.analysis.compare import compare_controllers

ROOT = Path(__file__).parents[1]


def test_a_diverged_row_is_not_also_counted_as_helicopter(paper):
    rng = np.random.default_rng(1)
    x0s = np.column_stack([rng.uniform(-1.5, 1.5, (20, 2)), np.zeros((20, 2))])
    res = compare_controllers(paper, {"lqr": LQR(paper)}, x0s, 3.0)
    rows = res.rows["lqr"]
    both = rows["diverged"] & rows["helicopter"]
    assert both.any()  # the case of the defect: runaway rows sweep θa too
    (line,) = res.totals
    assert line["diverged"] == int(rows["diverged"].sum())
    assert line["helicopter"] == int((rows["helicopter"] & ~rows["diverged"]).sum())
    assert line["diverged"] + line["helicopter"] <= len(x0s)  # each row counted at most once
    assert "did not diverge" in res.to_markdown() or "helicopter" in res.to_markdown()


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_the_quick_start_figure_is_ignored_by_git():
    inside = subprocess.run(["git", "rev-parse", "--is-inside-work-tree"], cwd=ROOT,
                            capture_output=True, text=True)  # fmt: skip
    if inside.returncode != 0:
        pytest.skip("not a git checkout")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "acrobot simulate --plot fig3.png" in readme  # what the quick start writes
    for name in ("fig3.png", ".run.zarr.lock"):  # and a lock file a killed writer left
        assert subprocess.run(["git", "check-ignore", "-q", name], cwd=ROOT).returncode == 0
