"""The controller kinds of the kernels: the registry :data:`KIND_MODULES` (one entry per
built-in kind: its module, with its kind, data layout and compiled scalar torque), the
table :data:`CONTROL_KINDS`, the dispatch :func:`_control` and the packing of controllers
into the kernels' arrays (:mod:`acrobot.kernels`, "Adding a controller kind")."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._jit import jit
from ..controllers import com_sip, energy, lqr, pfl, spong, switching
from ..controllers.base import Kind, Sampled, Saturated
from .spec import ControllerRow
from .user import _compiled_spec, _ctrl_compiled

#: Kind of the passive plant (no controller, τa = 0): :attr:`Kind.PASSIVE` as an integer.
KIND_PASSIVE = int(Kind.PASSIVE)
# the kinds as plain integers, for the compiled dispatch here and the SIMD block
# (acrobot.batch.simd.block imports them; numba folds module-level ints)
_COMSIP = int(Kind.COMSIP)
_LQR = int(Kind.LQR)
_SPONG = int(Kind.SPONG)
_NCPFL = int(Kind.NCPFL)
_COMSIP_THEN_LQR = int(Kind.COMSIP_THEN_LQR)
_ENERGY_LQR = int(Kind.ENERGY_LQR)
_COMPILED = int(Kind.COMPILED)


@jit
def _ctrl_passive(data, t, thp, tha, dthp, dtha):
    """Kind 0: no controller, ``τa = 0``."""
    return 0.0


#: The registry of the built-in kinds: their modules, each with its ``KIND``
#: (:class:`~acrobot.controllers.base.Kind`), its data ``LAYOUT`` and its compiled torque
#: ``kernel(data, t, θp, θa, θ̇p, θ̇a) -> τa``. A kind's module here also needs its branch in
#: :func:`_control` (module docstring).
KIND_MODULES = (com_sip, lqr, spong, pfl, switching, energy)

_ctrl_comsip = com_sip.kernel
_ctrl_lqr = lqr.kernel
_ctrl_spong = spong.kernel
_ctrl_ncpfl = pfl.kernel
_ctrl_comsip_then_lqr = switching.kernel
_ctrl_energy_lqr = energy.kernel

#: kind -> (name, compiled scalar torque ``(data, t, θp, θa, θ̇p, θ̇a) -> τa``, or
#: ``(data, state, t, θp, θa, θ̇p, θ̇a) -> τa`` for a stateful kind, see
#: :data:`STATEFUL_KINDS`): the passive plant, the kinds of :data:`KIND_MODULES` and a user's
#: function.
CONTROL_KINDS = {
    KIND_PASSIVE: ("passive", _ctrl_passive),
    **{int(m.KIND): (m.KIND.name.lower(), m.kernel) for m in KIND_MODULES},
    _COMPILED: ("compiled", _ctrl_compiled),
}

#: kind -> the packed data layout of its ``kernel_spec().data`` (the built-in kinds').
LAYOUTS = {int(m.KIND): m.LAYOUT for m in KIND_MODULES}


#: Kinds whose compiled torque takes the row's state (after ``data``): a user's function
#: (stateful or not: it decides, :mod:`acrobot.controllers.compiled`).
STATEFUL_KINDS = frozenset({_COMPILED})


@jit
def _control(kind, data, state, t, thp, tha, dthp, dtha):
    """Torque [N m] of controller ``kind`` with parameters ``data`` and the row's ``state``
    (float64 (s,), updated in place by a stateful kind) at ``(t, x)``: one control update.

    The one place that lists the kinds of :data:`CONTROL_KINDS`. An unknown kind gives NaN,
    which flags the row as diverged (the Python side rejects unknown kinds before that).
    """
    if kind == _COMSIP:
        return _ctrl_comsip(data, t, thp, tha, dthp, dtha)
    elif kind == _LQR:
        return _ctrl_lqr(data, t, thp, tha, dthp, dtha)
    elif kind == _SPONG:
        return _ctrl_spong(data, t, thp, tha, dthp, dtha)
    elif kind == _NCPFL:
        return _ctrl_ncpfl(data, t, thp, tha, dthp, dtha)
    elif kind == _COMSIP_THEN_LQR:
        return _ctrl_comsip_then_lqr(data, t, thp, tha, dthp, dtha)
    elif kind == _ENERGY_LQR:
        return _ctrl_energy_lqr(data, t, thp, tha, dthp, dtha)
    elif kind == _COMPILED:
        return _ctrl_compiled(data, state, t, thp, tha, dthp, dtha)
    elif kind == KIND_PASSIVE:
        return _ctrl_passive(data, t, thp, tha, dthp, dtha)
    return math.nan


def controller_spec(controller) -> ControllerRow | None:
    """The :class:`ControllerRow` of a controller the kernels can run, else ``None``.

    ``None`` (no controller) is the passive kind 0. A controller qualifies when its
    ``kernel_spec()`` names a kind of :data:`CONTROL_KINDS`; a :class:`Saturated` around a
    controller without one does not.
    """
    if controller is None:
        return ControllerRow(KIND_PASSIVE, np.zeros(1), math.inf, np.zeros(0), 1)
    get = getattr(controller, "kernel_spec", None)
    if get is None:
        return None
    try:
        spec = get()
    except AttributeError:  # e.g. Saturated around a plain callable
        if isinstance(controller, Saturated | Sampled):
            return None
        raise
    kind = int(spec.kind)
    if kind not in CONTROL_KINDS:
        return None
    data = np.ascontiguousarray(spec.data, dtype=np.float64).ravel()
    if kind == _COMPILED:
        return _compiled_spec(controller, spec, data)
    s0 = np.ascontiguousarray(getattr(spec, "state0", np.zeros(0)), dtype=np.float64).ravel()
    return ControllerRow(kind, data, float(spec.torque_limit), s0, int(getattr(spec, "period", 1)))


class Packed(NamedTuple):
    """The kernels' controller arrays (:func:`pack_specs`)."""

    kinds: np.ndarray  # (C,) int64
    data: np.ndarray  # (C, m) float64, each row zero-padded to the longest
    lims: np.ndarray  # (C,) [N m], each controller's limit with the run-wide one
    periods: np.ndarray  # (C,) int64 control periods [steps]
    state0: np.ndarray  # (C, s) float64 initial states, zero-padded (s = 0: all stateless)


def pack_specs(specs: list[ControllerRow], torque_limit: float) -> Packed:
    """The kernels' controller arrays from :func:`controller_spec` rows (:class:`Packed`),
    each controller's limit combined with the run-wide ``torque_limit`` [N m]."""
    m = max(s.data.size for s in specs)
    kinds = np.array([s.kind for s in specs], dtype=np.int64)
    data = np.zeros((len(specs), m))
    for i, s in enumerate(specs):
        data[i, : s.data.size] = s.data
    lims = np.array([min(s.torque_limit, torque_limit) for s in specs], dtype=np.float64)
    periods = np.array([s.period for s in specs], dtype=np.int64)
    state0 = np.zeros((len(specs), max(s.state0.size for s in specs)))
    for i, s in enumerate(specs):
        state0[i, : s.state0.size] = s.state0
    return Packed(kinds, data, lims, periods, state0)


def initial_states(specs: list[ControllerRow], c_idx: np.ndarray) -> np.ndarray:
    """Each row's controller state at its start, shape (N, s) float64: a copy of the
    ``state0`` of its controller ``specs[c_idx[i]]``, zero-padded to the longest (s = 0 when
    every controller is stateless)."""
    s = max(sp.state0.size for sp in specs)
    out = np.zeros((np.asarray(c_idx).shape[0], s))
    if s:
        for c, sp in enumerate(specs):
            out[np.asarray(c_idx) == c, : sp.state0.size] = sp.state0
    return out
