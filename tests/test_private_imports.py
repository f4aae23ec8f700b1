"""The package's modules use one another through public names: at most a few private
(underscored) names are imported across packages (``from acrobot.x import _name`` in a module
of another package than ``acrobot.x``'s), and no former-home shim remains."""

from __future__ import annotations

import ast
from pathlib import Path

import acrobot

ROOT = Path(acrobot.__file__).parent
#: The most private names one package may import from another (issue 18: at most 10).
LIMIT = 10


def _package(module: str, path: Path) -> str:
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


def _is_package(module: str) -> bool:
    return ROOT.parent.joinpath(*module.split(".")).is_dir()


def private_imports() -> list[tuple[str, str, str]]:
    """``(importing module, imported module, name)`` of every private name imported across
    packages in ``src/acrobot`` (lazy imports inside functions included)."""
    hits = []
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        pkg = _package(module, path)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            owner = target if _is_package(target) else target.rpartition(".")[0]
            for alias in node.names:
                private = alias.name.startswith("_") and not alias.name.startswith("__")
                if private and owner != pkg:
                    hits.append((module, target, alias.name))
    return hits


def test_few_private_names_cross_packages():
    hits = private_imports()
    listing = "\n".join(f"{m}: from {t} import {n}" for m, t, n in hits)
    assert len(hits) <= LIMIT, f"{len(hits)} private names imported across packages:\n{listing}"


def test_no_former_home_shims():
    assert not (ROOT / "batch" / "kernels.py").exists()
    assert not (ROOT / "batch" / "simd_perturbed.py").exists()
