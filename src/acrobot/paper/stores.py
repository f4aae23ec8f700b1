"""Where the report keeps its resumable stores (basin maps, tuning studies) under ``DIR/stores``.

Each store is named by its label and the hash of its configuration; a store of the same label
and another hash is stale and removed, so a rerun resumes exactly the runs whose configuration
is unchanged. Only the report (and the CLI) write files; these functions choose the paths.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["basin_store", "tune_storage"]


def basin_store(stores: Path | None, label: str) -> Callable[[str], Path | None] | None:
    """The ``config_hash -> stores/<label>-<hash>.zarr`` chooser of a basin map (None: none).

    Stores of the same label and another hash are removed when a path is chosen.
    """
    if stores is None:
        return None

    def choose(config_hash: str) -> Path:
        stores.mkdir(parents=True, exist_ok=True)
        path = stores / f"{label}-{config_hash[:12]}.zarr"
        for old in stores.glob(f"{label}-*.zarr"):
            if old != path and old.is_dir() and len(old.name) == len(path.name):
                shutil.rmtree(old, ignore_errors=True)
        return path

    return choose


def tune_storage(stores: Path | None, variant: str, key: list[Any]) -> str | None:
    """Optuna storage URL ``sqlite:///stores/tune-<variant>-<hash>.db`` of a study (None: none).

    ``key`` is every input of the study (JSON-serialisable); studies of the same variant and
    another hash are removed.
    """
    if stores is None:
        return None
    stores.mkdir(parents=True, exist_ok=True)
    h = hashlib.sha256(json.dumps(key).encode()).hexdigest()[:12]
    for old in stores.glob(f"tune-{variant}-*.db"):
        if old.name != f"tune-{variant}-{h}.db":
            old.unlink(missing_ok=True)
    return f"sqlite:///{(stores / f'tune-{variant}-{h}.db').resolve()}"
