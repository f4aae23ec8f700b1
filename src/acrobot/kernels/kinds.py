"""The controller kinds of the kernels: one compiled scalar torque per kind, the registry
:data:`CONTROL_KINDS`, the dispatch :func:`_control` (the one place that lists the kinds) and
the packing of controllers into the kernels' arrays (:mod:`acrobot.kernels`, "Adding a
controller kind")."""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..controllers.base import Saturated
from ..controllers.com_sip import _comsip
from ..controllers.compiled import KIND_COMPILED
from ..controllers.energy import _kernel as _ctrl_energy_lqr
from ..controllers.lqr import _lqr
from ..controllers.pfl import _kernel as _ctrl_ncpfl
from ..controllers.spong import _kernel as _ctrl_spong
from ..controllers.switching import _kernel as _ctrl_comsip_then_lqr
from .user import _compiled_spec, _ctrl_compiled

#: Kind of the passive plant (no controller, τa = 0).
KIND_PASSIVE = 0


# ------------------------------------------------------------------ controller kinds
@jit
def _ctrl_passive(data, t, thp, tha, dthp, dtha):
    """Kind 0: no controller, ``τa = 0``."""
    return 0.0


@jit
def _ctrl_comsip(data, t, thp, tha, dthp, dtha):
    """Kind 1, :class:`~acrobot.controllers.ComSip`, eq. (6)–(28). ``data`` =
    ``[p (9), Kpθ, Kdθ, Kpr, Kdr, variant code, θdes, rdes]``."""
    return _comsip(
        data[0:9],
        data[9],
        data[10],
        data[11],
        data[12],
        int(data[13]),
        data[14],
        data[15],
        thp,
        tha,
        dthp,
        dtha,
    )[0]


@jit
def _ctrl_lqr(data, t, thp, tha, dthp, dtha):
    """Kind 2, :class:`~acrobot.controllers.LQR`: ``τa = -K x̃``. ``data`` = ``K (4)``."""
    return _lqr(data[0:4], thp, tha, dthp, dtha)


#: The registry: kind -> (name, compiled scalar torque ``(data, t, θp, θa, θ̇p, θ̇a) -> τa``).
#: Every entry must also have its branch in :func:`_control` (module docstring).
CONTROL_KINDS = {
    KIND_PASSIVE: ("passive", _ctrl_passive),
    1: ("comsip", _ctrl_comsip),
    2: ("lqr", _ctrl_lqr),
    3: ("spong", _ctrl_spong),
    4: ("ncpfl", _ctrl_ncpfl),
    5: ("comsip_then_lqr", _ctrl_comsip_then_lqr),
    6: ("energy_lqr", _ctrl_energy_lqr),
    KIND_COMPILED: ("compiled", _ctrl_compiled),
}


@jit
def _control(kind, data, t, thp, tha, dthp, dtha):
    """Torque [N m] of controller ``kind`` with parameters ``data`` at ``(t, x)``.

    The one place that lists the kinds of :data:`CONTROL_KINDS`. An unknown kind gives NaN,
    which flags the row as diverged (the Python side rejects unknown kinds before that).
    """
    if kind == 1:
        return _ctrl_comsip(data, t, thp, tha, dthp, dtha)
    elif kind == 2:
        return _ctrl_lqr(data, t, thp, tha, dthp, dtha)
    elif kind == 3:
        return _ctrl_spong(data, t, thp, tha, dthp, dtha)
    elif kind == 4:
        return _ctrl_ncpfl(data, t, thp, tha, dthp, dtha)
    elif kind == 5:
        return _ctrl_comsip_then_lqr(data, t, thp, tha, dthp, dtha)
    elif kind == 6:
        return _ctrl_energy_lqr(data, t, thp, tha, dthp, dtha)
    elif kind == KIND_COMPILED:
        return _ctrl_compiled(data, t, thp, tha, dthp, dtha)
    elif kind == KIND_PASSIVE:
        return _ctrl_passive(data, t, thp, tha, dthp, dtha)
    return math.nan


def controller_spec(controller) -> tuple[int, np.ndarray, float] | None:
    """``(kind, data, limit)`` of a controller the kernels can run, else ``None``.

    ``None`` (no controller) is the passive kind 0. A controller qualifies when its
    ``kernel_spec()`` names a kind of :data:`CONTROL_KINDS`; a :class:`Saturated` around a
    controller without one does not.
    """
    if controller is None:
        return KIND_PASSIVE, np.zeros(1), math.inf
    get = getattr(controller, "kernel_spec", None)
    if get is None:
        return None
    try:
        spec = get()
    except AttributeError:  # e.g. Saturated around a plain callable
        if isinstance(controller, Saturated):
            return None
        raise
    kind = int(spec.kind)
    if kind not in CONTROL_KINDS:
        return None
    data = np.ascontiguousarray(spec.data, dtype=np.float64).ravel()
    if kind == KIND_COMPILED:
        return _compiled_spec(controller, spec, data)
    return kind, data, float(spec.limit)


def pack_specs(
    specs: list[tuple[int, np.ndarray, float]], torque_limit: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The kernels' controller arrays from :func:`controller_spec` tuples: ``kinds`` (C,)
    int64, ``data`` (C, m) float64 (each row zero-padded to the longest) and ``lims`` (C,)
    [N m], each controller's limit combined with the run-wide ``torque_limit``."""
    m = max(s[1].size for s in specs)
    kinds = np.array([s[0] for s in specs], dtype=np.int64)
    data = np.zeros((len(specs), m))
    for i, s in enumerate(specs):
        data[i, : s[1].size] = s[1]
    lims = np.array([min(s[2], torque_limit) for s in specs], dtype=np.float64)
    return kinds, data, lims
