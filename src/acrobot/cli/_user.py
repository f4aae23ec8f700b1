"""``--controller module:function``: a user's numba torque law on the command line.

The one hook of :class:`acrobot.controllers.Compiled` in the CLI, kept apart from the shared
option groups of :mod:`._common` so that it plugs into whichever parser builds
``--controller``: :func:`controller_choice` is the option's ``type`` (a registry name, or
``module:function``), :func:`add_controller_data` adds ``--controller-data v1,v2,...``, and
:func:`user_controller` returns the :class:`~acrobot.controllers.Compiled` (None for a
registry name), checked before any work: an unimportable module, a missing function, one
that is not ``@numba.njit`` or does not compile for the signature is one line, exit 2
(:class:`~acrobot.controllers.ControllerError` is a ``ValueError``).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from ..controllers.compiled import SIGNATURE_TEXT, Compiled, ControllerError, resolve

__all__ = ["controller_choice", "add_controller_data", "user_controller", "is_reference"]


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
    fn = resolve(name)
    return Compiled(fn, () if data is None else data, name=name)
