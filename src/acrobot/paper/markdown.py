"""Markdown of the report: tables, number formats, figure links, heading anchors, verdicts.

Every number of the report goes through one of these formats, so the same quantity always
reads the same way. ``table`` escapes pipes inside cells.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any

from ..tables import markdown_table

__all__ = [
    "anchor",
    "deg",
    "figure",
    "figure_names",
    "g",
    "gains",
    "pct",
    "pct3",
    "table",
    "verdict",
    "yes",
]


def table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A Markdown table (pipes inside cells escaped): :func:`acrobot.tables.markdown_table`."""
    return markdown_table(headers, rows)


def g(x: float | None, digits: int = 3) -> str:
    """``x`` with ``digits`` significant digits (``nan`` as "–")."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–" if x is None or math.isnan(x) else ("∞" if x > 0 else "−∞")
    return f"{x:.{digits}g}"


def pct(frac: float) -> str:
    """A fraction in percent, one decimal."""
    return "–" if not math.isfinite(frac) else f"{100.0 * frac:.1f} %"


def pct3(frac: float) -> str:
    """A fraction in percent with 3 significant digits (small errors)."""
    return "–" if not math.isfinite(frac) else f"{100.0 * frac:.3g} %"


def deg(rad: float, digits: int = 3) -> str:
    """An angle [rad] in degrees, ``digits`` significant digits."""
    return g(math.degrees(rad), digits) + "°" if math.isfinite(rad) else "–"


def gains(values: Sequence[float], minus: str = "-") -> str:
    """A gain set ``(Kpθ, Kdθ, Kpr, Kdr)``; ``minus="−"`` for the typographic minus of prose."""
    return "(" + ", ".join(f"{v:g}" for v in values).replace("-", minus) + ")"


def yes(b: object) -> str:
    """``"yes"`` or ``"no"`` (by truth value)."""
    return "yes" if b else "no"


def figure(name: str, caption: str) -> str:
    """A figure link with its caption below."""
    return f"![{caption}]({name})\n\n*{caption}*"


def anchor(i: int, title: str) -> str:
    """GitHub's heading anchor of ``## {i}. {title}``."""
    text = f"{i}. {title}".lower()
    keep = [c if c.isalnum() or c in " -_" else "" for c in text]
    return "".join(keep).strip().replace(" ", "-")


def figure_names(markdown: str) -> list[str]:
    """File names of the figures a report links (``![...](name)``)."""
    return re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", markdown)


def verdict(holds: bool, alternatives: Sequence[str] = (), partly: str | None = None) -> str:
    """The verdict of a claim: "holds", "holds with another gain sign: ...", "partly: ...",
    or "does not hold"."""
    if holds:
        return "holds"
    if alternatives:
        return "holds with another gain sign: " + ", ".join(alternatives)
    if partly:
        return "partly: " + partly
    return "does not hold"
