"""Kind 7, a user's own compiled function (:class:`~acrobot.controllers.Compiled`), called
through its native address (:mod:`acrobot.kernels`, "A user's function (kind 7)"): the
packed data row, the call with numba's calling convention, and the error raised after a run."""

from __future__ import annotations

import math

import numpy as np
from numba import types
from numba.extending import intrinsic

from .._jit import jit
from ..controllers.base import Layout, Sampled, Saturated
from ..controllers.compiled import KIND_COMPILED, Compiled, ControllerError, user_signature
from .spec import ControllerRow

#: Kind 7, a user's function (:class:`~acrobot.controllers.Compiled`): the head of its
#: packed ``data`` row, the user's data following it. ``address``: the native entry address
#: of the user's compiled function (exact in a float64); ``length``: of the user's data;
#: ``failure``: the failure record, written by the kernel (0 none, 1 non-finite torque,
#: 2 raised), with the time ``t`` [s] and the state ``x`` at the first failure;
#: ``stateful``: 1 if the function takes the row's state after its data, else 0.
HEAD_LAYOUT = Layout("address", "length", "failure", "t", ("x", 4), "stateful")
_C_ADDR = HEAD_LAYOUT.offset("address")
_C_LEN = HEAD_LAYOUT.offset("length")
_C_CODE = HEAD_LAYOUT.offset("failure")
_C_T = HEAD_LAYOUT.offset("t")
_C_X = HEAD_LAYOUT.offset("x")
_C_STATEFUL = HEAD_LAYOUT.offset("stateful")
_C_DATA = HEAD_LAYOUT.size  # the user's data from here on

_USER_ARGS = user_signature().args
_STATEFUL_ARGS = user_signature(stateful=True).args


def _user_call_codegen(argtys):
    """The code of a call, with numba's calling convention, of the function whose native
    address is the first argument and whose arguments ``argtys`` are the others."""

    def codegen(context, builder, signature, args):
        fnty = context.call_conv.get_function_type(types.float64, argtys)
        ptr = builder.inttoptr(args[0], fnty.as_pointer())
        status, res = context.call_conv.call_function(
            builder, ptr, types.float64, argtys, list(args[1:])
        )
        return context.make_tuple(builder, signature.return_type, [res, status.is_ok])

    return codegen


@intrinsic
def _call_user(typingctx, addr, data, t, thp, tha, dthp, dtha):
    """Call the compiled function at native address ``addr`` with numba's own calling
    convention (the one every ``@njit`` function is compiled for, which returns a status
    instead of unwinding): ``(τa, ok)``, ``ok`` False if the function raised (then τa is
    meaningless). Nothing of the function is known at compile time, so the kernel that calls
    it is compiled, and cached, once for every user function."""
    if data != _USER_ARGS[0]:
        return None
    sig = types.Tuple((types.float64, types.boolean))(types.int64, *_USER_ARGS)
    return sig, _user_call_codegen(list(_USER_ARGS))


@intrinsic
def _call_user_stateful(typingctx, addr, data, state, t, thp, tha, dthp, dtha):
    """:func:`_call_user` for a stateful function ``f(data, state, t, θp, θa, θ̇p, θ̇a)``."""
    if data != _STATEFUL_ARGS[0] or state != _STATEFUL_ARGS[1]:
        return None
    sig = types.Tuple((types.float64, types.boolean))(types.int64, *_STATEFUL_ARGS)
    return sig, _user_call_codegen(list(_STATEFUL_ARGS))


@jit
def _ctrl_compiled(data, state, t, thp, tha, dthp, dtha):
    """Kind 7, :class:`~acrobot.controllers.Compiled`: the user's function through its
    address, with the row's ``state`` if it is stateful. A non-finite torque or an exception
    gives NaN (the row then stops as diverged) and, the first time, the failure record in
    ``data`` (layout above; :func:`raise_failures` turns it into the error)."""
    n = int(data[_C_LEN])
    user = data[_C_DATA : _C_DATA + n]
    if data[_C_STATEFUL] != 0.0:
        r = _call_user_stateful(int(data[_C_ADDR]), user, state, t, thp, tha, dthp, dtha)
    else:
        r = _call_user(int(data[_C_ADDR]), user, t, thp, tha, dthp, dtha)
    u = r[0]
    if r[1] and math.isfinite(u):
        return u
    if data[_C_CODE] == 0.0:  # racing rows may both write: raise_failures re-checks
        data[_C_CODE] = 1.0 if r[1] else 2.0
        data[_C_T] = t
        data[_C_X] = thp
        data[_C_X + 1] = tha
        data[_C_X + 2] = dthp
        data[_C_X + 3] = dtha
    return math.nan


class _CompiledSpec(ControllerRow):
    """The :class:`ControllerRow` of a user's function, with the :class:`Compiled` that
    explains its failures (``.controller``)."""

    controller: Compiled


def _compiled_spec(controller, spec, data: np.ndarray) -> _CompiledSpec:
    """The packed :class:`ControllerRow` of a user's function (layout at
    :func:`_ctrl_compiled`): its native address, the data length, an empty failure record,
    whether it is stateful, the data; its state and period."""
    inner = controller
    while isinstance(inner, Saturated | Sampled):
        inner = inner.inner
    fn = spec.function
    s0, period = spec.state0, spec.period
    user = inner if isinstance(inner, Compiled) else None
    if user is None or user.function is not fn:  # a hand-made KernelSpec: Compiled checks it
        user = Compiled(fn, data, name=getattr(user, "name", ""), state0=s0, period=period)
    args = _STATEFUL_ARGS if user.stateful else _USER_ARGS  # type: ignore[attr-defined]
    cres = fn.overloads[args]  # Compiled compiled it
    addr = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
    if not 0 < addr < 2**53:  # user-space addresses are below 2**47 on every 64-bit OS
        raise ControllerError(f"controller {user.name!r}: unusable function address {addr:#x}")
    packed = np.zeros(_C_DATA + data.size)
    packed[_C_ADDR] = float(addr)
    packed[_C_LEN] = float(data.size)
    packed[_C_STATEFUL] = 1.0 if user.stateful else 0.0  # type: ignore[attr-defined]
    packed[_C_DATA:] = data
    out = _CompiledSpec(KIND_COMPILED, packed, float(spec.torque_limit), s0, period)
    out.controller = user
    return out


def raise_failures(specs: list, data: np.ndarray) -> None:
    """After a kernel ran the controllers ``specs`` packed into ``data`` (:func:`pack_specs`):
    raise the :class:`ControllerError` of the first user function that failed in it (a
    non-finite torque or an exception; the message names the controller, the time, the state
    and the exception). A no-op for the built-in kinds.

    Raises
    ------
    ControllerError
    """
    for i, s in enumerate(specs):
        if s[0] == KIND_COMPILED and data[i, _C_CODE] != 0.0:
            t = float(data[i, _C_T])
            x = data[i, _C_X : _C_X + 4].copy()
            raise s.controller.diagnose(t, x)
