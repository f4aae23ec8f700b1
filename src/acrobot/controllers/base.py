"""What a controller is in this package, and the wrappers that compose controllers.

A controller is any callable ``ctrl(t, x) -> τa``: time [s], state ``x = (θp, θa, θ̇p, θ̇a)``
[rad, rad/s] in the convention of :mod:`acrobot.conventions`, elbow torque [N m].
Built-in controllers are small frozen dataclasses; each also describes itself to the
compiled batch engine with :meth:`kernel_spec`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Controller", "KernelSpec", "Saturated", "KIND_NAMES"]


@runtime_checkable
class Controller(Protocol):
    """``ctrl(t, x) -> τa``: time [s], state (4,) [rad, rad/s] -> elbow torque [N m]."""

    def __call__(self, t: float, x: np.ndarray) -> float: ...


#: Kinds of built-in controller understood by the compiled engine.
KIND_NAMES: dict[int, str] = {
    1: "comsip",
    2: "lqr",
    3: "spong",
    4: "ncpfl",
    5: "comsip_then_lqr",
    6: "energy_lqr",
    7: "compiled",
}


@dataclass(frozen=True)
class KernelSpec:
    """How the compiled engine runs a built-in controller.

    Attributes
    ----------
    kind : int
        Key of :data:`KIND_NAMES`.
    data : ndarray, shape (n,)
        The controller's parameters as float64, laid out by its kind.
    limit : float
        Symmetric torque limit [N m] applied to its output (``inf`` for none).
    function : numba dispatcher, optional
        The user's compiled torque law of the kind
        :data:`~acrobot.controllers.compiled.KIND_COMPILED` (``None`` for the built-in kinds).
    """

    kind: int
    data: np.ndarray
    limit: float = math.inf
    function: Any = None


@dataclass(frozen=True)
class Saturated:
    """Clip another controller's torque to ``[-limit, limit]`` [N m].

    Parameters
    ----------
    inner : Controller
    limit : float
        Torque limit [N m], > 0.
    """

    inner: Controller
    limit: float = field(default=math.inf)

    def __post_init__(self) -> None:
        lim = float(self.limit)
        if not (lim > 0.0):  # also rejects NaN
            raise ValueError(f"torque limit must be positive, got {self.limit}")
        object.__setattr__(self, "limit", lim)

    def __call__(self, t: float, x: np.ndarray) -> float:
        u = float(self.inner(t, x))
        return min(max(u, -self.limit), self.limit)

    def kernel_spec(self) -> KernelSpec:
        """The inner controller's spec with the tighter of the two limits."""
        inner = self.inner.kernel_spec()  # type: ignore[attr-defined]
        return dataclasses.replace(inner, limit=min(inner.limit, self.limit))
