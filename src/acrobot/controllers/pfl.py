r"""Non-collocated partial feedback linearisation on the passive joint (Spong 1995, sec. on
non-collocated linearisation).

The passive row of eq. (3), ``Mpp θ̈p + Mpa θ̈a + bp = 0``, lets the elbow acceleration
impose any passive acceleration ``θ̈p = v`` where ``Mpa ≠ 0``:
``θ̈a = -(Mpp v + bp) / Mpa``, realised by ``τa = Mpa v + Maa θ̈a + ba`` (eq. 2).
Here ``v = -k_p θ̃p - k_d θ̇p`` (θp wrapped). The elbow is left to its zero dynamics, and
the law is singular where ``Mpa = Ia + ma (lca² + lp lca c(θa)) = 0`` (for the paper's
plant at ``c(θa) = -2/3``, ``θa ≈ ±131.8°``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._jit import jit
from ..dynamics import bias_jit, mass_jit
from ..params import AcrobotParams
from ._quad import _wrap
from .base import KernelSpec, Kind, Layout

__all__ = ["NonCollocatedPFL"]

#: The compiled engine's kind of this controller.
KIND = Kind.NCPFL
#: Kind 4's packed ``kernel_spec().data``: the model ``p`` and the PD gains.
LAYOUT = Layout(("p", 9), "k_p", "k_d")
_D_P, _D_P_END = LAYOUT.span("p")
_D_KP = LAYOUT.offset("k_p")
_D_KD = LAYOUT.offset("k_d")


@jit
def _ncpfl(p, kp, kd, thp, tha, dthp, dtha):
    """Torque [N m]; see the module docstring."""
    mpp, mpa, maa = mass_jit(p, thp, tha)  # (1)
    bp, ba = bias_jit(p, thp, tha, dthp, dtha)  # (1)
    v = -kp * _wrap(thp) - kd * dthp
    dda = -(mpp * v + bp) / mpa  # (3) solved for θ̈a
    return mpa * v + maa * dda + ba  # (2)


@jit
def kernel(data, t, thp, tha, dthp, dtha):
    """Compiled twin, kind 4, ``data`` laid out as :data:`LAYOUT`."""
    return _ncpfl(data[_D_P:_D_P_END], data[_D_KP], data[_D_KD], thp, tha, dthp, dtha)


@dataclass(frozen=True)
class NonCollocatedPFL:
    """Non-collocated PFL of the passive joint, ``ctrl(t, x) -> τa`` [N m].

    Parameters
    ----------
    params : AcrobotParams
    k_p, k_d : float
        PD gains of the imposed passive acceleration [1/s², 1/s]; default poles at −5, −5.
    """

    params: AcrobotParams
    k_p: float = 25.0
    k_d: float = 10.0
    if TYPE_CHECKING:  # set in __post_init__, not fields
        _data: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        for name in ("k_p", "k_d"):
            v = float(getattr(self, name))
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v}")
            object.__setattr__(self, name, v)
        data = LAYOUT.pack(p=self.params.as_array(), k_p=self.k_p, k_d=self.k_d)
        object.__setattr__(self, "_data", data)

    def __call__(self, t: float, x: np.ndarray) -> float:
        """Elbow torque [N m] at state ``x`` (shape (4,))."""
        x = np.asarray(x, dtype=float)
        return float(kernel(self._data, t, x[0], x[1], x[2], x[3]))

    def kernel_spec(self) -> KernelSpec:
        """Kind 4, data laid out as :data:`LAYOUT`."""
        return KernelSpec(kind=KIND, data=self._data.copy())
