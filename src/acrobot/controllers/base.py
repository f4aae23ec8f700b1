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

__all__ = [
    "Controller",
    "KernelSpec",
    "Saturated",
    "KIND_NAMES",
    "control_period",
    "reset_controller",
]


@runtime_checkable
class Controller(Protocol):
    """``ctrl(t, x) -> τa``: time [s], state (4,) [rad, rad/s] -> elbow torque [N m]."""

    def __call__(self, t: float, x: np.ndarray, /) -> float: ...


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
    state0 : ndarray, shape (s,)
        The controller's initial state (float64; empty: a stateless controller). Every row
        of a compiled run gets its own copy, set to ``state0`` at the start of the row and at
        every reset of a protocol, kept across the engine's time blocks and updated in place
        by the controller at each of its updates (:mod:`acrobot.controllers.compiled`).
    period : int
        Control period in integration steps, >= 1: the torque is computed at the steps
        ``0, period, 2 period, ...`` and held in between (a controller at ``1 / (period dt)``
        Hz); 1 computes it at every step.
    """

    kind: int
    data: np.ndarray
    limit: float = math.inf
    function: Any = None
    state0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    period: int = 1

    def __post_init__(self) -> None:
        period = self.period
        if isinstance(period, bool) or not isinstance(period, (int, np.integer)) or period < 1:
            raise ValueError(f"control period must be a positive integer, got {period!r}")
        object.__setattr__(self, "period", int(period))
        s0 = np.ascontiguousarray(self.state0, dtype=np.float64)
        if s0.ndim != 1:
            raise ValueError(f"state0 must be a 1-D vector, got shape {s0.shape}")
        object.__setattr__(self, "state0", s0)


def control_period(controller: Any) -> int:
    """The control period [integration steps] of a controller: its ``control_period``
    attribute, else its ``kernel_spec()``'s period, else 1 (every step)."""
    if controller is None:
        return 1
    period = getattr(controller, "control_period", None)
    if period is None:
        get = getattr(controller, "kernel_spec", None)
        try:
            period = get().period if get is not None else 1
        except AttributeError:  # e.g. Saturated around a plain callable
            period = 1
    if isinstance(period, bool) or not isinstance(period, (int, np.integer)) or period < 1:
        raise ValueError(f"control period must be a positive integer, got {period!r}")
    return int(period)


def reset_controller(controller: Any) -> None:
    """Call a stateful Python controller's ``reset()`` (a no-op for stateless ones): what a
    run does at its start and a protocol at each of its resets."""
    reset = getattr(controller, "reset", None)
    if callable(reset):
        reset()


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

    @property
    def control_period(self) -> int:
        """The inner controller's control period [steps]."""
        return control_period(self.inner)

    def reset(self) -> None:
        """Reset the inner controller's state (a no-op for a stateless one)."""
        reset_controller(self.inner)

    def kernel_spec(self) -> KernelSpec:
        """The inner controller's spec with the tighter of the two limits."""
        inner = self.inner.kernel_spec()  # type: ignore[attr-defined]
        return dataclasses.replace(inner, limit=min(inner.limit, self.limit))


@dataclass(frozen=True)
class Sampled:
    """Run another controller at a control period of ``period`` integration steps: its
    torque is computed at the steps ``0, period, 2 period, ...`` and held in between (a
    digital controller at ``1 / (period dt)`` Hz), on every engine.

    Parameters
    ----------
    inner : Controller
    period : int
        Control period [integration steps], >= 1.
    """

    inner: Controller
    period: int = 1

    def __post_init__(self) -> None:
        p = self.period
        if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or p < 1:
            raise ValueError(f"control period must be a positive integer, got {p!r}")
        object.__setattr__(self, "period", int(p))

    def __call__(self, t: float, x: np.ndarray) -> float:
        return float(self.inner(t, x))

    @property
    def control_period(self) -> int:
        """The control period [steps]."""
        return self.period

    def reset(self) -> None:
        """Reset the inner controller's state (a no-op for a stateless one)."""
        reset_controller(self.inner)

    def kernel_spec(self) -> KernelSpec:
        """The inner controller's spec with this period."""
        inner = self.inner.kernel_spec()  # type: ignore[attr-defined]
        return dataclasses.replace(inner, period=self.period)
