"""Non-collocated PFL (:mod:`acrobot.controllers.pfl`) by what it is for: the passive joint's
realised acceleration (the plant's own forward dynamics) is ``v = -k_p θ̃p - k_d θ̇p``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot import dynamics as dyn
from acrobot.controllers import NonCollocatedPFL
from acrobot.controllers.base import KIND_NAMES

RIGID = AcrobotParams(lp=0.9, la=1.3, lcp=0.4, lca=0.7, mp=2.5, ma=3.5, Ip=0.21, Ia=0.34, g=9.7)
#: States away from the singular Mpa = 0, angles beyond one turn, entries distinct.
STATES = np.array([
    [2.8 + 2 * np.pi, -0.5, 0.7, -1.1],
    [-2.2 - 4 * np.pi, 1.2, -0.4, 2.0],
    [1.4, -0.3, 1.9, 0.6],
    [0.2, 0.9, -1.3, -0.9],
])  # fmt: skip


@pytest.mark.parametrize("p", [AcrobotParams.paper(), RIGID])
def test_the_passive_joint_follows_the_imposed_acceleration(p):
    ctrl = NonCollocatedPFL(p, k_p=30.0, k_d=4.0)
    for x in STATES:
        ddp = dyn.forward_dynamics(p, x, ctrl(0.0, x))[2]
        v = -30.0 * math.remainder(x[0], 2 * math.pi) - 4.0 * x[2]
        assert ddp == pytest.approx(v, rel=1e-9, abs=1e-9)


def test_defaults_place_the_passive_poles_at_minus_5_and_the_spec_is_ncpfl():
    ctrl = NonCollocatedPFL(AcrobotParams.paper())
    np.testing.assert_allclose(np.roots([1.0, ctrl.k_d, ctrl.k_p]), [-5.0, -5.0], atol=1e-6)
    spec = ctrl.kernel_spec()
    assert KIND_NAMES[spec.kind] == "ncpfl"
    np.testing.assert_array_equal(spec.data, [*AcrobotParams.paper().as_array(), 25.0, 10.0])
    for kw in ({"k_p": math.nan}, {"k_d": math.inf}):
        with pytest.raises(ValueError, match=f"{next(iter(kw))} must be finite"):
            NonCollocatedPFL(AcrobotParams.paper(), **kw)
