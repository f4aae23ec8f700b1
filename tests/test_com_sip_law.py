"""The CoM-SIP control law, eq. (1), (6)–(28), rewritten from docs/reading.md in plain NumPy.

Nothing of the package's model, CoM or controller code is used to compute the reference:
the mass matrix and bias (1), the virtual accelerations (6)–(7), the CoM and its Jacobians
(10)–(14), the SIP state and ``A, P, O`` (15)–(17), the desired motion (18), (27)–(28), the
force coefficients (19)–(24), the command (25) and the torque (26) are written out below from
the reading's formulas, with ``J̇ q̇`` differentiated by hand. The package's ``ComSip`` must
give the same torque and intermediate terms at states far from upright, for both variants of
``E, G``, on the paper's point-mass plant and on a plant with link inertias, with gains,
``θdes`` and ``rdes`` away from their defaults. (``bench/mutation.py com_sip`` runs this file
against planted mistakes in :mod:`acrobot.controllers.com_sip`.)
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from acrobot.controllers import com_sip
from acrobot.controllers.com_sip import PAPER_GAINS, VARIANTS, ComSip
from acrobot.params import AcrobotParams

READING = Path(__file__).resolve().parents[1] / "docs" / "reading.md"

#: Off-upright states (θp, θa, θ̇p, θ̇a) [rad, rad/s]: every component non-zero and distinct.
STATES = np.array([
    [0.3, -0.5, 0.7, -1.1],
    [-0.8, 1.2, -0.4, 2.0],
    [1.4, -2.3, 1.9, 0.6],
    [-2.6, 0.9, -1.3, -0.9],
    [0.05, 0.1, -0.2, 0.35],
])  # fmt: skip
#: A plant with link inertias and CoMs inside the links (the general rigid model).
RIGID = AcrobotParams(lp=0.9, la=1.3, lcp=0.4, lca=0.7, mp=2.5, ma=3.5, Ip=0.21, Ia=0.34, g=9.7)


def reference(p: AcrobotParams, gains, variant: str, th_des: float, r_des: float, x):
    """Eq. (1), (6)–(28) as docs/reading.md writes them; returns a dict of the terms."""
    thp, tha, dthp, dtha = x
    lp, lcp, lca, mp, ma, ip, ia, g = (p.lp, p.lcp, p.lca, p.mp, p.ma, p.Ip, p.Ia,
                                           p.g)  # fmt: skip
    kpt, kdt, kpr, kdr = gains
    s1, c1 = math.sin(thp), math.cos(thp)
    s2, c2 = math.sin(tha), math.cos(tha)
    s12, c12 = math.sin(thp + tha), math.cos(thp + tha)
    # (1): M q̈ + b = τ
    mpp = ip + ia + mp * lcp**2 + ma * (lp**2 + lca**2 + 2 * lp * lca * c2)
    mpa = ia + ma * (lca**2 + lp * lca * c2)
    maa = ia + ma * lca**2
    bp = (-ma * lp * lca * s2 * (2 * dthp * dtha + dtha**2) - (mp * lcp + ma * lp) * g * s1
          - ma * lca * g * s12)  # fmt: skip
    ba = ma * lp * lca * s2 * dthp**2 - ma * lca * g * s12
    # (6)-(7)
    mp_v, bp_v, ba_v = -mpa / mpp, -bp / mpp, -ba / maa
    # (10): CoM; (11), (13): Jacobians; (12), (14): J̇ q̇ by hand
    ms = mp + ma
    a, b = mp * lcp + ma * lp, ma * lca
    xc = -(a * s1 + b * s12) / ms
    yc = (a * c1 + b * c12) / ms
    jx = np.array([-(a * c1 + b * c12), -b * c12]) / ms
    jy = np.array([-(a * s1 + b * s12), -b * s12]) / ms
    w12 = dthp + dtha
    hx = (a * s1 * dthp**2 + b * s12 * w12**2) / ms
    hy = -(a * c1 * dthp**2 + b * c12 * w12**2) / ms
    dxc = jx @ [dthp, dtha]
    dyc = jy @ [dthp, dtha]
    # the SIP, (15)-(17)
    rs = math.hypot(xc, yc)
    ths = -math.atan2(xc, yc)
    drs = (xc * dxc + yc * dyc) / rs
    dths = (xc * dyc - dxc * yc) / rs**2
    big_a = (xc * jy[1] - yc * jx[1]) / rs**2
    big_p = (xc * jy[0] - yc * jx[0]) / rs**2
    big_o = (xc * hy - yc * hx) / rs**2 - 2 * (xc * dyc - dxc * yc) * (xc * dxc + yc * dyc) / rs**4
    # (27)-(28), Is, (18)
    ts = -kpt * (ths - th_des) - kdt * dths
    rs_f = -kpr * (rs - r_des) - kdr * drs
    i_s = ms * rs**2
    sth, cth = math.sin(ths), math.cos(ths)
    if variant == "literal":
        e = ms * g * sth + ms * rs * dths * drs
        gg = ms * g * cth + ms * rs * dths**2
    else:
        e = -ms * g * rs * sth + 2 * ms * rs * drs * dths
        gg = ms * g * cth - ms * rs * dths**2
    # (19)-(24)
    cafx, cafy, cpfx, cpfy = jx[1] / maa, jy[1] / maa, jx[0] / mpp, jy[0] / mpp
    caxs, cayc, cpxs, cpyc = cafx * sth, cafy * cth, cpfx * sth, cpfy * cth
    # (25)-(26)
    cap = big_a * (caxs - cayc) + big_p * (cpxs - cpyc)
    bap = big_a * ba_v + big_p * bp_v
    den = big_a + mp_v * big_p
    dda = ((e + ts) / i_s + (rs_f + gg) * cap - bap - big_o) / den
    tau = maa * dda + mpa * (-(mpa / mpp) * dda - bp / mpp) + ba
    return {"tau": tau, "ddtha_cmd": dda, "denominator": den, "Ts": ts, "Rs": rs_f, "E": e,
            "G": gg}  # fmt: skip


def _r_upright(p: AcrobotParams) -> float:
    return (p.mp * p.lcp + p.ma * (p.lp + p.lca)) / (p.mp + p.ma)


CASES = [
    ("paper", PAPER_GAINS, 0.0, None),
    ("paper", (120.0, 35.0, 80.0, 15.0), 0.07, 0.9),
    ("rigid", (300.0, 60.0, 50.0, -40.0), -0.05, 1.1),
]


@pytest.mark.parametrize("variant", ["literal", "consistent"])
@pytest.mark.parametrize("plant, gains, th_des, r_des", CASES)
def test_torque_and_terms_equal_the_independent_rewrite(variant, plant, gains, th_des, r_des):
    p = AcrobotParams.paper() if plant == "paper" else RIGID
    ctrl = ComSip(p, gains=gains, variant=variant, theta_des=th_des, r_des=r_des)
    r = _r_upright(p) if r_des is None else r_des
    for x in STATES:
        want = reference(p, gains, variant, th_des, r, x)
        got = ctrl.terms(x)
        assert set(got) == set(want)
        for k in want:
            assert got[k] == pytest.approx(want[k], rel=1e-9, abs=1e-9), (k, x)
        assert ctrl(0.0, x) == pytest.approx(want["tau"], rel=1e-9, abs=1e-9)
        assert ctrl(123.0, x) == ctrl(0.0, x)  # time is unused


def test_the_rewrite_checks_the_right_thing() -> None:
    """The reference's E and G differ between the variants at these states, and the torque
    moves with every gain: the comparison above could not pass by accident."""
    p = AcrobotParams.paper()
    x = STATES[0]
    lit = reference(p, PAPER_GAINS, "literal", 0.0, _r_upright(p), x)
    con = reference(p, PAPER_GAINS, "consistent", 0.0, _r_upright(p), x)
    assert abs(lit["E"] - con["E"]) > 1.0 and abs(lit["G"] - con["G"]) > 1.0
    for k in range(4):
        g = list(PAPER_GAINS)
        g[k] *= 1.5
        assert ComSip(p, gains=tuple(g))(0.0, x) != pytest.approx(ComSip(p)(0.0, x), rel=1e-6)


def test_upright_is_an_equilibrium_of_the_default_law() -> None:
    """At x = 0 with θdes = 0 and rdes = rs(0): Ts = Rs = 0, and the torque holds the plant
    (τa = ba(0) = 0 for every plant, as the reference says)."""
    for p in (AcrobotParams.paper(), RIGID):
        for variant in VARIANTS:
            t = ComSip(p, variant=variant).terms(np.zeros(4))
            assert t["Ts"] == 0.0 and abs(t["Rs"]) < 1e-9
            want = reference(p, PAPER_GAINS, variant, 0.0, _r_upright(p), np.zeros(4))
            assert t["tau"] == pytest.approx(want["tau"], abs=1e-9)


def test_defaults_are_the_reading() -> None:
    text = READING.read_text()
    printed = re.search(r"printed gains `\(([^)]*)\)`", text).group(1)
    assert PAPER_GAINS == tuple(float(v.replace("−", "-")) for v in printed.split(","))
    p = AcrobotParams.paper()
    c = ComSip(p)
    assert c.gains == PAPER_GAINS and c.variant == "literal" and c.theta_des == 0.0
    assert c.r_des == pytest.approx(_r_upright(p), rel=1e-15)
    assert ComSip(RIGID).r_des == pytest.approx(_r_upright(RIGID), rel=1e-15)


def test_kernel_spec_is_the_documented_layout_and_runs_the_same_law() -> None:
    """``[p (9), Kpθ, Kdθ, Kpr, Kdr, variant, θdes, rdes]`` with the variant's code as in
    ``_comsip``'s docstring (0 literal, 1 consistent); the batch kernel reading it gives the
    scalar simulator's states."""
    assert "(0 literal, 1 consistent" in com_sip._comsip.__doc__
    assert VARIANTS == {"literal": 0, "consistent": 1}
    from acrobot.batch import simulate_many
    from acrobot.simulate import simulate

    for variant in VARIANTS:
        c = ComSip(RIGID, gains=(300.0, 60.0, 50.0, -40.0), variant=variant, theta_des=0.02,
                   r_des=1.1)  # fmt: skip
        spec = c.kernel_spec()
        want = [*RIGID.as_array(), 300.0, 60.0, 50.0, -40.0, VARIANTS[variant], 0.02, 1.1]
        assert spec.data.tolist() == want
        x0s = STATES[:2] * 0.2
        batch = simulate_many(RIGID, c, x0s, t_final=0.02, dt=0.005).x_final
        for i, x0 in enumerate(x0s):
            one = simulate(RIGID, c, x0, 0.02, 0.005, method="rk4").x[-1]
            np.testing.assert_allclose(batch[i], one, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"gains": (1.0, 2.0, 3.0)}, "gains must be 4 finite"),
        ({"gains": (1.0, 2.0, 3.0, 4.0, 5.0)}, "gains must be 4 finite"),
        ({"gains": (1.0, 2.0, math.nan, 4.0)}, "gains must be 4 finite"),
        ({"gains": (1.0, math.inf, 3.0, 4.0)}, "gains must be 4 finite"),
        ({"variant": "printed"}, "unknown variant 'printed'"),
        ({"r_des": 0.0}, "r_des finite and positive"),
        ({"r_des": -1.0}, "r_des finite and positive"),
        ({"r_des": math.inf}, "r_des finite and positive"),
        ({"r_des": math.nan}, "r_des finite and positive"),
        ({"theta_des": math.nan}, "theta_des must be finite"),
        ({"theta_des": math.inf}, "theta_des must be finite"),
    ],
)
def test_bad_parameters_are_refused(kw: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ComSip(AcrobotParams.paper(), **kw)


def test_accepted_parameters_are_stored_as_floats() -> None:
    c = ComSip(AcrobotParams.paper(), gains=[1, 2, 3, 4], variant="consistent", theta_des=1,
               r_des=0.5)  # fmt: skip
    assert c.gains == (1.0, 2.0, 3.0, 4.0) and all(type(v) is float for v in c.gains)
    assert type(c.theta_des) is float and c.r_des == 0.5 and c.variant == "consistent"
    assert ComSip(AcrobotParams.paper(), r_des=1e-3).r_des == 1e-3  # any positive radius
