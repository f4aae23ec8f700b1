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

Stateful controllers and a control period
-----------------------------------------
A controller that keeps state between its updates (a planner warm-started from its last
plan, a filter, a counter) declares it: ``Compiled(f, data, state0=s0)`` with a function of
one more argument, the state vector, which it updates **in place**::

    @numba.njit(cache=True)
    def f(data, state, t, thp, tha, dthp, dtha):   # state: float64[::1], mutated in place
        state[0] += 1.0                              # e.g. count the updates
        return ...

The contract, the same on every engine (the Python path, the exact kernel, the SIMD kernel
where the kind has a lane form, and every protocol built on them):

- each row of a run has its own float64 state vector, a copy of ``state0`` (shape (s,)),
  set at the start of the row and again at every reset of a protocol (RealAIGym's global
  test resets the plant mid-episode); it survives the engine's time blocks (a long run is
  cut into several compiled calls: the state goes from one to the next);
- the function is called once per control update with that row's state, and may read and
  write it; nothing else touches it. A controller that needs its first state computed from
  ``x`` keeps a flag in its state (``state0 = [0, ...]``, set to 1 at its first update);
- ``period=k`` (an integer >= 1, default 1): the torque is computed at the integration steps
  ``0, k, 2k, ...`` (times ``0, k dt, ...``) and held in between, as a controller sampled at
  ``1 / (k dt)`` Hz; the last sample of a run (``t_final``) is an update only when its step
  index is a multiple of ``k``. A stateful controller is updated exactly at these steps;
- the Python path is the same: ``ctrl(t, x)`` is one update (it updates the controller's
  own state), ``ctrl.reset()`` restores ``state0`` (``simulate`` and every Python loop call it
  at the start of a run and at a protocol's reset), and ``ctrl.control_period`` is the
  period they honour. The Python path and the compiled engines give the same results.

The stateless signature keeps working (its state is empty); the built-in kinds are
stateless controllers of period 1 unless wrapped.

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
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import KernelSpec, Kind

__all__ = [
    "Compiled",
    "ControllerError",
    "KIND_COMPILED",
    "SIGNATURE_TEXT",
    "resolve",
    "compiled_family",
]

#: Kind of the compiled engine that calls a user's function (:mod:`acrobot.kernels`):
#: :attr:`Kind.COMPILED` as a plain integer.
KIND_COMPILED = int(Kind.COMPILED)

#: The signature every user function must compile for, in words.
SIGNATURE_TEXT = "(data: float64[::1], t, thp, tha, dthp, dtha: float64) -> float64"
#: The signature of a stateful user function (the state updated in place), in words.
STATEFUL_SIGNATURE_TEXT = (
    "(data: float64[::1], state: float64[::1], t, thp, tha, dthp, dtha: float64) -> float64"
)


class ControllerError(ValueError):
    """A user-written controller is unusable or failed during a run (message names it)."""


def user_signature(stateful: bool = False):
    """The numba signature of a user function (stateless, or with the state after ``data``)."""
    from numba import types

    arr = types.Array(types.float64, 1, "C")
    f = types.float64
    if stateful:
        return types.float64(arr, arr, f, f, f, f, f)
    return types.float64(arr, f, f, f, f, f)


def _is_stateful(function: Any) -> bool:
    """Whether a user function takes the state: seven parameters instead of six."""
    try:
        return len(inspect.signature(function.py_func).parameters) == 7
    except (TypeError, ValueError, AttributeError):
        return False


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
        ``@numba.njit`` function ``f(data, t, thp, tha, dthp, dtha) -> τa``, or
        ``f(data, state, t, thp, tha, dthp, dtha) -> τa`` for a stateful controller (module
        docstring).
    data : array_like, shape (n,)
        Its parameters, float64 (a read-only copy is kept); may be empty.
    name : str, optional
        Name in messages and tables; default the function's ``__name__``.
    state0 : array_like, shape (s,), optional
        Initial state of a stateful function (float64, finite; a read-only copy is kept);
        default empty.
    period : int
        Control period [integration steps], >= 1 (module docstring).

    Raises
    ------
    ControllerError
        ``function`` is not numba-compiled, does not compile for the signature, or ``data``
        is not a finite 1-D vector.
    """

    function: Any
    data: np.ndarray = field(default_factory=lambda: np.zeros(0))
    name: str = ""
    state0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    period: int = 1
    if TYPE_CHECKING:  # set in __post_init__, not fields
        _call_data: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        from numba.core.dispatcher import Dispatcher

        name = self.name or getattr(self.function, "__name__", type(self.function).__name__)
        object.__setattr__(self, "name", str(name))
        if not isinstance(self.function, Dispatcher):
            raise ControllerError(
                f"controller {self.name!r}: the function must be compiled with @numba.njit "
                f"(got {type(self.function).__name__}); signature {SIGNATURE_TEXT}"
            )
        d = self._vector(self.data, "data")
        # the function is called with a writable twin: a read-only array is another numba
        # type, which would compile the function a second time
        object.__setattr__(self, "_call_data", d.copy())
        object.__setattr__(self, "data", d)
        s0 = self._vector(self.state0, "state0")
        object.__setattr__(self, "state0", s0)
        object.__setattr__(self, "_state", s0.copy())  # the Python path's own state
        period = self.period
        if isinstance(period, bool) or not isinstance(period, (int, np.integer)) or period < 1:
            raise ControllerError(
                f"controller {self.name!r}: period must be a positive integer, got {period!r}"
            )
        object.__setattr__(self, "period", int(period))
        stateful = _is_stateful(self.function)
        object.__setattr__(self, "stateful", stateful)
        text = STATEFUL_SIGNATURE_TEXT if stateful else SIGNATURE_TEXT
        try:
            self.function.compile(user_signature(stateful))
        except Exception as e:  # numba's TypingError and friends: one line, no traceback
            raise ControllerError(
                f"controller {self.name!r}: the function does not compile for {text}: "
                f"{_first_line(e)}"
            ) from None

    def _vector(self, value: Any, what: str) -> np.ndarray:
        """``value`` as a finite, read-only float64 vector, else a :class:`ControllerError`."""
        try:
            v = np.array(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise ControllerError(
                f"controller {self.name!r}: {what} must be numbers, got {value!r}"
            ) from None
        if v.ndim == 0:
            v = v.reshape(1)
        if v.ndim != 1 or not np.all(np.isfinite(v)):
            raise ControllerError(
                f"controller {self.name!r}: {what} must be a finite 1-D vector, got shape {v.shape}"
            )
        v.setflags(write=False)
        return v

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
            if self.stateful:  # type: ignore[attr-defined]
                u = float(self.function(self._call_data, self._state, t, x[0], x[1], x[2], x[3]))  # type: ignore[attr-defined]
            else:
                u = float(self.function(self._call_data, t, x[0], x[1], x[2], x[3]))
        except Exception as e:
            raise self.failure(t, x, raised=e) from None
        if not math.isfinite(u):
            raise self.failure(t, x, torque=u)
        return u

    def reset(self) -> None:
        """Restore the Python path's state to :attr:`state0` (a run's start, a reset)."""
        self._state[:] = self.state0  # type: ignore[attr-defined]

    @property
    def state(self) -> np.ndarray:
        """The Python path's current state (a copy), shape (s,)."""
        return self._state.copy()  # type: ignore[attr-defined]

    @property
    def control_period(self) -> int:
        """The control period [integration steps]."""
        return self.period

    def kernel_spec(self) -> KernelSpec:
        """Kind :data:`KIND_COMPILED`, ``data`` = your data, ``function`` = the dispatcher,
        with the state and the period."""
        return KernelSpec(
            kind=Kind.COMPILED,
            data=self.data,
            function=self.function,
            state0=self.state0,
            period=self.period,
        )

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
        x: Sequence[float] | np.ndarray,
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
            and np.array_equal(self.state0, other.state0)
            and self.period == other.period
        )

    def __hash__(self) -> int:
        return hash((id(self.function), self.name, self.data.tobytes(), self.state0.tobytes(),
                     self.period))  # fmt: skip

    def __repr__(self) -> str:
        vals = ", ".join(f"{v:g}" for v in self.data)
        extra = ""
        if self.state0.size:
            extra += f", state0=[{', '.join(f'{v:g}' for v in self.state0)}]"
        if self.period != 1:
            extra += f", period={self.period}"
        return f"Compiled({self.reference}, data=[{vals}], name={self.name!r}{extra})"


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
    """A :class:`~acrobot.controllers.family.Family` of :class:`Compiled` controllers of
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
    from .family import Family

    params_t = tuple(parameters)
    names = tuple(p.name for p in params_t)

    def build(plant, **values: float) -> Compiled:
        data = to_data(plant, **values) if to_data is not None else [values[n] for n in names]
        return Compiled(function, data, name=name)  # type: ignore[arg-type]  # any sequence

    return Family(name, label or name, doc or f"user controller {name}", params_t, build)
