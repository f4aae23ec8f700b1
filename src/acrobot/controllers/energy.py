r"""``EnergyLQR``: Xin and Kaneda's energy-based swing-up, handing over to LQR near upright.

Xin, X. and Kaneda, M. (2007), "Analysis of the energy-based swing-up control of the
Acrobot", Int. J. Robust Nonlinear Control 17(16), 1503–1524. In this package's convention
(upright ``x = 0``, ``θa`` relative, the plant ``M q̈ + b = (0, τ)`` of eq. (1)–(3), with
``E = T + V`` and ``V = 0`` at the base height, so that upright at rest has
``E_r = g (mp lcp + ma (lp + lca))`` and hanging at rest ``-E_r``):

The Lyapunov function ``W = ½ (E − E_r)² + ½ k_D θ̇a² + ½ k_P θa²`` has, along the plant,
``Ẇ = θ̇a [(E − E_r) τ + k_D θ̈a + k_P θa]`` (the passive joint does no work, ``Ė = θ̇a τ``),
and ``θ̈a = (Mpa bp − Mpp ba + Mpp τ) / Δ`` with ``Δ = Mpp Maa − Mpa²``. Asking the bracket
to be ``−k_V θ̇a`` gives the law

    τ = −(k_V θ̇a + k_P θa) Δ − k_D (Mpa bp − Mpp ba)   /   ((E − E_r) Δ + k_D Mpp),

so that ``Ẇ = −k_V θ̇a² ≤ 0``. Its conditions, computed from the parameters by
:func:`gain_bounds`:

- **k_D > k_D,min = 2 E_r max over θa of Δ/Mpp.** ``E ≥ −E_r`` everywhere, so
  ``E − E_r ≥ −2 E_r`` and the denominator is positive on the whole state space (a
  sufficient, state-independent form of Xin and Kaneda's condition).
- **k_P > k_P,min.** At rest, an equilibrium of the closed loop needs ``bp = 0`` (the CoM
  above or below the base: ``bp`` is then the passive joint's gravity torque) and
  ``τ = ba`` (the torque that holds the elbow against gravity); with the law this is
  ``k_P θa = (E_r − V) ba``. ``k_P,min`` is the largest ``(E_r − V) ba / θa`` over that curve
  with ``θa ≠ 0``: above it the only equilibria at rest are the straight ones, upright and
  hanging (Xin and Kaneda's condition excluding undesired equilibria, here evaluated
  numerically on the curve ``bp = 0``).
- **k_V > 0.**

The hybrid rules:

- hanging straight at rest is still an equilibrium (``E = −E_r``, ``θa = 0``): it is the
  only state with ``E`` this low, so a *kick* of ``kick`` N m is applied while
  ``E < −E_r + kick_energy``, which pushes the state off it (a stateless rule: it is
  decided afresh at every call);
- LQR (:class:`~acrobot.controllers.LQR`, weights ``Q``, ``R``) takes over inside
  ``x̃ᵀ S x̃ < threshold``; the switch is stateless like :class:`ComSipThenLQR`'s.

``θa`` enters ``W`` wrapped to (−π, π] (the energy argument is about the shape, not the
number of turns), so the law is discontinuous only at ``θa = ±π``.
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

__all__ = ["EnergyLQR", "gain_bounds"]

_LP, _LA, _LCP, _LCA, _MP, _MA, _IP, _IA, _G = range(9)

#: The compiled engine's kind of this controller.
KIND = Kind.ENERGY_LQR
#: Kind 6's packed ``kernel_spec().data``: ``[p (9), K (4), S (16)]`` (:class:`LQRCatch`),
#: then the gains of ``W``, the LQR threshold and the kick.
LAYOUT = catch_layout("k_p", "k_d", "k_v", "threshold", "kick", "kick_energy")
_D_P, _D_P_END = LAYOUT.span("p")
_D_K, _D_K_END = LAYOUT.span("K")
_D_S, _D_S_END = LAYOUT.span("S")
_D_KP = LAYOUT.offset("k_p")
_D_KD = LAYOUT.offset("k_d")
_D_KV = LAYOUT.offset("k_v")
_D_THRESHOLD = LAYOUT.offset("threshold")
_D_KICK = LAYOUT.offset("kick")
_D_KICK_ENERGY = LAYOUT.offset("kick_energy")


@jit
def _xk(p, kp, kd, kv, kick, kick_energy, thp, tha, dthp, dtha):
    """Torque [N m] of the Xin–Kaneda swing-up law with the hanging-rest kick (docstring)."""
    mpp, mpa, maa = mass_jit(p, thp, tha)  # (1)
    bp, ba = bias_jit(p, thp, tha, dthp, dtha)  # (1)
    kin, pot = energy_jit(p, thp, tha, dthp, dtha)
    e_r = (p[_MP] * p[_LCP] + p[_MA] * (p[_LP] + p[_LCA])) * p[_G]
    de = kin + pot - e_r
    if de < -2.0 * e_r + kick_energy:
        return kick
    delta = mpp * maa - mpa * mpa
    wa = _wrap(tha)
    num = -(kv * dtha + kp * wa) * delta - kd * (mpa * bp - mpp * ba)
    return num / (de * delta + kd * mpp)


@jit
def kernel(data, t, thp, tha, dthp, dtha):
    """Compiled twin, kind 6, ``data`` laid out as :data:`LAYOUT`."""
    if _cost(data[_D_S:_D_S_END], thp, tha, dthp, dtha) < data[_D_THRESHOLD]:
        return _lqr(data[_D_K:_D_K_END], thp, tha, dthp, dtha)
    return _xk(data[_D_P:_D_P_END], data[_D_KP], data[_D_KD], data[_D_KV], data[_D_KICK],
               data[_D_KICK_ENERGY], thp, tha, dthp, dtha)  # fmt: skip


def _upright_energy(params: AcrobotParams) -> float:
    return params.g * (params.mp * params.lcp + params.ma * (params.lp + params.lca))


def gain_bounds(params: AcrobotParams, n: int = 20001) -> dict[str, float]:
    """Lower bounds of Xin and Kaneda's conditions for ``params`` (module docstring).

    Parameters
    ----------
    params : AcrobotParams
    n : int
        Points of the grids over ``θa`` in (−π, π) on which the maxima are taken.

    Returns
    -------
    dict
        ``k_D_min`` [J² s²] (``2 E_r max Δ/Mpp``), ``k_P_min`` [J²] (the largest
        ``(E_r − V) ba / θa`` on the curve ``bp = 0`` at rest, ``θa ≠ 0``, or 0 if that is
        negative), ``E_r`` [J].
    """
    p = params.as_array()
    e_r = _upright_energy(params)
    tha = np.linspace(-math.pi, math.pi, n)[1:-1]
    ratio = [
        (lambda m: (m[0] * m[2] - m[1] * m[1]) / m[0])(mass_jit(p, 0.0, float(a))) for a in tha
    ]
    kd_min = 2.0 * e_r * max(ratio)
    # on bp = 0 at rest the CoM is on the vertical through the base: for each θa the two
    # solutions θp are where the CoM is straight above and straight below the base
    a1 = params.mp * params.lcp + params.ma * params.lp
    a2 = params.ma * params.lca
    kp_min = 0.0
    for a in tha:
        if abs(a) < 1e-9:
            continue
        phi = math.atan2(a2 * math.sin(a), a1 + a2 * math.cos(a))  # CoM direction offset
        for thp in (-phi, math.pi - phi):
            _, pot = energy_jit(p, thp, float(a), 0.0, 0.0)
            _, ba = bias_jit(p, thp, float(a), 0.0, 0.0)
            kp_min = max(kp_min, (e_r - pot) * ba / a)
    return {"k_D_min": float(kd_min), "k_P_min": float(kp_min), "E_r": float(e_r)}


@dataclass(frozen=True)
class EnergyLQR(LQRCatch):
    """Xin–Kaneda energy swing-up far from upright, LQR near it, ``ctrl(t, x) -> τa`` [N m].

    Parameters
    ----------
    params : AcrobotParams
        The model the controller believes in.
    k_p, k_d, k_v : float
        Gains of ``W`` [J², J² s², J² s]; must exceed :func:`gain_bounds` (``k_v > 0``).
        Defaults: twice the bounds of the paper's plant, and ``k_v = 1e4``.
    threshold : float
        LQR takes over when ``x̃ᵀ S x̃ < threshold``.
    kick : float
        Torque [N m] applied near hanging at rest (``E < −E_r + kick_energy``).
    kick_energy : float
        Width of that energy band [J], ≥ 0 (0 disables the kick).
    Q, R : optional
        LQR weights (default ``diag(10, 10, 1, 1)``, 1).

    Raises
    ------
    ValueError
        A gain below its bound, a non-finite value, or a negative band.
    """

    params: AcrobotParams
    k_p: float | None = None
    k_d: float | None = None
    k_v: float = 1e4
    threshold: float = 500.0
    kick: float = 20.0
    kick_energy: float = 1.0
    Q: np.ndarray | None = None
    R: float | None = None

    def __post_init__(self) -> None:
        b = gain_bounds(self.params)
        kp = 2.0 * b["k_P_min"] + 1.0 if self.k_p is None else float(self.k_p)
        kd = 2.0 * b["k_D_min"] if self.k_d is None else float(self.k_d)
        object.__setattr__(self, "k_p", kp)
        object.__setattr__(self, "k_d", kd)
        for name in ("k_p", "k_d", "k_v", "threshold", "kick", "kick_energy"):
            v = float(getattr(self, name))
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v}")
            object.__setattr__(self, name, v)
        if not kd > b["k_D_min"]:
            raise ValueError(f"k_d must exceed k_D_min = {b['k_D_min']:.6g}, got {self.k_d:g}")
        if not kp > b["k_P_min"]:
            raise ValueError(f"k_p must exceed k_P_min = {b['k_P_min']:.6g}, got {self.k_p:g}")
        if not self.k_v > 0:
            raise ValueError(f"k_v must be positive, got {self.k_v:g}")
        if self.kick_energy < 0:
            raise ValueError(f"kick_energy must be >= 0, got {self.kick_energy:g}")
        self._pack_with_lqr(LAYOUT, k_p=kp, k_d=kd, k_v=self.k_v, threshold=self.threshold,
                            kick=self.kick, kick_energy=self.kick_energy)  # fmt: skip
        object.__setattr__(self, "bounds", b)

    def __call__(self, t: float, x: np.ndarray) -> float:
        """Elbow torque [N m] at state ``x`` (shape (4,))."""
        x = np.asarray(x, dtype=float)
        return float(kernel(self._data, t, x[0], x[1], x[2], x[3]))

    def lyapunov(self, x: np.ndarray) -> float:
        """``W(x)`` of the module docstring [J²]."""
        x = np.asarray(x, dtype=float)
        kin, pot = energy_jit(self.params.as_array(), x[0], x[1], x[2], x[3])
        de = kin + pot - _upright_energy(self.params)
        wa = float(_wrap(x[1]))
        k_p, k_d = float(self.k_p or 0.0), float(self.k_d or 0.0)  # floats after __post_init__
        return 0.5 * de * de + 0.5 * k_d * x[3] ** 2 + 0.5 * k_p * wa * wa

    def kernel_spec(self) -> KernelSpec:
        """Kind 6, data laid out as :data:`LAYOUT`."""
        return KernelSpec(kind=KIND, data=self._data.copy())
