"""A controller family as data: its tunable :class:`Parameter` s and the :class:`Family` that
builds it (the registry of the built-in families is :mod:`acrobot.controllers.registry`).

A :class:`Family` is data: its :class:`Parameter` s (name, default, unit, search range and
scale), its options (e.g. the CoM-SIP ``variant``) and a builder.

Search scales: ``"symlog"`` searches ``z = sign(v) log10(1 + |v|/v0)`` (``v0`` = 1 in the
parameter's unit: every decade above it gets equal weight, both signs, continuously through
zero; for gains whose sign is not known to stabilise); ``"log"`` searches ``log10 v`` over a
positive range; ``"linear"`` searches ``v``. A range may depend on the plant (a callable of
:class:`~acrobot.params.AcrobotParams`), e.g. the Xin–Kaneda lower bounds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..params import AcrobotParams
from .base import Controller

__all__ = ["Parameter", "Family", "SCALES", "Bound"]

#: Search scales of a :class:`Parameter` (module docstring).
SCALES: tuple[str, ...] = ("symlog", "log", "linear")

Bound = float | Callable[[AcrobotParams], float]


@dataclass(frozen=True)
class Parameter:
    """One tunable parameter of a controller family.

    Parameters
    ----------
    name : str
        Name (a Python identifier; the keyword of the family's builder).
    default : float or callable(AcrobotParams) -> float
        Value when none is given; a callable makes it depend on the plant.
    low, high : float or callable(AcrobotParams) -> float
        Default search range, ``low < high``; a callable makes it depend on the plant.
    scale : {"symlog", "log", "linear"}
        Search coordinate (module docstring).
    unit : str
        Unit, for help texts and reports.
    doc : str
        One line of meaning.
    searched : bool
        Whether the default search varies it (else it stays at its value).
    """

    name: str
    default: Bound
    low: Bound
    high: Bound
    scale: str = "symlog"
    unit: str = ""
    doc: str = ""
    searched: bool = True

    def __post_init__(self) -> None:
        if self.scale not in SCALES:
            raise ValueError(f"unknown scale {self.scale!r} (choose {', '.join(SCALES)})")

    def default_on(self, params: AcrobotParams | None) -> float:
        """The default value on the plant ``params`` (needed when it depends on it)."""
        if callable(self.default):
            if params is None:
                raise ValueError(f"the default of {self.name} depends on the plant: give it")
            return float(self.default(params))
        return float(self.default)

    def bounds(self, params: AcrobotParams) -> tuple[float, float]:
        """The search range ``(low, high)`` on the plant ``params``."""
        lo = self.low(params) if callable(self.low) else float(self.low)
        hi = self.high(params) if callable(self.high) else float(self.high)
        return float(lo), float(hi)

    def to_search(self, v: float) -> float:
        """Search coordinate of value ``v``."""
        if self.scale == "symlog":
            return math.copysign(math.log10(1.0 + abs(v)), v)
        if self.scale == "log":
            if not v > 0:
                raise ValueError(f"{self.name} is searched on a log scale: needs > 0, got {v}")
            return math.log10(v)
        return float(v)

    def from_search(self, z: float, digits: int = 4) -> float:
        """Value of search coordinate ``z``, rounded to ``digits`` significant digits."""
        if self.scale == "symlog":
            v = math.copysign(10.0 ** abs(z) - 1.0, z)
        elif self.scale == "log":
            v = 10.0**z
        else:
            v = z
        return float(f"{v:.{digits}g}")


@dataclass(frozen=True)
class Family:
    """A controller family: its parameters, options and how to build it.

    Parameters
    ----------
    name : str
        Registry key (``--controller NAME``).
    label : str
        Human-readable name for tables and plots.
    doc : str
        One line of what it is.
    parameters : tuple of Parameter
        Tunable parameters, in vector order.
    builder : callable
        ``builder(params, **values, **options) -> Controller``.
    options : dict of str to tuple of str
        Discrete options and their choices, first = default (e.g. ``variant``).
    cls : type, optional
        Class of the controllers it builds (:func:`~acrobot.controllers.registry.family_of`).
    describe : callable, optional
        ``describe(controller) -> str``: the family name and the controller's settings on one
        line, for printed headers and tables
        (:func:`~acrobot.controllers.registry.describe_controller`).
    torque_parameter : str, optional
        The parameter that clips the family's own torque [N m] (Spong's ``limit``, the MPC's
        plan box), if it has one. It is the run's torque limit, not a design parameter: a
        run under ``torque_limit`` builds it from that limit (:meth:`run_values`), so that
        no limit the caller did not give applies, and the design search never varies it
        (:func:`acrobot.analysis.tune.tune_design` sets it to the search's
        ``torque_limit``; a family whose default is finite, the MPC's box, needs one).
    """

    name: str
    label: str
    doc: str
    parameters: tuple[Parameter, ...]
    builder: Callable[..., Controller]
    options: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    cls: type | None = None
    describe: Callable[[Any], str] | None = None
    torque_parameter: str | None = None

    def __post_init__(self) -> None:
        if self.torque_parameter is not None:
            self.parameter(self.torque_parameter)

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names, in vector order."""
        return tuple(p.name for p in self.parameters)

    def parameter(self, name: str) -> Parameter:
        """The parameter called ``name``."""
        for p in self.parameters:
            if p.name == name:
                return p
        raise ValueError(
            f"{self.name} has no parameter {name!r} (it has {', '.join(self.names) or 'none'})"
        )

    def defaults(self, params: AcrobotParams | None = None) -> dict[str, float]:
        """Every parameter at its default (on the plant ``params``, for defaults that depend
        on it)."""
        return {p.name: p.default_on(params) for p in self.parameters}

    def values(
        self,
        values: Mapping[str, float] | Sequence[float] | None = None,
        params: AcrobotParams | None = None,
    ) -> dict[str, float]:
        """A complete, validated ``{name: value}``: a mapping of some names (the rest at
        their defaults on ``params``) or a full vector in :attr:`names` order."""
        if isinstance(values, Mapping) or values is None:
            given = dict(values or {})
            for k in given:
                self.parameter(k)
            out = {
                p.name: float(given[p.name]) if p.name in given else p.default_on(params)
                for p in self.parameters
            }
        else:
            vec = [float(v) for v in values]
            if len(vec) != len(self.parameters):
                raise ValueError(
                    f"{self.name} takes {len(self.parameters)} values "
                    f"({', '.join(self.names)}), got {len(vec)}"
                )
            out = dict(zip(self.names, vec, strict=True))
        bad = [
            k
            for k, v in out.items()
            if not (math.isfinite(v) or (k == self.torque_parameter and v == math.inf))
        ]
        if bad:
            raise ValueError(f"{self.name}: {', '.join(bad)} must be finite")
        return out

    def vector(
        self,
        values: Mapping[str, float] | Sequence[float] | None = None,
        params: AcrobotParams | None = None,
    ) -> np.ndarray:
        """The parameter vector (:attr:`names` order) of ``values``."""
        v = self.values(values, params)
        return np.array([v[n] for n in self.names], dtype=float)

    def check_options(self, options: Mapping[str, str]) -> dict[str, str]:
        """Options completed with their defaults; unknown names or choices raise."""
        out = {k: c[0] for k, c in self.options.items()}
        for k, v in options.items():
            if k not in self.options:
                raise ValueError(f"{self.name} takes no option {k!r}")
            if v not in self.options[k]:
                raise ValueError(
                    f"unknown {k} {v!r} for {self.name} (choose {', '.join(self.options[k])})"
                )
            out[k] = v
        return out

    def run_values(
        self,
        values: Mapping[str, float] | Sequence[float] | None = None,
        params: AcrobotParams | None = None,
        torque_limit: float | None = None,
    ) -> dict[str, float]:
        """:meth:`values` for a run under ``torque_limit`` [N m] (None: none).

        The :attr:`torque_parameter`, if the family has one, follows the run's limit: not
        given, it is ``torque_limit`` (its own default only when the run has none); given,
        it is ``min(value, torque_limit)`` (the run cannot exceed its limit; a lower value
        is the caller's own tighter clip). So a family never clips below the caller's limit
        unless the caller asked for it."""
        v = self.values(values, params)
        tp = self.torque_parameter
        if tp is None or torque_limit is None:
            return v
        lim = float(torque_limit)
        if not lim > 0:
            raise ValueError(f"torque_limit must be positive, got {torque_limit}")
        given = (tp in values) if isinstance(values, Mapping) else values is not None
        v[tp] = min(v[tp], lim) if given else lim
        return v

    def build(
        self,
        params: AcrobotParams,
        values: Mapping[str, float] | Sequence[float] | None = None,
        *,
        torque_limit: float | None = None,
        **options: str,
    ) -> Controller:
        """The controller on the model ``params`` with ``values`` (see :meth:`values`), for
        a run under ``torque_limit`` [N m] (see :meth:`run_values`; the run still clips
        to it: the controller is not saturated here)."""
        v = self.run_values(values, params, torque_limit)
        return self.builder(params, **v, **self.check_options(options))
