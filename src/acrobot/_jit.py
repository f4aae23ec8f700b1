"""The one place that decides how scalar model functions are compiled.

The model, the CoM kinematics and the built-in controllers are written once, as scalar
functions of floats and a parameter array, and compiled with numba (``cache=True`` so a
second process loads them from disk). The same compiled functions serve the Python API,
the reference simulator and the batch kernels, so there is one source of each equation.

Cache freshness: numba's on-disk cache stamps a compiled function with its own source file
only, so after an edit of ``dynamics.py`` a kernel of another file loaded from the cache
would still run the old equations (seen with numba 0.68: a stale cache even segfaulted
after a core's return arity changed). Importing this module installs a cache locator that
stamps the cache entry of every function of this package with a digest of all the
package's files that hold compiled code (:func:`sources_digest`), so any such edit
recompiles everything once.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from numba import njit as _njit
from numba.core import caching as _caching

__all__ = ["jit", "sources_digest"]

_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))
_DIGEST: str | None = None


def sources_digest() -> str:
    """SHA-256 over the package's source files that contain compiled code (hex)."""
    global _DIGEST
    if _DIGEST is None:
        h = hashlib.sha256()
        for path in sorted(Path(_PACKAGE_DIR).rglob("*.py")):
            data = path.read_bytes()
            if b"jit" in data:
                h.update(str(path.relative_to(_PACKAGE_DIR)).encode())
                h.update(hashlib.sha256(data).digest())
        _DIGEST = h.hexdigest()
    return _DIGEST


# numba internals (stable since 0.49; CacheImpl was _CacheImpl before 0.60): if they move,
# the package falls back to numba's plain per-file stamps.
_IMPL = getattr(_caching, "CacheImpl", None) or getattr(_caching, "_CacheImpl", None)


class _PackageStampLocator(getattr(_caching, "_CacheLocator", object)):  # type: ignore[misc]  # numba internals, found at run time
    """numba's own locator for a file of this package, with :func:`sources_digest` added to
    its source stamp."""

    def __init__(self, inner) -> None:
        self._inner = inner

    def ensure_cache_path(self) -> None:
        self._inner.ensure_cache_path()

    def get_cache_path(self) -> str:
        return self._inner.get_cache_path()

    def get_disambiguator(self) -> str:
        return self._inner.get_disambiguator()

    def get_source_stamp(self):
        return (self._inner.get_source_stamp(), sources_digest())

    @classmethod
    def from_function(cls, py_func, py_file):
        if not os.path.abspath(py_file).startswith(_PACKAGE_DIR + os.sep):
            return None
        for other in _IMPL._locator_classes:
            if other is cls or other.__name__ == cls.__name__:
                continue
            inner = other.from_function(py_func, py_file)
            if inner is not None:
                return cls(inner)
        return None


if _IMPL is not None and not any(
    c.__name__ == _PackageStampLocator.__name__ for c in _IMPL._locator_classes
):
    _IMPL._locator_classes.insert(0, _PackageStampLocator)


def jit(func=None, *, inline: str = "never"):
    """Compile a scalar model function (``nopython``, cached, fastmath off: results must be
    bit-identical between the reference path and the batch kernels).

    ``@jit(inline="always")`` has numba paste the function into its callers before LLVM
    sees them: for a helper of a kernel's loop body that must not stand, as a call LLVM may
    not inline, between the loop and what LLVM hoists out of it (the controller's kind).
    """
    if func is None:
        return lambda f: jit(f, inline=inline)
    return _njit(cache=True, fastmath=False, error_model="numpy", inline=inline)(func)
