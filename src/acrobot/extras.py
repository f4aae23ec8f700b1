"""Optional dependencies: one exception and one import helper for every extra of the package.

The extras of ``pyproject.toml`` (``tune``: Optuna; ``mujoco``; ``drake``; ``gym``:
Gymnasium; ``browser``: Playwright; ``notebooks``) are imported where they are used, through
:func:`require`, which raises :class:`MissingExtra` with a one-line message naming the extra
to install. The command line reports it as its one error line.
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["MissingExtra", "require"]


class MissingExtra(ImportError):
    """An optional dependency is missing.

    Parameters
    ----------
    module : str
        The module that failed to import (e.g. ``"optuna"``).
    extra : str
        The package's extra that installs it (``pip install 'acrobot[extra]'``).
    needed_for : str
        What needs it, for the message (e.g. ``"the gain search"``).
    """

    def __init__(self, module: str, extra: str, needed_for: str) -> None:
        super().__init__(f"{needed_for} needs {module}: pip install 'acrobot[{extra}]'")
        self.name = module
        self.extra = extra


def require(module: str, extra: str, needed_for: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingExtra` naming ``extra``."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtra(module, extra, needed_for) from None
