"""The ``acrobot`` command line: a thin argparse layer over the library.

Each subcommand is a module of this package with two functions::

    def register(subparsers) -> argparse.ArgumentParser: ...   # add its parser, return it
    def run(args: argparse.Namespace) -> int: ...              # do the work, return exit code

and is listed by module name in :data:`COMMANDS` (adding one is a one-line change).
:func:`main` checks the command line with :func:`.validate.check_args` before the command
starts, and turns the expected failures of ``run`` into ONE line
``acrobot COMMAND: error: ...`` on stderr (the same prefix as argparse's usage errors) with
exit code 2 (``ValueError``: bad input; ``SimulationError``: a run that blew up;
``OSError``: a file that cannot be read or written), Ctrl-C into exit code 130, and a
closed stdout pipe (``acrobot ... | head``) into a quiet exit with code 141.
Usage errors found by argparse are one line too, exit code 2 (``_common.Parser``).
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Sequence

from .. import __version__
from .._interrupt import exit_now, prompt_interrupt
from ..simulate import SimulationError
from ._common import EXIT_BROKEN_PIPE, EXIT_ERROR, EXIT_INTERRUPTED, GRID_RULE, Parser, print_error
from .validate import check_args

__all__ = ["COMMANDS", "build_parser", "main"]

#: Subcommand modules of :mod:`acrobot.cli`, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = (
    "simulate",
    "basin",
    "tune",
    "kapitza",
    "compare",
    "robustness",
    "reproduce",
    "realaigym",
    "design",
)

PROG = "acrobot"


def build_parser() -> Parser:
    """The top-level parser with every subcommand of :data:`COMMANDS` registered."""
    parser = Parser(
        prog=PROG,
        description="Balance control of the Acrobot (CoM-SIP controller of the paper, "
        f"baselines, analysis). {GRID_RULE}",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        module = importlib.import_module(f"{__name__}.{name}")
        module.register(sub).set_defaults(_run=module.run)
    return parser


def _tolerant_streams() -> None:
    """Never die on a console that cannot encode θ or ° (e.g. cp1252): replace instead."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(errors="replace")  # type: ignore[union-attr]  # caught below
        except (AttributeError, ValueError):  # not a TextIOWrapper (e.g. captured by a test)
            pass


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the flush at exit does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real file descriptor
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``acrobot`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit code: 0 success (also after ``--help``), 2 bad input or failed run,
        130 interrupted, 141 stdout closed by its reader. Never raises ``SystemExit``, so it
        can be called in-process.
    """
    _tolerant_streams()
    program = argv is None  # the program itself, not a call from Python
    argv = sys.argv[1:] if argv is None else list(argv)
    # the prefix of every error line, also for Ctrl-C before the parser has finished
    prog = f"{PROG} {argv[0]}" if argv and argv[0] in COMMANDS else PROG
    try:
        # armed before the parser: building it imports the commands, and a first import
        # compiles kernels, inside which numba's compiler may swallow a KeyboardInterrupt
        with prompt_interrupt(f"{prog}: error: interrupted", EXIT_INTERRUPTED):
            try:
                args = build_parser().parse_args(argv)
            except SystemExit as e:  # --help, --version, or a usage error already printed
                return 0 if e.code is None else e.code if isinstance(e.code, int) else EXIT_ERROR
            check_args(args)
            return int(args._run(args))  # Ctrl-C within ~1 s even inside compiled code
    except KeyboardInterrupt:
        print_error(prog, "interrupted")
        if program:  # the program itself: skip the second of interpreter teardown
            exit_now(EXIT_INTERRUPTED)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader of stdout left (``acrobot ... | head``): stop quietly
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except (ValueError, SimulationError, OSError, ImportError) as e:
        # ImportError: an optional extra is missing; its message names the extra to install
        print_error(prog, e)
        return EXIT_ERROR
    except MemoryError:  # an estimate that was too low: still one line, never a traceback
        print_error(prog, "out of memory: ask for less (see --max-memory)")
        return EXIT_ERROR
