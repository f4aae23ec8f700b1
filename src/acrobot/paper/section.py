"""What a section of the report is, what it is given, and how the builder knows it.

A section module (one per figure or claim group of the paper) defines a function that
computes its data through :mod:`acrobot.analysis`, draws its figures through
:mod:`acrobot.viz` and renders its Markdown from that data alone, returning a
:class:`Section`; and one :class:`SectionSpec` ``SPEC`` that names it, says which other
sections' results it ``needs``, and adapts the function to a :class:`Context`. The builder
(:mod:`acrobot.paper.report`) runs every spec once all it needs is done, writes the figures
and renders the report in the order of :data:`acrobot.paper.report.ORDER`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..params import AcrobotParams
from .config import ReproConfig

__all__ = ["Section", "SectionSpec", "Context", "ReproductionResult"]


@dataclass
class Section:
    """One section of the report.

    Attributes
    ----------
    key : str
        Identifier (also the prefix of its figure files).
    title : str
        Heading.
    markdown : str
        Body (tables and figure links), rendered from ``data`` alone.
    figures : dict of str to Figure
        PNG file name -> matplotlib figure (emptied of the figures once they are written).
    data : dict
        The numbers behind the body (for the claims table and the tests).
    elapsed : float
        Wall time of the section [s] (set by the builder).
    """

    key: str
    title: str
    markdown: str
    figures: dict[str, Any] = field(default_factory=dict)
    data: dict[Any, Any] = field(default_factory=dict)
    elapsed: float = math.nan


@dataclass
class Context:
    """What a section is given: the configuration, the plant, where stores go, and the
    sections already computed (by key)."""

    cfg: ReproConfig
    params: AcrobotParams
    stores: Path | None = None
    done: dict[str, Section] = field(default_factory=dict)

    def data(self, key: str) -> dict[Any, Any]:
        """The ``data`` of the computed section ``key``."""
        return self.done[key].data

    @property
    def tuned(self) -> dict[str, tuple[float, ...]] | None:
        """The gains tuned per variant (section ``"tune"``), if it was computed."""
        return self.done["tune"].data["gains"] if "tune" in self.done else None


@dataclass(frozen=True)
class SectionSpec:
    """A section as the builder sees it.

    Attributes
    ----------
    key : str
        The :attr:`Section.key` it builds.
    build : callable ``Context -> Section``
    needs : tuple of str
        Keys of the sections whose results ``build`` reads (computed before it).
    """

    key: str
    build: Callable[[Context], Section]
    needs: tuple[str, ...] = ()


@dataclass
class ReproductionResult:
    """Outcome of :func:`acrobot.paper.reproduce`: the report path, the sections in order, the
    configuration, the wall time [s]."""

    report: Path
    sections: list[Section]
    config: ReproConfig
    elapsed: float

    def section(self, key: str) -> Section:
        """The section called ``key``."""
        for s in self.sections:
            if s.key == key:
                return s
        raise KeyError(key)
