r"""``ComSipThenLQR``: the paper's law far from upright, LQR once inside LQR's region.

The obvious engineering fix for the CoM-SIP law's slow, lingering convergence (its
linearisation at upright has two zero eigenvalues): let LQR finish the job once
``x̃ᵀ S x̃ < threshold``. Stateless: the switch is decided afresh at every call, so it
can chatter on the region's edge; tested, not assumed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._jit import jit
from ._quad import _cost
from .base import KernelSpec, Kind, Layout
from .com_sip import LAYOUT as COMSIP_LAYOUT
from .com_sip import ComSip, _comsip
from .lqr import LQR, _lqr

__all__ = ["ComSipThenLQR"]

#: The compiled engine's kind of this controller.
KIND = Kind.COMSIP_THEN_LQR
#: Kind 5's packed ``kernel_spec().data``: the ComSip's own data (its layout), then LQR's
#: ``K`` and ``S`` (row-major) and the threshold.
LAYOUT = Layout(("comsip", COMSIP_LAYOUT), ("K", 4), ("S", 16), "threshold")
_D_P, _D_P_END = LAYOUT.span("comsip.p")
_D_KPT = LAYOUT.offset("comsip.kp_theta")
_D_KDT = LAYOUT.offset("comsip.kd_theta")
_D_KPR = LAYOUT.offset("comsip.kp_r")
_D_KDR = LAYOUT.offset("comsip.kd_r")
_D_VARIANT = LAYOUT.offset("comsip.variant")
_D_TH_DES = LAYOUT.offset("comsip.theta_des")
_D_R_DES = LAYOUT.offset("comsip.r_des")
_D_K, _D_K_END = LAYOUT.span("K")
_D_S, _D_S_END = LAYOUT.span("S")
_D_THRESHOLD = LAYOUT.offset("threshold")


@jit
def kernel(data, t, thp, tha, dthp, dtha):
    """Compiled twin, kind 5, ``data`` laid out as :data:`LAYOUT`; the torque (26) is
    element 0 of :func:`~acrobot.controllers.com_sip._comsip`'s tuple."""
    if _cost(data[_D_S:_D_S_END], thp, tha, dthp, dtha) < data[_D_THRESHOLD]:
        return _lqr(data[_D_K:_D_K_END], thp, tha, dthp, dtha)
    return _comsip(data[_D_P:_D_P_END], data[_D_KPT], data[_D_KDT], data[_D_KPR], data[_D_KDR],
                   int(data[_D_VARIANT]), data[_D_TH_DES], data[_D_R_DES],
                   thp, tha, dthp, dtha)[0]  # fmt: skip


@dataclass(frozen=True)
class ComSipThenLQR:
    """CoM-SIP far from upright, LQR near it, ``ctrl(t, x) -> τa`` [N m].

    Parameters
    ----------
    comsip : ComSip
    lqr : LQR
        Must use the same model parameters as ``comsip`` (not checked: a deliberate
        mismatch is allowed for robustness studies).
    threshold : float
        LQR is in charge when ``x̃ᵀ S x̃ < threshold``. Default 50: on the paper's plant
        LQR holds from about 0.5° (cost 91 at 0.5° of θp, 7.4 at 0.5° of θa), so its
        region is entered only well inside what LQR can hold.
    """

    comsip: ComSip
    lqr: LQR
    threshold: float = 50.0
    if TYPE_CHECKING:  # set in __post_init__, not fields
        _data: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        thr = float(self.threshold)
        if not (math.isfinite(thr) and thr > 0):
            raise ValueError(f"threshold must be positive and finite, got {self.threshold}")
        object.__setattr__(self, "threshold", thr)
        data = LAYOUT.pack(comsip=self.comsip.kernel_spec().data, K=self.lqr.K, S=self.lqr.S,
                           threshold=thr)  # fmt: skip
        object.__setattr__(self, "_data", data)

    @classmethod
    def from_params(cls, params, gains=(900.0, 900.0, 350.0, -900.0), variant="literal",
                    threshold: float = 50.0) -> ComSipThenLQR:  # fmt: skip
        """Both parts on the same model, the paper's gains by default."""
        return cls(ComSip(params, gains, variant), LQR(params), threshold)

    def __call__(self, t: float, x: np.ndarray) -> float:
        """Elbow torque [N m] at state ``x`` (shape (4,))."""
        x = np.asarray(x, dtype=float)
        return float(kernel(self._data, t, x[0], x[1], x[2], x[3]))

    def in_lqr_region(self, x: np.ndarray) -> bool:
        """Whether LQR is in charge at ``x``."""
        return self.lqr.cost_to_go(x) < self.threshold

    def kernel_spec(self) -> KernelSpec:
        """Kind 5, data laid out as :data:`LAYOUT`."""
        return KernelSpec(kind=KIND, data=self._data.copy())
