"""The notebooks of ``examples/`` run from top to bottom, and are stored without outputs.

Each is executed with :mod:`nbclient` in a fresh kernel (the ``notebooks`` extra), from a
temporary directory, on the small settings it is written with (each well under a minute on
two cores); a cell that raises fails the test with the cell's error, and a cell that draws
must show its figure (an ``image/png`` output). Skipped, with the reason,
where nbclient or a Python kernel is missing.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "examples").glob("*.ipynb"))


def test_there_are_three_notebooks_linked_from_the_readme():
    names = [p.name for p in NOTEBOOKS]
    assert len(names) == 3, names
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for name in names:
        assert f"examples/{name}" in readme, f"README does not link {name}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_stored_without_outputs(path):
    nb = json.loads(path.read_text(encoding="utf-8"))
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code, "a notebook with no code"
    for c in code:
        assert c.get("outputs") == [] and c.get("execution_count") is None, c["source"][:80]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(path, tmp_path, monkeypatch):
    why = "not installed (pip install '.[notebooks]')"
    nbformat = pytest.importorskip("nbformat", reason=f"nbformat {why}")
    nbclient = pytest.importorskip("nbclient", reason=f"nbclient {why}")
    if "03_" in path.name:
        pytest.importorskip("optuna", reason="the tuning notebook needs the 'tune' extra")
    try:
        from jupyter_client.kernelspec import NoSuchKernel, find_kernel_specs
    except ImportError:
        pytest.skip("jupyter_client missing (pip install '.[notebooks]')")
    if "python3" not in find_kernel_specs():
        pytest.skip("no python3 Jupyter kernel (pip install ipykernel)")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(path, as_version=4)
    # a guard against a hung cell, not a speed bound (under a minute each on a quiet machine;
    # the search and the map of 03 took 5 min each at load 12 on 2 cores)
    client = nbclient.NotebookClient(nb, timeout=1200, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})  # fmt: skip
    try:
        client.execute(env=dict(os.environ))
    except NoSuchKernel as e:  # pragma: no cover - found above
        pytest.skip(f"no kernel: {e}")
    executed = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count is not None for c in executed)
    errors = [o for c in executed for o in c.outputs if o.output_type == "error"]
    assert errors == []
    # every cell that shows a figure shows it as an image: the figures are built outside
    # pyplot, and without the inline formatter a cell shows only "<Figure size ...>"
    shown = [
        o
        for c in executed
        for o in c.outputs
        if o.get("data", {}).get("text/plain", "").startswith("<Figure size")
    ]
    assert shown, "a notebook without a figure"
    assert all("image/png" in o["data"] for o in shown), [o["data"]["text/plain"] for o in shown]
