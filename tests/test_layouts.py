"""Each controller kind's data layout, declared once (``LAYOUT`` of its module), and the kinds
as an ``IntEnum``: the packed ``kernel_spec().data`` follows the layout field by field, the
registry is built from the kinds' modules, and :class:`Layout` computes its offsets."""

from __future__ import annotations

import numpy as np
import pytest

from acrobot import kernels
from acrobot.batch.simd import SIMD_KINDS
from acrobot.controllers import (
    LQR,
    ComSip,
    ComSipThenLQR,
    EnergyLQR,
    NonCollocatedPFL,
    SpongSwingUp,
    com_sip,
    energy,
    lqr,
    pfl,
    spong,
    switching,
)
from acrobot.controllers.base import KIND_NAMES, Field, Kind, Layout
from acrobot.controllers.compiled import KIND_COMPILED


def test_kinds_keep_their_numbers():
    assert [int(k) for k in Kind] == list(range(8))
    assert KIND_NAMES == {1: "comsip", 2: "lqr", 3: "spong", 4: "ncpfl",
                          5: "comsip_then_lqr", 6: "energy_lqr", 7: "compiled"}  # fmt: skip
    assert KIND_COMPILED == Kind.COMPILED == 7 and kernels.KIND_PASSIVE == Kind.PASSIVE == 0
    assert Kind.COMPILED not in SIMD_KINDS and set(SIMD_KINDS) == set(range(7))


def test_layout_offsets_follow_the_sizes():
    lay = Layout(("p", 9), "a", ("K", 4), "b")
    assert lay.size == 15 and lay.names == ("p", "a", "K", "b")
    assert [(f.name, f.offset, f.size) for f in lay.fields] == [
        ("p", 0, 9), ("a", 9, 1), ("K", 10, 4), ("b", 14, 1)]  # fmt: skip
    assert lay.span("K") == (10, 14) and lay["b"] == Field("b", 14, 1) and "a" in lay
    outer = Layout("t", ("inner", lay), "c")
    assert outer.offset("inner.K") == 11 and outer.offset("c") == 16 and outer.size == 17
    data = lay.pack(p=np.arange(9.0), a=-1, K=np.eye(2), b=2.5)
    assert data.tolist() == [*range(9), -1, 1, 0, 0, 1, 2.5]
    back = lay.unpack(data)
    assert back["a"] == -1.0 and back["K"].tolist() == [1, 0, 0, 1]


def test_layout_refuses_bad_fields():
    with pytest.raises(ValueError, match="duplicate"):
        Layout("a", "a")
    with pytest.raises(ValueError, match="positive size"):
        Layout(("a", 0))
    lay = Layout(("K", 4), "b")
    with pytest.raises(ValueError, match="missing"):
        lay.pack(K=np.zeros(4))
    with pytest.raises(ValueError, match="size 4"):
        lay.pack(K=np.zeros(3), b=1.0)
    with pytest.raises(KeyError):
        lay.offset("nope")


def test_each_kind_packs_its_data_by_its_layout(paper):
    cs = ComSip(paper, (1.0, 2.0, 3.0, 4.0), "consistent", theta_des=0.1, r_des=0.5)
    lq = LQR(paper)
    sp = SpongSwingUp(paper)
    nc = NonCollocatedPFL(paper, 3.0, 4.0)
    sw = ComSipThenLQR(cs, lq, 7.0)
    en = EnergyLQR(paper)
    cases = [(com_sip, cs), (lqr, lq), (spong, sp), (pfl, nc), (switching, sw), (energy, en)]
    for module, ctrl in cases:
        spec = ctrl.kernel_spec()
        assert spec.kind is module.KIND and spec.data.size == module.LAYOUT.size
        assert kernels.LAYOUTS[int(module.KIND)] is module.LAYOUT
        assert kernels.CONTROL_KINDS[int(module.KIND)] == (module.KIND.name.lower(), module.kernel)
    p = paper.as_array()
    f = com_sip.LAYOUT.unpack(cs.kernel_spec().data)
    assert np.array_equal(f["p"], p) and f["variant"] == 1.0 and f["r_des"] == 0.5
    assert (f["kp_theta"], f["kd_theta"], f["kp_r"], f["kd_r"]) == (1.0, 2.0, 3.0, 4.0)
    assert np.array_equal(lqr.LAYOUT.unpack(lq.kernel_spec().data)["K"], lq.K)
    f = spong.LAYOUT.unpack(sp.kernel_spec().data)
    assert np.array_equal(f["S"], sp.S.ravel()) and f["limit"] == sp.torque_limit
    assert (f["k_e"], f["threshold"]) == (sp.k_e, sp.threshold)
    assert pfl.LAYOUT.unpack(nc.kernel_spec().data)["k_d"] == 4.0
    f = switching.LAYOUT.unpack(sw.kernel_spec().data)
    assert np.array_equal(f["comsip"], cs.kernel_spec().data) and f["threshold"] == 7.0
    assert np.array_equal(f["K"], lq.K) and np.array_equal(f["S"], lq.S.ravel())
    assert switching.LAYOUT.offset("comsip.variant") == com_sip.LAYOUT.offset("variant")
    f = energy.LAYOUT.unpack(en.kernel_spec().data)
    assert (f["k_p"], f["k_v"], f["kick_energy"]) == (en.k_p, en.k_v, en.kick_energy)


def test_compiled_twins_read_the_layout(paper):
    """The compiled twin of each kind gives the Python object's torque (both read the data
    through the same layout)."""
    rng = np.random.default_rng(3)
    ctrls = [ComSip(paper), LQR(paper), SpongSwingUp(paper), NonCollocatedPFL(paper),
             ComSipThenLQR.from_params(paper), EnergyLQR(paper)]  # fmt: skip
    for ctrl in ctrls:
        spec = ctrl.kernel_spec()
        fn = kernels.CONTROL_KINDS[int(spec.kind)][1]
        for x in rng.uniform(-1, 1, (4, 4)):
            assert fn(spec.data, 0.0, *x) == ctrl(0.0, x)
