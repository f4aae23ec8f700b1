"""LQR balancing at upright, on the linearisation of :func:`acrobot.dynamics.linearize_upright`.

``τa = -K x̃`` with ``x̃`` the state with its angles wrapped to (−π, π], ``K`` from SciPy's
continuous algebraic Riccati solver. Defaults ``Q = diag(10, 10, 1, 1)``, ``R = 1`` (the
weights of Drake's acrobot LQR example).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._jit import jit
from ..dynamics import linearize_upright
from ..params import AcrobotParams
from .base import KernelSpec, Kind, Layout

__all__ = ["LQR", "LQRCatch", "lqr_gain"]

#: The compiled engine's kind of this controller.
KIND = Kind.LQR
#: Kind 2's packed ``kernel_spec().data``: the gain ``K``.
LAYOUT = Layout(("K", 4))
_D_K, _D_K_END = LAYOUT.span("K")


def lqr_gain(
    params: AcrobotParams, Q: np.ndarray | None = None, R: np.ndarray | float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """LQR gain ``K`` (shape (4,)) and Riccati solution ``S`` (4, 4) at upright."""
    from scipy.linalg import solve_continuous_are  # lazily: keeps `import acrobot` fast

    a, b = linearize_upright(params)
    q = np.diag([10.0, 10.0, 1.0, 1.0]) if Q is None else np.asarray(Q, dtype=float)
    r = np.array([[1.0]]) if R is None else np.atleast_2d(np.asarray(R, dtype=float))
    if q.shape != (4, 4) or r.shape != (1, 1):
        raise ValueError("Q must be 4x4 and R a scalar or 1x1")
    s = solve_continuous_are(a, b, q, r)
    k = np.linalg.solve(r, b.T @ s).ravel()
    return k, s


@jit
def _lqr(k, thp, tha, dthp, dtha):
    """τa = -K x̃ with wrapped angles [N m]."""
    wp = math.pi - (math.pi - thp) % (2.0 * math.pi)
    wa = math.pi - (math.pi - tha) % (2.0 * math.pi)
    return -(k[0] * wp + k[1] * wa + k[2] * dthp + k[3] * dtha)


@jit
def kernel(data, t, thp, tha, dthp, dtha):
    """Compiled twin, kind 2: ``τa = -K x̃`` with ``data`` laid out as :data:`LAYOUT`."""
    return _lqr(data[_D_K:_D_K_END], thp, tha, dthp, dtha)


def catch_layout(*tail: str) -> Layout:
    """The layout of a controller that hands over to LQR (:class:`LQRCatch`):
    ``[p (9), K (4), S (16, row-major), *tail]``, ``tail`` its further fields (one each)."""
    return Layout(("p", 9), ("K", 4), ("S", 16), *tail)


@dataclass(frozen=True)
class LQR:
    """LQR balancing controller ``ctrl(t, x) -> τa`` [N m].

    Parameters
    ----------
    params : AcrobotParams
        Model used for the linearisation.
    Q : ndarray, shape (4, 4), optional
        State weight; default ``diag(10, 10, 1, 1)``.
    R : float or ndarray (1, 1), optional
        Torque weight; default 1.
    """

    params: AcrobotParams
    Q: np.ndarray | None = None
    R: np.ndarray | float | None = None
    if TYPE_CHECKING:  # set in __post_init__, not fields
        K: np.ndarray = field(init=False)
        S: np.ndarray = field(init=False)
        _data: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        k, s = lqr_gain(self.params, self.Q, self.R)
        object.__setattr__(self, "K", k)
        object.__setattr__(self, "S", s)

    def __call__(self, t: float, x: np.ndarray) -> float:
        """Elbow torque [N m] at state ``x`` (shape (4,))."""
        x = np.asarray(x, dtype=float)
        return float(_lqr(self.K, x[0], x[1], x[2], x[3]))

    def cost_to_go(self, x: np.ndarray) -> float:
        """``x̃ᵀ S x̃``, the quadratic value function (used for region-of-attraction tests)."""
        x = np.asarray(x, dtype=float).copy()
        x[:2] = np.pi - np.mod(np.pi - x[:2], 2 * np.pi)
        return float(x @ self.S @ x)

    def kernel_spec(self) -> KernelSpec:
        """Kind 2, data laid out as :data:`LAYOUT`."""
        return KernelSpec(kind=KIND, data=LAYOUT.pack(K=self.K))


class LQRCatch:
    """What the swing-up controllers that hand over to LQR inside ``x̃ᵀ S x̃ < threshold``
    share (:class:`~acrobot.controllers.SpongSwingUp`, :class:`~acrobot.controllers.EnergyLQR`):
    the LQR gain and Riccati solution on their model, their packed kernel data (a
    :func:`catch_layout`, ``[p (9), K (4), S (16), *tail]``), and the region test. A mixin of
    frozen dataclasses with fields ``params``, ``Q``, ``R``, ``threshold``."""

    K: np.ndarray  # set by _pack_with_lqr (the subclasses are frozen dataclasses)
    S: np.ndarray
    _data: np.ndarray

    def _pack_with_lqr(self, layout: Layout, **tail: float) -> None:
        """Set ``K``, ``S`` and ``_data``, laid out as ``layout`` (a :func:`catch_layout`
        whose further fields are ``tail``)."""
        k, s = lqr_gain(self.params, self.Q, self.R)  # type: ignore[attr-defined]
        data = layout.pack(p=self.params.as_array(), K=k, S=s, **tail)  # type: ignore[attr-defined]
        object.__setattr__(self, "K", k)
        object.__setattr__(self, "S", s)
        object.__setattr__(self, "_data", data)

    def in_lqr_region(self, x: np.ndarray) -> bool:
        """Whether LQR is in charge at ``x``."""
        from ._quad import _cost

        x = np.asarray(x, dtype=float)
        return bool(_cost(self.S.ravel(), x[0], x[1], x[2], x[3]) < self.threshold)  # type: ignore[attr-defined]
