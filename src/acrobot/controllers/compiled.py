r"""Your own controller at compiled speed: :class:`Compiled` wraps a numba-compiled torque law.

The protocol
------------
Write the torque law as a numba ``@njit`` function of a float64 parameter vector, the time and
the four state coordinates, returning the elbow torque::

    import numba, numpy as np

    @numba.njit(cache=True)          # cache=True: later processes load it from disk
    def my_lqr(data, t, thp, tha, dthp, dtha):
        # data: your parameters (float64, C-contiguous, 1-D), here K (4)
        wp = np.pi - (np.pi - thp) % (2.0 * np.pi)     # wrap to (-π, π]
        wa = np.pi - (np.pi - tha) % (2.0 * np.pi)
        return -(data[0] * wp + data[1] * wa + data[2] * dthp + data[3] * dtha)

    ctrl = acrobot.controllers.Compiled(my_lqr, K, name="my_lqr")

Arguments: ``data`` (n,) float64 (your :attr:`Compiled.data`, exactly as given), ``t`` [s],
``thp`` = θp, ``tha`` = θa [rad], ``dthp``, ``dtha`` [rad/s] in the one convention of
:mod:`acrobot.conventions` (upright x = 0, angles not wrapped: wrap them yourself if your law
needs it), result τa [N m] on the elbow, positive in the θa direction. ``ctrl`` is a
controller like the built-in ones: ``ctrl(t, x) -> τa`` (the Python path, used by
``simulate(engine="python")``) and a ``kernel_spec()`` with which every compiled engine runs
it — :func:`acrobot.simulate` (``engine="compiled"``/``"auto"``),
:func:`acrobot.batch.simulate_many`, ``basin_map``, ``compare``, ``robustness`` — as fast as a
built-in kind (:mod:`acrobot.kernels`: the engine's one cached kernel calls your function
through its address; nothing of the engine is recompiled for it). For ``tune``, register a
family whose builder returns a :class:`Compiled` (:func:`compiled_family`).

Checked at the boundary (:class:`ControllerError`, a ``ValueError`` that names the
controller): the function is a numba dispatcher that compiles for
``float64(float64[::1], float64, float64, float64, float64, float64)``; ``data`` is finite;
at run time a non-finite torque or an exception raised inside the function stops the run
with one message (the time and the state where it happened, and the exception's own message),
on every engine.

numba does not check indices unless asked: give ``data`` the length your function reads, or
compile it with ``@numba.njit(boundscheck=True)`` (an index past the end is then an
``IndexError``, reported as above).

The function is found again by name (``module:qualname``, :func:`resolve`) where a run must be
rebuilt in another process (a basin map's configuration, the CLI's ``--controller
module:function``), so it must be importable: a module-level function of an importable
module.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .base import KernelSpec

__all__ = [
    "Compiled",
    "ControllerError",
    "KIND_COMPILED",
    "SIGNATURE_TEXT",
    "resolve",
    "compiled_family",
]

#: Kind of the compiled engine that calls a user's function (:mod:`acrobot.kernels`).
KIND_COMPILED = 7

#: The signature every user function must compile for, in words.
SIGNATURE_TEXT = "(data: float64[::1], t, thp, tha, dthp, dtha: float64) -> float64"


class ControllerError(ValueError):
    """A user-written controller is unusable or failed during a run (message names it)."""


def _signature():
    from numba import types

    arr = types.Array(types.float64, 1, "C")
    f = types.float64
    return types.float64(arr, f, f, f, f, f)


def _first_line(e: BaseException) -> str:
    lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
    # numba's typing errors start with a banner line; the cause is the next useful one
    useful = [ln for ln in lines if not ln.startswith(("Failed in", "During:", "File "))]
    return (useful or lines or [type(e).__name__])[0]


@dataclass(frozen=True, eq=False)
class Compiled:
    """A user-written, numba-compiled controller ``ctrl(t, x) -> τa`` [N m].

    Parameters
    ----------
    function : numba dispatcher
        ``@numba.njit`` function ``f(data, t, thp, tha, dthp, dtha) -> τa`` (module docstring).
    data : array_like, shape (n,)
        Its parameters, float64 (a read-only copy is kept); may be empty.
    name : str, optional
        Name in messages and tables; default the function's ``__name__``.

    Raises
    ------
    ControllerError
        ``function`` is not numba-compiled, does not compile for the signature, or ``data``
        is not a finite 1-D vector.
    """

    function: Any
    data: np.ndarray = field(default_factory=lambda: np.zeros(0))
    name: str = ""

    def __post_init__(self) -> None:
        from numba.core.dispatcher import Dispatcher

        name = self.name or getattr(self.function, "__name__", type(self.function).__name__)
        object.__setattr__(self, "name", str(name))
        if not isinstance(self.function, Dispatcher):
            raise ControllerError(
                f"controller {self.name!r}: the function must be compiled with @numba.njit "
                f"(got {type(self.function).__name__}); signature {SIGNATURE_TEXT}"
            )
        try:
            d = np.array(self.data, dtype=np.float64)
        except (TypeError, ValueError):
            raise ControllerError(
                f"controller {self.name!r}: data must be numbers, got {self.data!r}"
            ) from None
        if d.ndim == 0:
            d = d.reshape(1)
        if d.ndim != 1 or not np.all(np.isfinite(d)):
            raise ControllerError(
                f"controller {self.name!r}: data must be a finite 1-D vector, got shape {d.shape}"
            )
        # the function is called with a writable twin: a read-only array is another numba
        # type, which would compile the function a second time
        object.__setattr__(self, "_call_data", d.copy())
        d.setflags(write=False)
        object.__setattr__(self, "data", d)
        sig = _signature()
        try:
            self.function.compile(sig)
        except Exception as e:  # numba's TypingError and friends: one line, no traceback
            raise ControllerError(
                f"controller {self.name!r}: the function does not compile for {SIGNATURE_TEXT}: "
                f"{_first_line(e)}"
            ) from None

    # ------------------------------------------------------------------ controller
    def __call__(self, t: float, x: np.ndarray) -> float:
        """Elbow torque [N m] at time ``t`` [s], state ``x`` (4,) [rad, rad/s] (Python path).

        Raises
        ------
        ControllerError
            The function raised, or returned a non-finite torque.
        """
        x = np.asarray(x, dtype=np.float64)
        t = float(t)
        try:
            u = float(self.function(self._call_data, t, x[0], x[1], x[2], x[3]))
        except Exception as e:
            raise self.failure(t, x, raised=e) from None
        if not math.isfinite(u):
            raise self.failure(t, x, torque=u)
        return u

    def kernel_spec(self) -> KernelSpec:
        """Kind :data:`KIND_COMPILED`, ``data`` = your data, ``function`` = the dispatcher."""
        return KernelSpec(kind=KIND_COMPILED, data=self.data, function=self.function)

    # ------------------------------------------------------------------ helpers
    @property
    def reference(self) -> str:
        """``module:qualname`` of the function (what :func:`resolve` imports)."""
        f = self.function
        return f"{f.py_func.__module__}:{f.py_func.__qualname__}"

    def source_digest(self) -> str:
        """SHA-256 of the file that defines the function (hex), so that a stored result of an
        edited controller is not mistaken for a current one; of its source text if the file
        cannot be read."""
        py = self.function.py_func
        try:
            with open(inspect.getsourcefile(py) or "", "rb") as fh:
                return hashlib.sha256(fh.read()).hexdigest()
        except (OSError, TypeError):
            return hashlib.sha256(inspect.getsource(py).encode()).hexdigest()

    def failure(
        self,
        t: float,
        x: Sequence[float],
        torque: float | None = None,
        raised: BaseException | None = None,
    ) -> ControllerError:
        """The one error of a run in which this controller failed at ``(t, x)``."""
        x = [float(v) for v in x]
        where = f"at t = {t:.6g} s, x = ({', '.join(f'{v:.6g}' for v in x)})"
        if raised is not None:
            what = f"raised {type(raised).__name__}: {_first_line(raised)}"
        elif torque is not None:
            what = f"returned a non-finite torque ({torque})"
        else:
            what = "failed"
        return ControllerError(f"controller {self.name!r} {what} {where}")

    def diagnose(self, t: float, x: Sequence[float]) -> ControllerError:
        """Re-evaluate the function at ``(t, x)`` in Python (where the compiled engine saw it
        fail) and return the error that explains it."""
        try:
            self(t, np.asarray(x, dtype=np.float64))
        except ControllerError as e:
            return e
        return ControllerError(
            f"controller {self.name!r} raised or returned a non-finite torque inside the "
            f"compiled engine near t = {t:.6g} s"
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Compiled):
            return NotImplemented
        return (
            self.function is other.function
            and self.name == other.name
            and np.array_equal(self.data, other.data)
        )

    def __hash__(self) -> int:
        return hash((id(self.function), self.name, self.data.tobytes()))

    def __repr__(self) -> str:
        vals = ", ".join(f"{v:g}" for v in self.data)
        return f"Compiled({self.reference}, data=[{vals}], name={self.name!r})"


def resolve(reference: str) -> Any:
    """The numba function named ``"module:function"`` (an importable module path; the part
    after the colon may be dotted, ``module:Class.attr``).

    Raises
    ------
    ControllerError
        Malformed reference, module not importable, or no such attribute.
    """
    mod, sep, attr = str(reference).partition(":")
    if not sep or not mod or not attr:
        raise ControllerError(f"controller reference must be module:function, got {reference!r}")
    try:
        obj: Any = importlib.import_module(mod)
    except ImportError as e:
        raise ControllerError(f"controller {reference!r}: cannot import {mod!r}: {e}") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ControllerError(f"controller {reference!r}: {mod} has no {attr!r}") from None
    return obj


def compiled_family(
    name: str,
    function: Any,
    parameters: Sequence[Any],
    to_data: Callable[..., Sequence[float]] | None = None,
    label: str | None = None,
    doc: str = "",
):
    """A :class:`~acrobot.controllers.registry.Family` of :class:`Compiled` controllers of
    ``function``, for :func:`~acrobot.controllers.registry.register` (and so ``tune``).

    Parameters
    ----------
    name : str
        Registry key.
    function : numba dispatcher
        The torque law (module docstring).
    parameters : sequence of Parameter
        The tunable parameters, in vector order.
    to_data : callable, optional
        ``to_data(params, **values) -> data``: the ``data`` vector from the plant and the
        parameter values; default the values in parameter order.
    label, doc : str, optional

    Returns
    -------
    Family
    """
    from .registry import Family

    params_t = tuple(parameters)
    names = tuple(p.name for p in params_t)

    def build(plant, **values: float) -> Compiled:
        data = to_data(plant, **values) if to_data is not None else [values[n] for n in names]
        return Compiled(function, data, name=name)

    return Family(name, label or name, doc or f"user controller {name}", params_t, build)
