"""The planning report's verification tables are what their committed per-row outcomes say.

``docs/reproduction/planning/data/*.npz`` are written by ``bench/planning_front.py
--bundle`` (every row's outcome of one design on one set: converged, helicopter, elbow
range, settle time, peak torque, failure kind). Recomputing an hour-long sweep is not a CI
job; recomputing its table row from the committed outcomes is, and so is re-scoring each
design on its small design set (tests/test_designs_committed.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from acrobot.paper.upright_planning import planning_cells, planning_sets
from tests.test_readme_numbers import _cells

ROOT = Path(__file__).resolve().parents[1]

PLANNING = ROOT / "docs" / "reproduction" / "planning"
DATA = sorted((PLANNING / "data").glob("*.npz"))


def _rows() -> list[dict[str, str]]:
    """Every row of the report's tables that have a "set" column, split as the README's
    number tests split cells (:func:`tests.test_readme_numbers._cells`), pipes unescaped."""
    out = []
    head = None
    for line in PLANNING.joinpath("README.md").read_text(encoding="utf-8").splitlines():
        if not line.startswith("|"):
            head = None
            continue
        cells = [c.replace("\\|", "|") for c in _cells(line)]
        if head is None:
            head = cells
        elif "set" in head and not set(line) <= set("|-"):
            out.append(dict(zip(head, cells, strict=False)))
    return out


def test_there_are_committed_outcomes():
    assert DATA, f"no per-row outcomes in {PLANNING / 'data'}"


@pytest.mark.parametrize("path", DATA, ids=[p.stem for p in DATA])
def test_each_table_row_is_its_committed_outcomes(path):
    with np.load(path, allow_pickle=False) as z:
        out = {k: z[k] for k in z.files}
    n = len(out["converged"])
    label = str(out["set"])
    side = label.split("²")[0].split()[-1] if "²" in label else None
    assert n == (int(side) ** 2 if side else int(label.split()[0]))
    rows = [r for r in _rows() if r["set"].startswith(label)
            and r["limit [N m]"] == f"{float(out['limit']):g}"]  # fmt: skip
    assert len(rows) == 1, (label, rows)
    row = rows[0]
    # the file read as the report's section reads it: states rebuilt from the set's label
    (res,) = [r for r, m in planning_sets(str(out["design"])) if m["file"] == path.name]
    assert res.x0s.shape == (n, 4) and np.isfinite(res.x0s).all()
    cells = planning_cells(res)
    heads = ("converged", "converged, no helicopter", "elbow range median / p90 [°]",
             "settle median / p90 [s]", "peak |τa| [N m]", "failures")  # fmt: skip
    for head, cell in zip(heads, cells, strict=True):
        assert row[head] == cell, (path.name, head, row[head], cell)
    # the report says at which engine the outcomes were computed
    text = PLANNING.joinpath("README.md").read_text(encoding="utf-8")
    assert f"engine digest `{out['engine']}`" in text, str(out["engine"])
    # the torque bound is a hard constraint in every row
    assert np.nanmax(out["max_abs_torque"]) <= float(out["limit"]) + 1e-9
