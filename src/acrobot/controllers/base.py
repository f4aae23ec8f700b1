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
from enum import IntEnum
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = [
    "Controller",
    "Field",
    "KernelSpec",
    "Kind",
    "Layout",
    "Saturated",
    "KIND_NAMES",
    "control_period",
    "reset_controller",
]


@runtime_checkable
class Controller(Protocol):
    """``ctrl(t, x) -> τa``: time [s], state (4,) [rad, rad/s] -> elbow torque [N m]."""

    def __call__(self, t: float, x: np.ndarray, /) -> float: ...


class Kind(IntEnum):
    """The controller kinds of the compiled engine, each with its packed data layout (the
    ``LAYOUT`` of its module) and its compiled torque; the registry is
    :data:`acrobot.kernels.CONTROL_KINDS`. The values are what the kernels branch on: compiled
    code sees them as plain integers (``int(Kind.X)``, module-level constants)."""

    PASSIVE = 0  # no controller, τa = 0
    COMSIP = 1  # ComSip (controllers.com_sip)
    LQR = 2  # LQR (controllers.lqr)
    SPONG = 3  # SpongSwingUp (controllers.spong)
    NCPFL = 4  # NonCollocatedPFL (controllers.pfl)
    COMSIP_THEN_LQR = 5  # ComSipThenLQR (controllers.switching)
    ENERGY_LQR = 6  # EnergyLQR (controllers.energy)
    COMPILED = 7  # a user's function, Compiled (controllers.compiled)


#: Kinds of built-in controller understood by the compiled engine, by name (the lower-case
#: names of :class:`Kind`, the passive plant aside).
KIND_NAMES: dict[int, str] = {int(k): k.name.lower() for k in Kind if k is not Kind.PASSIVE}


@dataclass(frozen=True)
class Field:
    """One field of a :class:`Layout`: ``data[offset : offset + size]`` (``size`` float64)."""

    name: str
    offset: int
    size: int = 1

    @property
    def stop(self) -> int:
        """One past the field's last index."""
        return self.offset + self.size


@dataclass(frozen=True, init=False)
class Layout:
    """The packed ``data`` vector of a controller kind, declared once: named fields in order,
    each of a size (1 by default), offsets computed from the sizes.

    ``Layout(("p", 9), "kp", "kd")`` is ``[p (9), kp, kd]``; a field may be another layout
    (``("comsip", COMSIP_LAYOUT)``), whose fields are then also reachable as
    ``"comsip.<name>"``. The controller packs its data with :meth:`pack`; the compiled twins
    read it through module-level integer constants taken from :meth:`offset` and
    :meth:`span` (numba folds them into the code as it does literals).
    """

    fields: tuple[Field, ...]
    size: int

    def __init__(self, *spec: str | tuple[str, int] | tuple[str, Layout]) -> None:
        fields: list[Field] = []
        off = 0
        for item in spec:
            name, size = (item, 1) if isinstance(item, str) else item
            if isinstance(size, Layout):
                fields.append(Field(name, off, size.size))
                fields += [Field(f"{name}.{f.name}", off + f.offset, f.size) for f in size.fields]
                off += size.size
            else:
                if int(size) < 1:
                    raise ValueError(f"field {name!r} must have a positive size, got {size}")
                fields.append(Field(name, off, int(size)))
                off += int(size)
        names = [f.name for f in fields]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate field names in {names}")
        object.__setattr__(self, "fields", tuple(fields))
        object.__setattr__(self, "size", off)

    def __contains__(self, name: object) -> bool:
        return any(f.name == name for f in self.fields)

    def __getitem__(self, name: str) -> Field:
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(f"no field {name!r} in the layout {self.names}")

    @property
    def names(self) -> tuple[str, ...]:
        """The top-level field names, in order."""
        return tuple(f.name for f in self.fields if "." not in f.name)

    def offset(self, name: str) -> int:
        """Index of the field's first entry in ``data``."""
        return self[name].offset

    def span(self, name: str) -> tuple[int, int]:
        """``(start, stop)`` of the field in ``data``."""
        f = self[name]
        return f.offset, f.stop

    def pack(self, **values: Any) -> np.ndarray:
        """The float64 ``data`` vector with every top-level field set (each value raveled to
        the field's size; a nested layout's field takes that layout's packed vector)."""
        missing = set(self.names) - set(values)
        extra = set(values) - set(self.names)
        if missing or extra:
            raise ValueError(f"layout fields {self.names}: missing {missing or '{}'}, "
                             f"unknown {extra or '{}'}")  # fmt: skip
        data = np.zeros(self.size)
        for name in self.names:
            f = self[name]
            v = np.asarray(values[name], dtype=np.float64).ravel()
            if v.size != f.size:
                raise ValueError(f"field {name!r} has size {f.size}, got {v.size} values")
            data[f.offset : f.stop] = v
        return data

    def unpack(self, data: np.ndarray) -> dict[str, Any]:
        """The top-level fields of ``data`` by name: a float for a field of size 1, else a
        view of its entries."""
        data = np.asarray(data)
        if data.shape[-1] < self.size:
            raise ValueError(f"data of {data.shape[-1]} entries, the layout needs {self.size}")
        out: dict[str, Any] = {}
        for name in self.names:
            f = self[name]
            out[name] = float(data[f.offset]) if f.size == 1 else data[f.offset : f.stop]
        return out


@dataclass(frozen=True)
class KernelSpec:
    """How the compiled engine runs a built-in controller.

    Attributes
    ----------
    kind : Kind or int
        A :class:`Kind` (the key of :data:`KIND_NAMES`).
    data : ndarray, shape (n,)
        The controller's parameters as float64, laid out by its kind.
    torque_limit : float
        Symmetric torque limit [N m] applied to its output (``inf`` for none).
    function : numba dispatcher, optional
        The user's compiled torque law of the kind
        :attr:`Kind.COMPILED` (``None`` for the built-in kinds).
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
    torque_limit: float = math.inf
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
    """Clip another controller's torque to ``[-torque_limit, torque_limit]`` [N m].

    Parameters
    ----------
    inner : Controller
    torque_limit : float
        Torque limit [N m], > 0.
    """

    inner: Controller
    torque_limit: float = field(default=math.inf)

    def __post_init__(self) -> None:
        lim = float(self.torque_limit)
        if not (lim > 0.0):  # also rejects NaN
            raise ValueError(f"torque limit must be positive, got {self.torque_limit}")
        object.__setattr__(self, "torque_limit", lim)

    def __call__(self, t: float, x: np.ndarray) -> float:
        u = float(self.inner(t, x))
        return min(max(u, -self.torque_limit), self.torque_limit)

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
        return dataclasses.replace(inner, torque_limit=min(inner.torque_limit, self.torque_limit))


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
