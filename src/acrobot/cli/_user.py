"""``--controller module:function``: a user's numba torque law on the command line.

The one hook of :class:`acrobot.controllers.Compiled` in the CLI, kept apart from the shared
option groups of :mod:`._common` so that it plugs into whichever parser builds
``--controller``: :func:`controller_choice` is the option's ``type`` (a registry name, or
``module:function``), :func:`add_controller_data` adds ``--controller-data v1,v2,...``, and
:func:`user_controller` returns the :class:`~acrobot.controllers.Compiled` (None for a
registry name), checked before any work: an unimportable module, a missing function, one
that is not ``@numba.njit`` or does not compile for the signature, and one that reads past
its ``--controller-data`` (a probe call of a bounds-checked twin, :func:`probe_data`) is one
line, exit 2 (:class:`~acrobot.controllers.ControllerError` is a ``ValueError``).

A module in the current directory is imported as ``python -m`` would (the current directory
first on the search path) when it is not found otherwise.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..controllers.compiled import SIGNATURE_TEXT, Compiled, ControllerError, resolve

__all__ = [
    "controller_choice",
    "add_controller_data",
    "user_controller",
    "is_reference",
    "probe_data",
]

#: States at which :func:`probe_data` calls the function: upright, hanging, a generic one
#: (θp, θa [rad], θ̇p, θ̇a [rad/s]).
PROBE_STATES = ((0.0, 0.0, 0.0, 0.0), (np.pi, 0.0, 0.0, 0.0), (0.3, -0.5, 1.0, -2.0))


def is_reference(name: str) -> bool:
    """Whether a ``--controller`` value names a user function (``module:function``)."""
    return ":" in name


def controller_choice(choices: Sequence[str]):
    """Argument type of ``--controller``: one of ``choices`` or ``module:function``."""

    def parse(text: str) -> str:
        if text in choices or is_reference(text):
            return text
        raise argparse.ArgumentTypeError(
            f"invalid choice: {text!r} (choose from {', '.join(choices)}, or module:function "
            "for your own @numba.njit controller)"
        )

    parse.__name__ = "controller"
    return parse


def _numbers(text: str) -> tuple[float, ...]:
    """Argument type of ``--controller-data``: ``v1,v2,...`` (may be empty)."""
    if not text.strip():
        return ()
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers v1,v2,... got {text!r}") from None


def add_controller_data(group: Any) -> None:
    """Add ``--controller-data v1,v2,...`` (the ``data`` of a ``module:function``)."""
    group.add_argument(
        "--controller-data",
        type=_numbers,
        metavar="V1,V2,...",
        help=f"data vector of --controller module:function, a @numba.njit function "
        f"{SIGNATURE_TEXT}",
    )


def user_controller(args: argparse.Namespace) -> Compiled | None:
    """The :class:`~acrobot.controllers.Compiled` of ``--controller module:function`` and
    ``--controller-data``; None for a registry name.

    Raises
    ------
    ControllerError
        Bad reference or function; ``--controller-data`` without a ``module:function``.
    """
    name = args.controller
    data = getattr(args, "controller_data", None)
    if not is_reference(name):
        if data is not None:
            raise ControllerError(f"--controller-data applies to --controller module:function, "
                                  f"not {name}")  # fmt: skip
        return None
    _importable_from_cwd(name.partition(":")[0])
    fn = resolve(name)
    ctrl = Compiled(fn, () if data is None else data, name=name)  # type: ignore[arg-type]
    probe_data(ctrl)
    return ctrl


def _importable_from_cwd(module: str) -> None:
    """Put the current directory first on ``sys.path`` (as ``python -m`` does) if ``module``
    is not found otherwise but is there."""
    top = module.split(".")[0]
    try:
        found = importlib.util.find_spec(top) is not None
    except (ImportError, ValueError):
        found = False
    cwd = os.getcwd()
    if not found and cwd not in sys.path:
        here = os.path.join(cwd, top)
        if os.path.exists(here + ".py") or os.path.isdir(here):
            sys.path.insert(0, cwd)


def probe_data(ctrl: Compiled) -> None:
    """Call a bounds-checked twin of ``ctrl``'s function at :data:`PROBE_STATES` with its
    data: an index past the end of the data (numba does not check indices unless asked)
    becomes a :class:`~acrobot.controllers.ControllerError` naming the data's length.

    A function whose twin cannot be compiled (e.g. it calls other jitted functions in ways
    numba cannot recompile) is not probed.
    """
    import numba

    py = getattr(ctrl.function, "py_func", None)
    if py is None:
        return
    try:
        twin = numba.njit(boundscheck=True)(py)
        data = np.array(ctrl.data, dtype=np.float64)
        for x in PROBE_STATES:
            twin(data, 0.0, *x)
    except IndexError:
        raise ControllerError(
            f"controller {ctrl.name!r} reads past its data ({data.size} value"
            f"{'' if data.size == 1 else 's'} from --controller-data): give it the values "
            "the function reads, --controller-data V1,V2,..."
        ) from None
    except Exception:  # noqa: BLE001 - a twin numba cannot build, or the law's own error
        return  # its own errors are reported by the run, with the time and state
