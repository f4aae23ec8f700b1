"""The parser and the argument types shared by the ``acrobot`` subcommands.

- :class:`Parser`: an :class:`argparse.ArgumentParser` whose usage errors are ONE line on
  stderr (``acrobot <cmd>: error: ... (see 'acrobot <cmd> -h')``), exit code 2, and that
  accepts negative numbers and number lists as option values, non-finite ones included
  (``--x0 -10,-35,0,0``, ``--x0 -inf,0,0,0`` reaches the number parser and is refused there).
- One parser for number lists, :func:`parse_numbers` (``,``-separated, spaces allowed,
  exponents, ``inf``/``nan`` recognised so that the message can say "must be finite"), and the
  argument types built on it: :func:`number_list`, :func:`float_list`,
  :func:`positive_float`, :func:`positive_int`, :func:`nonnegative_int`, :func:`grid_axis`
  (the one grid grammar), :func:`byte_size`, :func:`output_path`.
- :func:`one_line`, :func:`print_error`; :data:`EXIT_ERROR` (2), :data:`EXIT_INTERRUPTED`
  (130), :data:`EXIT_BROKEN_PIPE` (141).

The option groups built from these are in :mod:`acrobot.cli.options`; the checks that need
several options at once, the size bound and the atomic outputs in :mod:`acrobot.cli.validate`.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

__all__ = [
    "EXIT_ERROR",
    "EXIT_INTERRUPTED",
    "EXIT_BROKEN_PIPE",
    "GRID_RULE",
    "Parser",
    "parse_numbers",
    "number_list",
    "float_list",
    "positive_float",
    "nonnegative_float",
    "positive_int",
    "nonnegative_int",
    "grid_axis",
    "byte_size",
    "output_path",
    "output_dir",
    "check_writable_dir",
    "given",
    "one_line",
    "print_error",
]

#: Exit code for bad input, a failed run or an unwritable output (argparse's own code).
EXIT_ERROR = 2
#: Exit code after Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130
#: Exit code when stdout is closed by its reader (128 + SIGPIPE, as a shell reports it).
EXIT_BROKEN_PIPE = 141

#: The one grid grammar of every command, as stated in ``--help`` and docs/usage.md.
GRID_RULE = (
    "Grids are LO,HI,N: N evenly spaced points from LO to HI, both ends included "
    "(N = 1: the single point LO = HI). Angles in degrees, rates in deg/s."
)

# An option value that starts with "-" followed by a digit, ".digit", "inf" or "nan" is a
# value, not an option: "-10,-35,0,0", "-1e-3", "-.5", "-inf,0,0,0" (argparse's own pattern
# only knows "-3" and "-3.5"; "-inf" would give "expected one argument").
_NEGATIVE_VALUE = re.compile(r"^-\s*(\.?\d|inf|nan)", re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """ArgumentParser with one-line usage errors (exit 2) and negative-list values.

    Subparsers made from it with ``add_subparsers`` are of this class too. The parsed
    namespace records in ``_given`` the dests of the options the command line names
    (:func:`given`), so that a check can tell an option given from its default.
    """

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_VALUE

    def parse_known_args(self, args=None, namespace=None):  # noqa: D102 (argparse's)
        namespace, extras = super().parse_known_args(args, namespace)
        argv = sys.argv[1:] if args is None else list(args)
        given = set(getattr(namespace, "_given", ()))
        for token in argv:
            if token == "--":
                break
            action = self._option_string_actions.get(token.split("=", 1)[0])
            if action is not None and action.dest is not argparse.SUPPRESS:
                given.add(action.dest)
        namespace._given = frozenset(given)
        return namespace, extras

    def error(self, message: str) -> NoReturn:
        """Print one line ``<prog>: error: <message>`` on stderr and exit with code 2."""
        self.exit(EXIT_ERROR, f"{self.prog}: error: {one_line(message)} (see '{self.prog} -h')\n")


def given(args: argparse.Namespace, dest: str) -> bool:
    """Whether the command line named the option of ``dest`` (not just its default); for a
    namespace not made by :class:`Parser`, whether its value is not None."""
    recorded = getattr(args, "_given", None)
    if recorded is None:
        return getattr(args, dest, None) is not None
    return dest in recorded


def one_line(message: object) -> str:
    """``str(message)`` with every run of whitespace (newlines included) made one space."""
    text = " ".join(str(message).split())
    return text or type(message).__name__


def print_error(prog: str, message: object) -> None:
    """Print ``<prog>: error: <message>`` as one line on stderr."""
    print(f"{prog}: error: {one_line(message)}", file=sys.stderr)


# ------------------------------------------------------------------------ number lists
def parse_numbers(
    text: str, n: int | None = None, what: str = "numbers", *, finite: bool = True
) -> tuple[float, ...]:
    """The one parser of number lists on the command line.

    Parameters
    ----------
    text : str
        Comma-separated numbers; spaces around them are ignored; Python float syntax
        (``1e-3``, ``-.5``, ``inf``, ``-nan``).
    n : int, optional
        Required count; any count >= 1 if None.
    what : str
        Their names, for the message (e.g. ``"THP,THA,DTHP,DTHA"``).
    finite : bool
        Refuse ``inf`` and ``nan`` (default).

    Returns
    -------
    tuple of float

    Raises
    ------
    argparse.ArgumentTypeError
        A wrong count, an entry that is not a number, a non-finite entry.
    """
    parts = [s.strip() for s in str(text).split(",")]
    if n is not None and len(parts) != n:
        raise argparse.ArgumentTypeError(
            f"expected {n} comma-separated numbers ({what}), got {len(parts)} in {text!r}"
        )
    vals = []
    for s in parts:
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {s!r} in {text!r}") from None
        if finite and not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be finite, got {s!r} in {text!r}")
        vals.append(v)
    return tuple(vals)


def number_list(n: int, what: str) -> Callable[[str], tuple[float, ...]]:
    """Argument type: exactly ``n`` finite comma-separated numbers (:func:`parse_numbers`)."""

    def parse(text: str) -> tuple[float, ...]:
        return parse_numbers(text, n, what)

    parse.__name__ = f"{n} numbers"
    return parse


def float_list(text: str) -> tuple[float, ...]:
    """Argument type: one or more finite comma-separated numbers."""
    return parse_numbers(text, None, "comma-separated numbers")


def positive_float(text: str) -> float:
    """Argument type: a finite number > 0."""
    (v,) = parse_numbers(text, 1, "a positive number")
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return v


def nonnegative_float(text: str) -> float:
    """Argument type: a finite number >= 0."""
    (v,) = parse_numbers(text, 1, "a number >= 0")
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


def _int(text: str) -> int:
    try:
        return int(str(text).strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def positive_int(text: str) -> int:
    """Argument type: an integer > 0."""
    v = _int(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return v


def nonnegative_int(text: str) -> int:
    """Argument type: an integer >= 0 (seeds)."""
    v = _int(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


def grid_axis(*, count_optional: bool = False) -> Callable[[str], tuple]:
    """Argument type of the one grid grammar (:data:`GRID_RULE`): ``LO,HI,N``.

    ``N`` evenly spaced points from ``LO`` to ``HI``, both included; ``N = 1`` is the single
    point ``LO`` and needs ``HI = LO``; ``LO <= HI``.

    Parameters
    ----------
    count_optional : bool
        Also accept ``LO,HI`` (the count then comes from another option, ``N`` is None).

    Returns
    -------
    callable ``str -> (LO, HI, N)`` with ``N`` an int (or None), raising
    :class:`argparse.ArgumentTypeError`.
    """

    def parse(text: str) -> tuple[float, float, int | None]:
        k = len(str(text).split(","))
        if count_optional and k == 2:
            lo, hi = parse_numbers(text, 2, "LO,HI")
            n = None
        else:
            lo, hi, m = parse_numbers(text, 3, "LO,HI,N")
            if not float(m).is_integer() or m < 1:
                raise argparse.ArgumentTypeError(
                    f"N must be a positive integer, got {m:g} in {text!r}"
                )
            n = int(m)
        if not lo <= hi:
            raise argparse.ArgumentTypeError(f"LO must not exceed HI, got {lo:g},{hi:g}")
        if n == 1 and lo != hi:
            raise argparse.ArgumentTypeError(f"N = 1 is the single point LO = HI, got {text!r}")
        if n is not None and n > 1 and lo == hi:
            raise argparse.ArgumentTypeError(f"N = {n} points need LO < HI, got {text!r}")
        return lo, hi, n

    parse.__name__ = "LO,HI,N"
    return parse


_SIZE = re.compile(r"^\s*([0-9.eE+-]+)\s*([kKmMgGtT]?)i?[bB]?\s*$")
_UNIT = {"": 1, "k": 2**10, "m": 2**20, "g": 2**30, "t": 2**40}


def byte_size(text: str) -> int:
    """Argument type: a memory size, ``1.5G``, ``800M``, ``2GiB`` or a number of bytes."""
    m = _SIZE.match(str(text))
    try:
        v = float(m.group(1)) * _UNIT[m.group(2).lower()] if m else math.nan
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v >= 1):  # at least one byte: int() of 0.1 would be 0
        raise argparse.ArgumentTypeError(f"not a memory size: {text!r} (e.g. 1.5G, 800M)")
    return int(v)


def output_path(suffixes: Sequence[str]) -> Callable[[str], Path]:
    """Argument type: a file to write, checked before any work is done.

    The path must not be empty or a directory, its suffix must be one of ``suffixes`` (lower
    case, with the dot), its directory must exist and be writable.

    Returns
    -------
    callable ``str -> Path``, raising :class:`argparse.ArgumentTypeError`.
    """
    allowed = tuple(suffixes)

    def parse(text: str) -> Path:
        if not str(text).strip():
            raise argparse.ArgumentTypeError("an output path must not be empty")
        path = Path(text)
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text!r} is a directory")
        if path.suffix not in allowed:
            raise argparse.ArgumentTypeError(
                f"unknown output suffix {path.suffix or '(none)'!r} in {text!r} "
                f"(use {', '.join(allowed)})"
            )
        check_writable_dir(path.parent, text)
        if path.exists() and not os.access(path, os.W_OK):
            raise argparse.ArgumentTypeError(f"cannot write {text!r}: permission denied")
        return path

    parse.__name__ = "output path"
    return parse


def check_writable_dir(directory: Path, text: str) -> None:
    """Raise :class:`argparse.ArgumentTypeError` unless ``directory`` (the place of output
    ``text``) is an existing, writable directory."""
    if not directory.is_dir():
        raise argparse.ArgumentTypeError(f"cannot write {text!r}: no directory {str(directory)!r}")
    try:  # the only sure test (permissions, read-only mounts, /proc): create a file there
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError as e:
        raise argparse.ArgumentTypeError(
            f"cannot write {text!r}: {e.strerror or 'permission denied'}"
        ) from None


def output_dir(text: str) -> Path:
    """Argument type: a directory to write into, created by the command when it writes.

    Not empty; not an existing file; it or its nearest existing ancestor is a writable
    directory.
    """
    if not str(text).strip():
        raise argparse.ArgumentTypeError("an output directory must not be empty")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a directory")
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise argparse.ArgumentTypeError(f"cannot create {text!r}: {str(probe)!r} is a file")
    check_writable_dir(probe, text)
    return path
