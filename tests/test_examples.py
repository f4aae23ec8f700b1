"""The notebooks of ``examples/`` run from top to bottom, and are stored without outputs.

Each is executed with :mod:`nbclient` in a fresh kernel (the ``notebooks`` extra), from a
temporary directory, on the small settings it is written with (each well under a minute on
two cores); a cell that raises fails the test with the cell's error, and each cell that draws
must show its figure (an ``image/png`` output). Where the documentation site was built first
(``.ci/run`` builds it before the tests), the notebooks it executed are read from its cache
(myst-nb's, ``docs/_build/.jupyter_cache``) instead of being executed twice, provided the
cached run has this notebook's code and is newer than every source of the package imported
here (``ACROBOT_EXECUTE_NOTEBOOKS=1`` executes them anyway). Skipped, with the reason, where
nbclient or a Python kernel is missing.
"""

from __future__ import annotations

import datetime
import json
import os
import re
import sys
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


#: The cache of the notebooks the documentation build executed (docs/conf.py).
DOCS_CACHE = ROOT / "docs" / "_build" / ".jupyter_cache"


def _newest_source() -> float:
    """The modification time of the newest source file of the package imported here."""
    import acrobot

    package = Path(acrobot.__file__).parent
    return max(f.stat().st_mtime for f in package.rglob("*.py"))


def from_docs_build(nb, path: Path):
    """``nb`` (read from ``path``) with the outputs of the documentation build's run of it,
    or None where that cache is missing, has no run of this code, or has one older than the
    package's sources or than the notebook's file."""
    if os.environ.get("ACROBOT_EXECUTE_NOTEBOOKS") or not (DOCS_CACHE / "global.db").exists():
        return None
    try:
        from jupyter_cache import get_cache
    except ImportError:
        return None
    cache = get_cache(str(DOCS_CACHE))
    try:
        record = cache.match_cache_notebook(nb)
    except KeyError:
        return None
    created = record.created
    if created.tzinfo is None:  # stored as UTC without a zone
        created = created.replace(tzinfo=datetime.UTC)
    if created.timestamp() <= max(_newest_source(), path.stat().st_mtime):
        return None
    return cache.merge_match_into_notebook(nb)[1]


def execute(path: Path, cwd: Path):
    """The notebook at ``path``, executed: read from the documentation build's cache
    (:func:`from_docs_build`) or run here in a fresh kernel from ``cwd``."""
    why = "not installed (pip install '.[notebooks]')"
    nbformat = pytest.importorskip("nbformat", reason=f"nbformat {why}")
    nb = nbformat.read(path, as_version=4)
    cached = from_docs_build(nb, path)
    if cached is not None:
        return cached
    nbclient = pytest.importorskip("nbclient", reason=f"nbclient {why}")
    if "03_" in path.name:
        pytest.importorskip("optuna", reason="the tuning notebook needs the 'tune' extra")
    try:
        from jupyter_client.kernelspec import NoSuchKernel, find_kernel_specs
    except ImportError:
        pytest.skip("jupyter_client missing (pip install '.[notebooks]')")
    if "python3" not in find_kernel_specs():
        pytest.skip("no python3 Jupyter kernel (pip install ipykernel)")
    # a guard against a hung cell, not a speed bound (under a minute each on a quiet machine;
    # the search and the map of 03 took 5 min each at load 12 on 2 cores)
    client = nbclient.NotebookClient(nb, timeout=1200, kernel_name="python3",
                                     resources={"metadata": {"path": str(cwd)}})  # fmt: skip
    try:
        client.execute(env=dict(os.environ, MPLBACKEND="Agg"))
    except NoSuchKernel as e:  # pragma: no cover - found above
        pytest.skip(f"no kernel: {e}")
    return nb


def draws(cell) -> bool:
    """Whether a code cell draws a figure: it calls one of the package's ``plot_*`` helpers,
    or an output of it is a figure's text (``<Figure size ...>``)."""
    calls = re.search(r"\bplot_\w+\(", cell.source) is not None
    shown = any(
        o.get("data", {}).get("text/plain", "").startswith("<Figure size") for o in cell.outputs
    )
    return calls or shown


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_and_shows_each_figure(path, tmp_path):
    nb = execute(path, tmp_path)
    executed = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count is not None for c in executed)
    errors = [o for c in executed for o in c.outputs if o.output_type == "error"]
    assert errors == []
    # each cell that draws shows its figure as an image: the figures are built outside
    # pyplot, and without the inline formatter a cell shows only "<Figure size ...>"
    drawing = [c for c in executed if draws(c)]
    assert drawing, "a notebook without a figure"
    for c in drawing:
        images = [o for o in c.outputs if "image/png" in o.get("data", {})]
        assert images, f"no image/png output in the cell: {c.source[:120]!r}"


def test_a_run_of_the_docs_build_is_reused_only_while_it_is_newer_than_the_sources(
    tmp_path, monkeypatch
):
    """The reuse of :func:`from_docs_build`, on a cache made here (nothing executed): the
    cached outputs come back for the same code, and nothing once a source is newer than
    the run, or once the code differs."""
    nbformat = pytest.importorskip("nbformat", reason="nbformat not installed")
    jupyter_cache = pytest.importorskip("jupyter_cache", reason="jupyter-cache not installed")
    from jupyter_cache.base import CacheBundleIn

    path = NOTEBOOKS[0]
    ran = nbformat.read(path, as_version=4)
    for i, c in enumerate(c for c in ran.cells if c.cell_type == "code"):
        c.execution_count = i + 1
        c.outputs = [nbformat.v4.new_output("display_data", data={"image/png": "iVBORw0K"})]
    cache = jupyter_cache.get_cache(str(tmp_path / "cache"))
    cache.cache_notebook_bundle(CacheBundleIn(ran, str(path)), check_validity=False)
    here = sys.modules[__name__]
    monkeypatch.setattr(here, "DOCS_CACHE", tmp_path / "cache")
    monkeypatch.delenv("ACROBOT_EXECUTE_NOTEBOOKS", raising=False)
    monkeypatch.setattr(here, "_newest_source", lambda: 0.0)  # the run is newer than the
    # sources (and than the notebook's file, checked out before this test began)
    fresh = nbformat.read(path, as_version=4)
    got = from_docs_build(fresh, path)
    assert got is not None
    code = [c for c in got.cells if c.cell_type == "code"]
    assert [c.outputs for c in code] == [c.outputs for c in ran.cells if c.cell_type == "code"]
    monkeypatch.setattr(here, "_newest_source", lambda: 4.0e9)  # a source edited since
    assert from_docs_build(nbformat.read(path, as_version=4), path) is None
    monkeypatch.setattr(here, "_newest_source", lambda: 0.0)
    changed = nbformat.read(path, as_version=4)
    next(c for c in changed.cells if c.cell_type == "code").source += "\n1 + 1"
    assert from_docs_build(changed, path) is None
