r"""The paper's CoM-SIP balance controller, eq. (6)–(28).

The Acrobot's centre of mass is seen as a single inverted pendulum of variable length
(angle θs, radius rs, :mod:`acrobot.com`). A PD law on the angle (``Ts``, eq. 27) and on the
radius (``Rs``, eq. 28) gives a desired CoM angular acceleration (eq. 18) and virtual forces
at the CoM (eq. 21–22); eq. (25) turns them into one command elbow acceleration and eq. (26)
into the elbow torque. The reading implemented, line by line, is
``docs/reading.md``; the paper's defects are listed there.

Two variants of the paper's ``E`` and ``G`` (defect 1 of ``docs/reading.md``), a named switch:

- ``"literal"``: as printed, ``E = ms g s(θs) + ms rs θ̇s ṙs``,
  ``G = ms g c(θs) + ms rs θ̇s²`` (E mixes a force with a torque; it is what the paper
  simulated).
- ``"consistent"``: the point mass's true polar dynamics, negated as the paper intends,
  ``E = -ms g rs s(θs) + 2 ms rs ṙs θ̇s``, ``G = ms g c(θs) - ms rs θ̇s²``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._jit import jit
from ..com import sip_jit
from ..dynamics import bias_jit, mass_jit
from ..params import AcrobotParams
from .base import KernelSpec, Kind, Layout

__all__ = ["ComSip", "VARIANTS", "PAPER_GAINS"]

#: Variant name -> code used by the compiled kernels.
VARIANTS: dict[str, int] = {"literal": 0, "consistent": 1}
#: The paper's printed gains (Kpθ, Kdθ, Kpr, Kdr), sec. IV.
PAPER_GAINS: tuple[float, float, float, float] = (900.0, 900.0, 350.0, -900.0)

_LP, _LA, _LCP, _LCA, _MP, _MA, _IP, _IA, _G = range(9)

#: The compiled engine's kind of this controller.
KIND = Kind.COMSIP
#: Kind 1's packed ``kernel_spec().data``: the model ``p`` (``AcrobotParams.as_array()``),
#: the gains (Kpθ, Kdθ, Kpr, Kdr), the variant's code (:data:`VARIANTS`), θdes, rdes.
LAYOUT = Layout(("p", 9), "kp_theta", "kd_theta", "kp_r", "kd_r", "variant", "theta_des",
                "r_des")  # fmt: skip
_D_P, _D_P_END = LAYOUT.span("p")
_D_KPT = LAYOUT.offset("kp_theta")
_D_KDT = LAYOUT.offset("kd_theta")
_D_KPR = LAYOUT.offset("kp_r")
_D_KDR = LAYOUT.offset("kd_r")
_D_VARIANT = LAYOUT.offset("variant")
_D_TH_DES = LAYOUT.offset("theta_des")
_D_R_DES = LAYOUT.offset("r_des")


@jit
def _comsip(p, kpt, kdt, kpr, kdr, variant, th_des, r_des, thp, tha, dthp, dtha):
    """Eq. (6)–(28). Returns ``(τa [N m], θ̈a,cmd [rad/s^2], A + Mp P, Ts [N m], Rs [N],
    E [N m or N], G [N])``; E and G per ``variant`` (0 literal, 1 consistent; the literal E
    is the printed mix of a force and a torque)."""
    mpp, mpa, maa = mass_jit(p, thp, tha)  # (1)
    bp, ba = bias_jit(p, thp, tha, dthp, dtha)  # (1)
    mp_v = -mpa / mpp  # (7): Mp
    bp_v = -bp / mpp  # (7): Bp
    ba_v = -ba / maa  # (6): Ba
    ths, rs, dths, drs, a_c, p_c, o_c, xc, yc, jxp, jxa, jyp, jya = sip_jit(
        p, thp, tha, dthp, dtha
    )  # (10)-(17)
    ms = p[_MP] + p[_MA]
    g = p[_G]
    ts = -kpt * (ths - th_des) - kdt * dths  # (27)
    rs_f = -kpr * (rs - r_des) - kdr * drs  # (28)
    i_s = ms * rs * rs  # Is: the SIP point mass about the base
    sth = math.sin(ths)
    cth = math.cos(ths)
    if variant == 0:  # literal, as printed
        e = ms * g * sth + ms * rs * dths * drs  # (25): E
        gg = ms * g * cth + ms * rs * dths * dths  # (22): G
    else:  # consistent polar dynamics
        e = -ms * g * rs * sth + 2.0 * ms * rs * drs * dths  # (25): E, consistent
        gg = ms * g * cth - ms * rs * dths * dths  # (22): G, consistent
    cafx = jxa / maa  # (19): Cafx = Jx[a] / Maa
    cafy = jya / maa  # (19): Cafy = Jy[a] / Maa
    cpfx = jxp / mpp  # (20): Cpfx = Jx[p] / Mpp
    cpfy = jyp / mpp  # (20): Cpfy = Jy[p] / Mpp
    caxs = cafx * sth  # (23)
    cayc = cafy * cth  # (23)
    cpxs = cpfx * sth  # (24)
    cpyc = cpfy * cth  # (24), defect 4: Cpfy, not Cafy
    cap = a_c * (caxs - cayc) + p_c * (cpxs - cpyc)  # (25): CAP
    bap = a_c * ba_v + p_c * bp_v  # (25): BAP
    den = a_c + mp_v * p_c  # (25): denominator A + Mp P
    dda = ((e + ts) / i_s + (rs_f + gg) * cap - bap - o_c) / den  # (18), (25)
    tau = maa * dda + mpa * (-(mpa / mpp) * dda - bp / mpp) + ba  # (26)
    return tau, dda, den, ts, rs_f, e, gg


@jit
def kernel(data, t, thp, tha, dthp, dtha):
    """Compiled twin, kind 1: the torque (26) with ``data`` laid out as :data:`LAYOUT`."""
    return _comsip(data[_D_P:_D_P_END], data[_D_KPT], data[_D_KDT], data[_D_KPR], data[_D_KDR],
                   int(data[_D_VARIANT]), data[_D_TH_DES], data[_D_R_DES],
                   thp, tha, dthp, dtha)[0]  # fmt: skip


@dataclass(frozen=True)
class ComSip:
    """The paper's CoM-SIP controller as a callable ``ctrl(t, x) -> τa`` [N m].

    Parameters
    ----------
    params : AcrobotParams
        The model the controller believes in (it may differ from the plant).
    gains : (float, float, float, float)
        ``(Kpθ, Kdθ, Kpr, Kdr)`` of eq. (27)–(28), in N m/rad, N m s/rad, N/m, N s/m.
        The paper's ``Kvθ, Kvr`` are ``Kdθ, Kdr``.
    variant : {"literal", "consistent"}
        Reading of the paper's ``E`` and ``G`` (module docstring).
    theta_des : float
        Desired CoM angle θs,des [rad].
    r_des : float, optional
        Desired CoM radius [m]; default ``params.r_upright`` (rs at ``x = 0``).
    """

    params: AcrobotParams
    gains: tuple[float, ...] = PAPER_GAINS
    variant: str = "literal"
    theta_des: float = 0.0
    r_des: float | None = None
    if TYPE_CHECKING:  # set in __post_init__, not fields
        _p: np.ndarray = field(init=False)
        _code: int = field(init=False)

    def __post_init__(self) -> None:
        g = tuple(float(v) for v in self.gains)
        if len(g) != 4 or not all(math.isfinite(v) for v in g):
            raise ValueError(
                f"gains must be 4 finite numbers (Kpθ, Kdθ, Kpr, Kdr), got {self.gains}"
            )
        if self.variant not in VARIANTS:
            raise ValueError(f"unknown variant {self.variant!r} (choose literal or consistent)")
        r = self.params.r_upright if self.r_des is None else float(self.r_des)
        if not (math.isfinite(r) and r > 0) or not math.isfinite(float(self.theta_des)):
            raise ValueError("theta_des must be finite and r_des finite and positive")
        object.__setattr__(self, "gains", g)
        object.__setattr__(self, "r_des", r)
        object.__setattr__(self, "theta_des", float(self.theta_des))
        object.__setattr__(self, "_p", self.params.as_array())
        object.__setattr__(self, "_code", VARIANTS[self.variant])

    def _eval(self, x: np.ndarray):
        x = np.asarray(x, dtype=float)
        return _comsip(self._p, *self.gains, self._code, self.theta_des, self.r_des,
                       x[0], x[1], x[2], x[3])  # fmt: skip

    def __call__(self, t: float, x: np.ndarray) -> float:
        """Elbow torque τa [N m] at state ``x`` (shape (4,)); ``t`` is unused."""
        return float(self._eval(x)[0])

    def terms(self, x: np.ndarray) -> dict[str, float]:
        """Intermediate quantities at ``x``: ``tau`` (26), ``ddtha_cmd`` (25), ``denominator``
        ``A + Mp P`` of (25), ``Ts`` (27), ``Rs`` (28), ``E`` (25) and ``G`` (22) of the
        controller's variant."""
        tau, dda, den, ts, rs, e, gg = self._eval(x)
        return {"tau": tau, "ddtha_cmd": dda, "denominator": den, "Ts": ts, "Rs": rs,
                "E": e, "G": gg}  # fmt: skip

    def kernel_spec(self) -> KernelSpec:
        """Kind 1, data laid out as :data:`LAYOUT`."""
        kpt, kdt, kpr, kdr = self.gains
        data = LAYOUT.pack(p=self._p, kp_theta=kpt, kd_theta=kdt, kp_r=kpr, kd_r=kdr,
                           variant=self._code, theta_des=self.theta_des,
                           r_des=self.r_des)  # fmt: skip
        return KernelSpec(kind=KIND, data=data)
