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
from .base import KernelSpec
from .com_sip import ComSip, _comsip
from .lqr import LQR, _lqr

__all__ = ["ComSipThenLQR"]


@jit
def _kernel(data, t, thp, tha, dthp, dtha):
    """Compiled twin: ``data = [ComSip data (16), K (4), S (16), threshold]``; the torque
    (26) is element 0 of :func:`~acrobot.controllers.com_sip._comsip`'s tuple."""
    if _cost(data[20:36], thp, tha, dthp, dtha) < data[36]:
        return _lqr(data[16:20], thp, tha, dthp, dtha)
    return _comsip(data[0:9], data[9], data[10], data[11], data[12], int(data[13]),
                   data[14], data[15], thp, tha, dthp, dtha)[0]  # fmt: skip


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
        data = np.concatenate(
            [self.comsip.kernel_spec().data, self.lqr.K, self.lqr.S.ravel(), [thr]]
        )
        object.__setattr__(self, "_data", data)

    @classmethod
    def from_params(cls, params, gains=(900.0, 900.0, 350.0, -900.0), variant="literal",
                    threshold: float = 50.0) -> ComSipThenLQR:  # fmt: skip
        """Both parts on the same model, the paper's gains by default."""
        return cls(ComSip(params, gains, variant), LQR(params), threshold)

    def __call__(self, t: float, x: np.ndarray) -> float:
        """Elbow torque [N m] at state ``x`` (shape (4,))."""
        x = np.asarray(x, dtype=float)
        return float(_kernel(self._data, t, x[0], x[1], x[2], x[3]))

    def in_lqr_region(self, x: np.ndarray) -> bool:
        """Whether LQR is in charge at ``x``."""
        return self.lqr.cost_to_go(x) < self.threshold

    def kernel_spec(self) -> KernelSpec:
        """Kind 5; layout of :func:`_kernel`."""
        return KernelSpec(kind=5, data=self._data.copy())
