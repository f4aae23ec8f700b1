"""``--html``: the browser view of ``simulate``, ``basin`` and ``compare`` (one option group).

:func:`add_html_arguments` adds ``--html OUT.html`` (and, for maps, how many cells carry an
embedded run and how finely it is sampled); :func:`write_html` writes the page an
:mod:`acrobot.viz.html` builder returned, atomically with the command's other outputs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ._common import output_path, positive_float, positive_int
from .validate import Outputs

__all__ = ["add_html_arguments", "write_html"]


def add_html_arguments(parser: argparse.ArgumentParser, *, maps: bool = False) -> None:
    """Add the ``browser view`` group: ``--html`` and, with ``maps``, ``--html-cells`` and
    ``--html-frame-dt``."""
    from ..analysis.replay import DEFAULT_FRAME_DT, DEFAULT_MAX_CELLS

    g = parser.add_argument_group("browser view")
    what = ("the maps; hover a cell for its initial state and outcome, click it to play its run"
            if maps else "the run animated with its θs, rs, τa and joint-angle plots")  # fmt: skip
    g.add_argument("--html", type=output_path((".html",)), metavar="OUT.html",
                   help=f"self-contained page (no network needed): {what}")  # fmt: skip
    if maps:
        g.add_argument("--html-cells", type=positive_int, default=DEFAULT_MAX_CELLS,
                       metavar="N", help="embed the runs of at most N cells per map, a regular "
                       f"subset of a bigger map (default: {DEFAULT_MAX_CELLS})")  # fmt: skip
        g.add_argument("--html-frame-dt", type=positive_float, default=DEFAULT_FRAME_DT,
                       metavar="S", help="sampling of an embedded run [s] "
                       f"(default: {DEFAULT_FRAME_DT:g})")  # fmt: skip


def write_html(out: Outputs, path: str | Path, page: str) -> Path:
    """Write ``page`` (UTF-8) for ``path`` through the command's atomic outputs ``out``
    (:class:`.validate.Outputs`; renamed into place with the others at commit)."""
    out.write_text(path, page)
    return Path(path)
