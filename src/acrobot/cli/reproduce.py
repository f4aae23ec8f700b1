"""``acrobot reproduce``: regenerate every figure and number of the paper reproduction.

Runs :func:`acrobot.paper.reproduce` and writes ``DIR/reproduction.md`` with the
figures (PNG) beside it; basin stores and tuning studies go to ``DIR/stores`` so that an
interrupted run resumes. ``--quick`` is the CI configuration (coarse grids, short horizons,
a few minutes); the full run takes about 20 minutes on two cores. One line per section on
stderr as it starts and ends.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..paper import REPORT_NAME, reproduce
from ._common import output_dir

__all__ = ["register", "run", "DEFAULT_OUT"]

#: Output directory when ``--out`` is not given.
DEFAULT_OUT = "reproduction"


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``reproduce`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "reproduce",
        help="regenerate every figure and number of the paper reproduction (Markdown report)",
        description="Regenerate Figs. 2-4, the basin maps behind the global-convergence claim, "
        "the claims table, the denominator of (25), the Kapitza analyses and the classic "
        f"Kapitza pendulum; write DIR/{REPORT_NAME} with the figures beside it. Resumable: "
        "basin stores and tuning studies are kept in DIR/stores.",
        epilog="Example: acrobot reproduce --quick --out /tmp/repro",
    )
    p.add_argument(
        "--out",
        type=output_dir,
        metavar="DIR",
        default=DEFAULT_OUT,
        help=f"output directory (default: ./{DEFAULT_OUT})",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="coarse grids and short horizons (the CI run, a few minutes)",
    )
    p.add_argument(
        "--only",
        metavar="KEY,...",
        default=None,
        help="compute only these sections (with those they need), e.g. upright; "
        "the report then holds only them (keys: " + ", ".join(_keys()) + ")",
    )
    p.add_argument(
        "--update",
        action="store_true",
        help="with --only: put the recomputed sections into the existing "
        f"DIR/{REPORT_NAME} and keep the others as they are (refused unless that report is "
        "current: same engine, configuration and plant)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    return p


def _keys() -> list[str]:
    from ..paper.report import ORDER

    return [s.key for s in ORDER]


def run(args: argparse.Namespace) -> int:
    """Run the reproduction; print where the report is. Returns the exit code (0)."""

    def say(msg: str) -> None:
        print(f"acrobot reproduce: {msg}", file=sys.stderr, flush=True)

    only = None
    if args.only is not None:
        only = [k.strip() for k in args.only.split(",") if k.strip()]
        bad = [k for k in only if k not in _keys()]
        if not only or bad:
            raise ValueError(f"--only: unknown section {', '.join(bad) or repr(args.only)} "
                             f"(choose from {', '.join(_keys())})")  # fmt: skip
    if args.update and only is None:
        raise ValueError("--update needs --only KEY,...: the sections to recompute")
    result = reproduce(args.out, quick=args.quick, progress=None if args.quiet else say,
                       only=only, update=args.update)  # fmt: skip
    print(f"report: {result.report} ({len(result.sections)} sections, "
          f"{result.elapsed:.0f} s)")  # fmt: skip
    return 0
