r"""Spong's energy-shaping swing-up with collocated partial feedback linearisation, handing
over to LQR near upright.

Spong, M. W. (1995), "The swing up control problem for the Acrobot", IEEE Control Systems
Magazine 15(1), 49–55; the form and gains are those of Drake's
``examples/acrobot/spong_controller.h`` (Spong's parameters, ``k_e = 5, k_p = 50, k_d = 5``,
LQR with ``Q = diag(10, 10, 1, 1), R = 1`` once ``x̃ᵀ S x̃ < 1000``, torque saturated at
±20 N m). In this package's convention (upright ``x = 0``):

- collocated PFL: the elbow is made to follow ``θ̈a = y = -k_p θa - k_d θ̇a``; from
  ``q̈ = M⁻¹((0, τ) − b)``, ``θ̈a = -a2 bp + a3 (τ - ba)`` with ``M⁻¹ = [[a1, a2], [a2, a3]]``,
  so ``u_p = (a2 bp + y) / a3 + ba``;
- energy shaping: ``u_e = -k_e (E − E_up) θ̇a``, with ``E_up`` the energy at rest upright,
  so that ``Ė = θ̇a τ`` is driven toward ``E_up``;
- ``τ = u_p + u_e`` far from upright, ``τ = -K x̃`` inside the LQR region; clipped to ±limit.

Difference from Drake: ``θa`` is wrapped to (−π, π] in ``y`` (Drake uses it unwrapped).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import jit
from ..dynamics import bias_jit, energy_jit, mass_jit
from ..params import AcrobotParams
from ._quad import _cost, _wrap
from .base import KernelSpec, Kind
from .lqr import LQRCatch, _lqr, catch_layout

__all__ = ["SpongSwingUp"]

_LP, _LA, _LCP, _LCA, _MP, _MA, _IP, _IA, _G = range(9)

#: The compiled engine's kind of this controller.
KIND = Kind.SPONG
#: Kind 3's packed ``kernel_spec().data``: ``[p (9), K (4), S (16)]`` (:class:`LQRCatch`),
#: then the gains, the LQR threshold and the controller's own torque limit.
LAYOUT = catch_layout("k_e", "k_p", "k_d", "threshold", "limit")
_D_P, _D_P_END = LAYOUT.span("p")
_D_K, _D_K_END = LAYOUT.span("K")
_D_S, _D_S_END = LAYOUT.span("S")
_D_KE = LAYOUT.offset("k_e")
_D_KP = LAYOUT.offset("k_p")
_D_KD = LAYOUT.offset("k_d")
_D_THRESHOLD = LAYOUT.offset("threshold")
_D_LIMIT = LAYOUT.offset("limit")


@jit
def _spong(p, k, s, ke, kp, kd, threshold, limit, thp, tha, dthp, dtha):
    """Torque [N m] of the Spong swing-up / LQR controller (module docstring)."""
    if _cost(s, thp, tha, dthp, dtha) < threshold:
        u = _lqr(k, thp, tha, dthp, dtha)
    else:
        mpp, mpa, maa = mass_jit(p, thp, tha)
        bp, ba = bias_jit(p, thp, tha, dthp, dtha)
        det = mpp * maa - mpa * mpa
        a2 = -mpa / det
        a3 = mpp / det
        kin, pot = energy_jit(p, thp, tha, dthp, dtha)
        e_up = (p[_MP] * p[_LCP] + p[_MA] * (p[_LP] + p[_LCA])) * p[_G]
        u_e = -ke * (kin + pot - e_up) * dtha
        y = -kp * _wrap(tha) - kd * dtha
        u = (a2 * bp + y) / a3 + ba + u_e
    if u > limit:
        return limit
    if u < -limit:
        return -limit
    return u


@jit
def kernel(data, t, thp, tha, dthp, dtha):
    """Compiled twin, kind 3, ``data`` laid out as :data:`LAYOUT`."""
    return _spong(data[_D_P:_D_P_END], data[_D_K:_D_K_END], data[_D_S:_D_S_END], data[_D_KE],
                  data[_D_KP], data[_D_KD], data[_D_THRESHOLD], data[_D_LIMIT],
                  thp, tha, dthp, dtha)  # fmt: skip


@dataclass(frozen=True)
class SpongSwingUp(LQRCatch):
    """Spong's swing-up with LQR hand-over, ``ctrl(t, x) -> τa`` [N m].

    Parameters
    ----------
    params : AcrobotParams
        Model used by the controller.
    k_e : float
        Energy-shaping gain [1/(J s) · N m ... i.e. N m per (J rad/s)].
    k_p, k_d : float
        PD gains of the collocated elbow loop [1/s², 1/s].
    threshold : float
        LQR takes over when ``x̃ᵀ S x̃ < threshold`` (S: LQR's Riccati solution).
    torque_limit : float
        Torque saturation [N m].
    Q, R : optional
        LQR weights (default ``diag(10, 10, 1, 1)``, 1).
    """

    params: AcrobotParams
    k_e: float = 5.0
    k_p: float = 50.0
    k_d: float = 5.0
    threshold: float = 1e3
    torque_limit: float = 20.0
    Q: np.ndarray | None = None
    R: float | None = None

    def __post_init__(self) -> None:
        for name in ("k_e", "k_p", "k_d", "threshold", "torque_limit"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) or (name == "torque_limit" and v == math.inf)):
                raise ValueError(f"{name} must be finite, got {v}")
            object.__setattr__(self, name, v)
        if self.torque_limit <= 0:
            raise ValueError(f"torque_limit must be positive, got {self.torque_limit}")
        self._pack_with_lqr(LAYOUT, k_e=self.k_e, k_p=self.k_p, k_d=self.k_d,
                            threshold=self.threshold, limit=self.torque_limit)  # fmt: skip

    def __call__(self, t: float, x: np.ndarray) -> float:
        """Elbow torque [N m] at state ``x`` (shape (4,))."""
        x = np.asarray(x, dtype=float)
        return float(kernel(self._data, t, x[0], x[1], x[2], x[3]))

    def kernel_spec(self) -> KernelSpec:
        """Kind 3, data laid out as :data:`LAYOUT`."""
        return KernelSpec(kind=KIND, data=self._data.copy())
