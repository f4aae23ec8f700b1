"""The one Markdown table renderer of the package (reports, summaries, the CLI's ``--format
md``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = ["markdown_table", "markdown_cell"]


def markdown_cell(value: Any) -> str:
    """``value`` as a Markdown table cell: ``|`` escaped (it would end the cell), line breaks
    as spaces."""
    return str(value).replace("|", "\\|").replace("\n", " ")


def markdown_table(
    headers: Sequence[Any], rows: Sequence[Sequence[Any]], numeric: bool = False
) -> str:
    """A Markdown table of ``headers`` and ``rows`` (cells through :func:`markdown_cell`),
    lines joined by ``"\\n"`` without a final newline. ``numeric``: every column but the
    first right-aligned (``---:``)."""
    rule = ["---"] + ["---:" if numeric else "---"] * (len(headers) - 1)
    lines = ["| " + " | ".join(markdown_cell(h) for h in headers) + " |"]
    lines.append("|" + "|".join(rule) + "|")
    lines += ["| " + " | ".join(markdown_cell(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)
