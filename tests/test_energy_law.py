"""Xin and Kaneda's energy swing-up (:mod:`acrobot.controllers.energy`) by what its module
docstring says, on the public model: the law makes the bracket of ``Ẇ`` equal ``−k_V θ̇a``,
its bounds are an independent NumPy rewrite of their definitions, LQR takes over strictly
inside ``x̃ᵀ S x̃ < threshold``, the kick acts exactly below ``−E_r + kick_energy``, and the
gains are refused at their bounds.

Cheap without the JIT too (the mutation runs of ``bench/mutation.py``): the bounds of the
default 20001-point grid are computed once per process, and a controller here takes the bounds
of a 401-point grid (``gain_bounds`` is patched for the construction; the grid's own tests call
the real one).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot import dynamics as dyn
from acrobot.controllers import LQR, EnergyLQR, gain_bounds
from acrobot.controllers import energy as energy_mod
from acrobot.controllers._quad import _cost
from acrobot.controllers.base import KIND_NAMES

RIGID = AcrobotParams(lp=0.9, la=1.3, lcp=0.4, lca=0.7, mp=2.5, ma=3.5, Ip=0.21, Ia=0.34, g=9.7)
#: A small plant: its k_P_min is below 1 J² (0.01 kg, 0.1 m links).
SMALL = AcrobotParams(lp=0.1, la=0.12, lcp=0.05, lca=0.07, mp=0.01, ma=0.012, Ip=2e-5,
                      Ia=3e-5, g=9.81)  # fmt: skip
#: A short first link and a long heavy forearm: off the curve ``bp = 0`` (θp = +φ instead of
#: −φ, the CoM beside the base) the ratio would be six times its maximum on the curve.
FOREARM = AcrobotParams(lp=0.1, la=2.5, lcp=0.05, lca=2.0, mp=1.0, ma=5.0, Ip=0.01, Ia=2.0,
                        g=9.81)  # fmt: skip
PLANTS = [AcrobotParams.paper(), RIGID]
#: Off-upright states (angles beyond a turn), every entry distinct, energy above the kick band.
STATES = np.array([
    [2.8, -0.5 + 2 * np.pi, 0.7, -1.1],
    [-2.2, 1.2, -0.4, 2.0],
    [1.4, -2.3 - 4 * np.pi, 1.9, 0.6],
    [0.6, 2.9, -1.3, 0.8],
])  # fmt: skip
_real_gain_bounds = gain_bounds


@functools.cache
def _coarse(params: AcrobotParams) -> tuple[tuple[str, float], ...]:
    return tuple(_real_gain_bounds(params, n=401).items())


@pytest.fixture(autouse=True)
def coarse_bounds(monkeypatch):
    """Controllers built here check their gains against the 401-point bounds."""
    monkeypatch.setattr(energy_mod, "gain_bounds", lambda params, n=401: dict(_coarse(params)))


def rewrite_bounds(p: AcrobotParams, n: int) -> dict[str, float]:
    """The module docstring's bounds, vectorised, from the plant's fields."""
    a = np.linspace(-math.pi, math.pi, n)[1:-1]
    mpp = p.Ip + p.Ia + p.mp * p.lcp**2 + p.ma * (p.lp**2 + p.lca**2 + 2 * p.lp * p.lca * np.cos(a))
    mpa = p.Ia + p.ma * (p.lca**2 + p.lp * p.lca * np.cos(a))
    maa = p.Ia + p.ma * p.lca**2
    e_r = p.g * (p.mp * p.lcp + p.ma * (p.lp + p.lca))  # V at upright, V = 0 at the base
    a1, a2 = p.mp * p.lcp + p.ma * p.lp, p.ma * p.lca
    phi = np.arctan2(a2 * np.sin(a), a1 + a2 * np.cos(a))
    kp = 0.0
    nonzero = np.abs(a) > 1e-9
    for thp in (-phi, math.pi - phi):  # the CoM straight above, straight below the base
        v = p.g * (a1 * np.cos(thp) + a2 * np.cos(thp + a))
        ba = -p.ma * p.lca * p.g * np.sin(thp + a)  # the elbow's gravity torque at rest
        kp = max(kp, float(np.max(((e_r - v) * ba)[nonzero] / a[nonzero])))
    return {"k_D_min": 2 * e_r * float(np.max((mpp * maa - mpa**2) / mpp)), "k_P_min": kp,
            "E_r": e_r}  # fmt: skip


# ----------------------------------------------------------------------------- the bounds
@pytest.mark.parametrize("p", [*PLANTS, SMALL, FOREARM])
def test_bounds_are_the_docstring_s_maxima(p):
    got = _real_gain_bounds(p, n=201)
    want = rewrite_bounds(p, 201)
    assert got.keys() == want.keys()
    for k in want:
        assert got[k] == pytest.approx(want[k], rel=1e-12), k
    assert got["E_r"] == dyn.total_energy(p, np.zeros(4))  # upright at rest
    assert 0.0 < got["k_P_min"] < 1.0 if p is SMALL else got["k_P_min"] > 100.0


# ------------------------------------------------------------------------------ the law
@pytest.mark.parametrize("p", PLANTS)
def test_the_law_makes_the_bracket_of_w_dot_minus_k_v_times_the_elbow_rate(p):
    """``(E − E_r) τ + k_D θ̈a + k_P θa = −k_V θ̇a`` along the plant (θa wrapped), so that
    ``Ẇ = −k_V θ̇a²``: the torque is what the module docstring's division gives."""
    b = dict(_coarse(p))
    ctrl = EnergyLQR(p, k_p=1.5 * b["k_P_min"] + 2.0, k_d=1.3 * b["k_D_min"], k_v=321.0,
                     threshold=-1.0, kick_energy=0.0)  # never LQR, no kick  # fmt: skip
    e_r = dyn.total_energy(p, np.zeros(4))
    for x in STATES:
        tau = ctrl(0.0, x)
        dda = dyn.forward_dynamics(p, x, tau)[3]
        de = dyn.total_energy(p, x) - e_r
        bracket = de * tau + ctrl.k_d * dda + ctrl.k_p * math.remainder(x[1], 2 * math.pi)
        assert bracket == pytest.approx(-321.0 * x[3], rel=1e-9, abs=1e-9 * abs(ctrl.k_p))
        assert ctrl(7.5, x) == tau  # stateless, time-invariant


@pytest.mark.parametrize("p", PLANTS)
def test_w_is_the_docstring_s_lyapunov_function(p):
    b = dict(_coarse(p))
    ctrl = EnergyLQR(p, k_p=3.0 * b["k_P_min"], k_d=1.7 * b["k_D_min"])
    e_r = dyn.total_energy(p, np.zeros(4))
    for x in STATES:
        de = dyn.total_energy(p, x) - e_r
        wa = math.remainder(x[1], 2 * math.pi)
        want = 0.5 * de**2 + 0.5 * ctrl.k_d * x[3] ** 2 + 0.5 * ctrl.k_p * wa**2
        assert ctrl.lyapunov(x) == pytest.approx(want, rel=1e-12)
    assert ctrl.lyapunov(np.zeros(4)) == pytest.approx(0.0, abs=1e-20)


def test_the_kick_acts_strictly_below_the_band():
    p = RIGID
    e_r = dyn.total_energy(p, np.zeros(4))
    x = np.array([math.pi - 0.2, 0.1, 0.0, 0.0])  # near hanging, at rest
    gap = dyn.total_energy(p, x) - e_r - (-2.0 * e_r)  # E above the hanging rest's −E_r
    assert 0.0 < gap < 2.0
    inside = EnergyLQR(p, kick=-7.5, kick_energy=gap * (1 + 1e-9))
    outside = EnergyLQR(p, kick=-7.5, kick_energy=gap * (1 - 1e-9))
    assert inside(0.0, x) == -7.5
    law = outside(0.0, x)
    assert law != -7.5 and law == EnergyLQR(p, kick=-7.5, kick_energy=0.0)(0.0, x)
    hanging = np.array([math.pi, 0.0, 0.0, 0.0])  # E = −E_r exactly: no kick without a band
    assert EnergyLQR(p, kick_energy=0.0)(0.0, hanging) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("p", PLANTS)
def test_lqr_takes_over_strictly_inside_the_threshold(p):
    lqr = LQR(p)
    x = np.array([0.05, -0.1 + 2 * np.pi, 0.2, -0.3])
    cost = _cost(lqr.S.ravel(), *x)
    at = EnergyLQR(p, threshold=cost)  # on the boundary: the swing-up law
    above = EnergyLQR(p, threshold=cost * (1 + 1e-9))
    assert at.in_lqr_region(x) is False and above.in_lqr_region(x) is True
    assert above(0.0, x) == lqr(0.0, x)
    far = EnergyLQR(p, threshold=-1.0)
    assert at(0.0, x) == far(0.0, x) != lqr(0.0, x)


# ----------------------------------------------------------------- defaults and refusals
def test_defaults_are_twice_the_bounds_and_are_packed():
    p = AcrobotParams.paper()
    b = dict(_coarse(p))
    ctrl = EnergyLQR(p)
    assert ctrl.k_p == 2.0 * b["k_P_min"] + 1.0 and ctrl.k_d == 2.0 * b["k_D_min"]
    assert (ctrl.k_v, ctrl.threshold, ctrl.kick, ctrl.kick_energy) == (1e4, 500.0, 20.0, 1.0)
    assert ctrl.bounds == b
    given = EnergyLQR(p, k_p=b["k_P_min"] * 1.25, k_d=b["k_D_min"] * 1.5, k_v=7.0,
                      threshold=40.0, kick=-3.0, kick_energy=0.25)  # fmt: skip
    assert (given.k_p, given.k_d) == (b["k_P_min"] * 1.25, b["k_D_min"] * 1.5)
    spec = given.kernel_spec()
    assert KIND_NAMES[spec.kind] == "energy_lqr"
    tail = [energy_mod.LAYOUT.offset(k) for k in
            ("k_p", "k_d", "k_v", "threshold", "kick", "kick_energy")]  # fmt: skip
    np.testing.assert_array_equal(spec.data[tail], [b["k_P_min"] * 1.25, b["k_D_min"] * 1.5,
                                                    7.0, 40.0, -3.0, 0.25])  # fmt: skip


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"k_v": math.nan}, "k_v must be finite"),
        ({"threshold": math.inf}, "threshold must be finite"),
        ({"kick": -math.inf}, "kick must be finite"),
        ({"kick_energy": math.nan}, "kick_energy must be finite"),
        ({"k_p": math.inf}, "k_p must be finite"),
        ({"k_v": 0.0}, "k_v must be positive"),
        ({"k_v": -1.0}, "k_v must be positive"),
        ({"kick_energy": -1e-12}, "kick_energy must be >= 0"),
        ({"k_d": "bound"}, "k_d must exceed k_D_min"),
        ({"k_p": "bound"}, "k_p must exceed k_P_min"),
    ],
)
def test_bad_gains_are_refused(kw, message):
    p = AcrobotParams.paper()
    b = dict(_coarse(p))
    kw = {k: (b[f"{k[:2]}{k[2:].upper()}_min"] if v == "bound" else v) for k, v in kw.items()}
    with pytest.raises(ValueError, match=message):
        EnergyLQR(p, **kw)


def test_gains_just_inside_their_conditions_are_accepted():
    p = AcrobotParams.paper()
    b = dict(_coarse(p))
    EnergyLQR(p, k_p=b["k_P_min"] * (1 + 1e-12), k_d=b["k_D_min"] * (1 + 1e-12), k_v=0.5,
              kick_energy=0.0)  # fmt: skip
    EnergyLQR(p, kick_energy=0.5)


def test_bounds_default_grid_is_20001_points():
    got = _real_gain_bounds(AcrobotParams.paper())
    want = rewrite_bounds(AcrobotParams.paper(), 20001)
    assert got["k_D_min"] == pytest.approx(want["k_D_min"], rel=1e-11)
    assert got["k_P_min"] == pytest.approx(want["k_P_min"], rel=1e-11)  # 20002: 9e-9 apart
