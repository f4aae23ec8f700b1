"""One-line notices the package gives while it works: numba compiling its kernels.

The batch kernels are compiled by numba on their first call on a machine (and after an edit
of their sources), then loaded from the cache beside the sources: the first ``simulate_many``
with ``precision="fast"`` takes about 30 s, the exact kernel about 5 s, silently otherwise.
:func:`install` registers a numba event listener that gives one line when the first function
of the package is compiled in a process, rather than loaded from the cache (later compiles in
the same process stay silent): to the ``acrobot`` logger (WARNING) when logging is
configured, else to stderr at a terminal or in a Jupyter kernel (off a terminal, as progress
bars, nothing).
"""

from __future__ import annotations

import logging
from typing import Any

__all__ = ["COMPILE_NOTICE", "install"]

#: The line logged when the package's kernels are compiled for the first time in a process.
COMPILE_NOTICE = (
    "acrobot: compiling numba kernels (first use on this machine or after an update: up to "
    "a minute; cached for later runs)"
)

_state = {"installed": False, "said": False}


def _listener() -> Any:
    from numba.core import event

    class _FirstCompile(event.Listener):
        def on_start(self, ev: Any) -> None:
            if _state["said"]:
                return
            disp = (ev.data or {}).get("dispatcher")
            module = getattr(getattr(disp, "py_func", None), "__module__", "") or ""
            if module.startswith("acrobot."):
                _state["said"] = True
                _say()

        def on_end(self, ev: Any) -> None:
            pass

    return _FirstCompile()


def _say() -> None:
    """The notice: to the ``acrobot`` logger when the application configured logging, else
    to stderr when someone is watching it (a terminal, a Jupyter kernel); off a terminal
    (a pipe, a log file, a test's subprocess) it stays silent, as progress bars do."""
    import sys

    log = logging.getLogger("acrobot")
    if log.hasHandlers():
        log.warning(COMPILE_NOTICE)
    elif sys.stderr is not None and (sys.stderr.isatty() or "ipykernel" in sys.modules):
        print(COMPILE_NOTICE, file=sys.stderr, flush=True)


def install() -> None:
    """Register the compile notice (once per process; without numba, nothing)."""
    if _state["installed"]:
        return
    _state["installed"] = True
    try:
        from numba.core import event
    except ImportError:  # pragma: no cover - numba is a dependency
        return
    event.register("numba:compile", _listener())


install()  # on import of the package (acrobot/__init__.py imports this module first)
