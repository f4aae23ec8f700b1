"""The one grid convention of the package: an axis ``(lo, hi, n)`` has both ends included.

Every function that takes a grid axis (:func:`acrobot.analysis.basin.basin_map`,
:func:`acrobot.analysis.compare.compare_grid`, the ``"grid"`` design set of
:func:`acrobot.analysis.tune.design_set`, the command line's ``LO,HI,N``) reads ``(lo, hi,
n)`` as ``n`` evenly spaced points over ``[lo, hi]``, both ends included (``n = 1``: the one
point ``lo == hi``).

A grid over a whole turn must not hold −180° and 180° twice (they are one angle): that grid
is asked for by name, :func:`torus` (``n`` points ``−180° + 360° k/n``, the duplicate end
excluded), accepted wherever an axis is. :class:`Torus` also holds a half-open part of a turn
(``start_deg``, ``stop_deg``), which the reproduction report's coarser sub-grids use.

The angle axes of the maps are given in degrees, the unit the names of their arguments carry
(``thp_deg``, ``tha_deg``); rates are in rad/s everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Torus", "torus", "axis_values", "axis_record"]


@dataclass(frozen=True)
class Torus:
    """``n`` angles ``start_deg + k (stop_deg − start_deg) / n`` [deg], ``k = 0 … n−1``: the
    half-open ``[start_deg, stop_deg)``, its end excluded.

    Over one full turn (the default, ``[−180°, 180°)``) the excluded end is the start again,
    so every angle of the torus is on the axis once.

    Attributes
    ----------
    n : int
        Number of points (at least 1).
    start_deg, stop_deg : float
        The half-open range [deg], ``start_deg < stop_deg``.
    """

    n: int
    start_deg: float = -180.0
    stop_deg: float = 180.0

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or int(self.n) != self.n or self.n < 1:
            raise ValueError(f"a torus axis needs n >= 1 points, got {self.n!r}")
        start, stop = float(self.start_deg), float(self.stop_deg)
        if not (math.isfinite(start) and math.isfinite(stop) and start < stop):
            raise ValueError(f"a torus axis needs finite start_deg < stop_deg, got "
                             f"[{start:g}, {stop:g})")  # fmt: skip
        object.__setattr__(self, "n", int(self.n))
        object.__setattr__(self, "start_deg", start)
        object.__setattr__(self, "stop_deg", stop)

    def values_deg(self) -> np.ndarray:
        """The points [deg], shape (n,)."""
        return np.linspace(self.start_deg, self.stop_deg, self.n, endpoint=False)


def torus(n: int) -> Torus:
    """The whole turn at ``n`` points, ``−180° + 360° k/n``: the duplicate end 180° excluded."""
    return Torus(n)


def _triple(value: Any, what: str) -> tuple[float, float, int]:
    try:
        lo, hi, n = value
    except (TypeError, ValueError):
        raise ValueError(
            f"{what} must be (lo, hi, n) [deg], both ends included, or torus(n), got {value!r}"
        ) from None
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"{what}: lo and hi must be finite, got {lo}, {hi}")
    if isinstance(n, bool) or float(n) != int(n) or int(n) < 1:
        raise ValueError(f"{what}: n must be a positive integer, got {n!r}")
    n = int(n)
    if n == 1 and lo != hi:
        raise ValueError(f"{what}: one point needs lo == hi, got [{lo:g}, {hi:g}]")
    if n > 1 and not lo < hi:
        raise ValueError(f"{what}: lo must be below hi, got [{lo:g}, {hi:g}]")
    return lo, hi, n


def axis_values(value: Torus | tuple[float, float, int], what: str = "axis") -> np.ndarray:
    """The points of an axis: ``(lo, hi, n)`` both ends included, or a :class:`Torus`.

    Parameters
    ----------
    value : (lo, hi, n) or Torus
        The axis, in the unit of the argument it came from.
    what : str
        The argument's name, for the error message.

    Returns
    -------
    ndarray, shape (n,)

    Raises
    ------
    ValueError
        Not an axis, not finite, ``n < 1``, ``lo >= hi`` with ``n > 1``, ``lo != hi`` with
        ``n == 1``.
    """
    if isinstance(value, Torus):
        return value.values_deg()
    lo, hi, n = _triple(value, what)
    return np.array([lo]) if n == 1 else np.linspace(lo, hi, n)


def axis_record(value: Torus | tuple[float, float, int], what: str = "axis") -> dict[str, Any]:
    """An axis as JSON values (a basin's configuration): ``{"start", "stop", "n", "values"}``
    for a :class:`Torus` (the half-open range), ``{"lo", "hi", "n", "ends": "included",
    "values"}`` for ``(lo, hi, n)``; ``values`` the points, as :func:`axis_values`."""
    values = [float(v) for v in axis_values(value, what)]
    if isinstance(value, Torus):
        return {"start": value.start_deg, "stop": value.stop_deg, "n": value.n, "values": values}
    lo, hi, n = _triple(value, what)
    return {"lo": lo, "hi": hi, "n": n, "ends": "included", "values": values}
