"""Work in blocks: the batch engine and the robustness benchmark give the same bits whatever
the block size (row blocks, time blocks), so that a compiled call returns often enough for
Ctrl-C to be honoured between two calls (``tests/test_interrupt.py`` measures that)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import LQR, AcrobotParams, ComSip
from acrobot.batch import engine, simulate_many
from acrobot.controllers import make_controller
from acrobot.kernels import CONTROL_KINDS
from acrobot.kernels import control_torque as _control
from acrobot.simulate import Push

P = AcrobotParams.paper()
RNG = np.random.default_rng(7)
#: Near upright (LQR: converged, diverged, helicopter) and far from it (CoM-SIP).
X0S = np.vstack([
    np.column_stack([RNG.uniform(-0.1, 0.1, (12, 2)), RNG.uniform(-0.2, 0.2, (12, 2))]),
    np.column_stack([RNG.uniform(-3.0, 3.0, (12, 2)), np.zeros((12, 2))]),
])  # fmt: skip


def _fields(res) -> dict[str, np.ndarray]:
    names = ("x_final", "converged", "settle_time", "max_abs_torque", "diverged",
             "t_diverged", "helicopter", "theta_a_range", "x", "u")  # fmt: skip
    return {k: getattr(res, k) for k in names if getattr(res, k) is not None}


def _same(a, b) -> None:
    fa, fb = _fields(a), _fields(b)
    assert fa.keys() == fb.keys()
    for k in fa:
        np.testing.assert_array_equal(fa[k], fb[k], err_msg=k)


@pytest.mark.parametrize("record_every", [None, 1, 7])
@pytest.mark.parametrize("ctrl", [LQR(P), ComSip(P)], ids=["lqr", "comsip"])
def test_blocks_in_rows_and_time_give_the_same_bits(monkeypatch, ctrl, record_every):
    kw = dict(t_final=3.0, dt=1e-3, record_every=record_every)
    monkeypatch.setattr(engine, "BLOCK_STEPS", 1 << 40)  # one call for everything
    whole = simulate_many(P, ctrl, X0S, **kw)
    for budget in (5000, 777, 64):  # rows blocks of 1, then time blocks of 388 / 32 steps
        monkeypatch.setattr(engine, "BLOCK_STEPS", budget)
        rows, steps = engine.plan_blocks(len(X0S), 3000, 2, record_every or 0, True)
        assert rows * min(steps, 3000) <= max(budget, 3000)
        _same(simulate_many(P, ctrl, X0S, **kw), whole)
    flags = (whole.diverged, whole.converged) if isinstance(ctrl, LQR) else (whole.helicopter,)
    for f in flags:  # rows of every kind, so that each merge rule is exercised
        assert f.any() and not f.all()


def test_fast_precision_in_row_blocks_gives_the_same_bits(monkeypatch):
    """The SIMD kernel (precision="fast") is blocked in rows only, with the same results."""
    monkeypatch.setattr(engine, "BLOCK_STEPS", 1 << 40)
    whole = simulate_many(P, ComSip(P), X0S, 3.0, precision="fast")
    monkeypatch.setattr(engine, "BLOCK_STEPS", 5000)  # one row a call
    _same(simulate_many(P, ComSip(P), X0S, 3.0, precision="fast"), whole)


def test_plan_splits_long_runs_in_time_and_keeps_whole_runs_otherwise():
    b = engine.BLOCK_STEPS
    assert engine.plan_blocks(1000, 30_000, 2, 0, True) == (b // 30_000, 30_000)
    r, m = engine.plan_blocks(1, 10**8, 2, 10, True)  # one long run: time blocks
    assert r == 1 and m <= b and m % 10 == 0
    assert engine.plan_blocks(1, 10**8, 2, 0, False) == (1, 10**8)  # a push: whole
    assert engine.plan_blocks(3, 10**6, 2, 0, True) == (2, b // 2)


def test_a_push_keeps_whole_runs_and_the_same_bits(monkeypatch):
    push = Push(fx=30.0, fy=0.0, t_start=0.5, t_end=0.7)
    monkeypatch.setattr(engine, "BLOCK_STEPS", 1 << 40)
    whole = simulate_many(P, LQR(P), X0S[:6], 2.0, push=push, record_every=5)
    monkeypatch.setattr(engine, "BLOCK_STEPS", 100)
    _same(simulate_many(P, LQR(P), X0S[:6], 2.0, push=push, record_every=5), whole)


@pytest.mark.parametrize("kind", sorted(engine.TIME_INVARIANT_KINDS))
def test_time_invariant_kinds_ignore_t(kind):
    """Time blocks restart the clock: only kinds whose torque ignores ``t`` may be split."""
    assert kind in CONTROL_KINDS
    name = CONTROL_KINDS[kind][0]
    ctrl = None if name == "passive" else make_controller(name, P)
    data = np.zeros(1) if ctrl is None else np.asarray(ctrl.kernel_spec().data)
    for x in ((0.3, -0.2, 0.1, 0.5), (2.0, 1.0, -1.0, 0.0)):
        u = [_control(kind, data, np.zeros(0), t, *x) for t in (0.0, 0.123, 1e4)]
        assert u[0] == u[1] == u[2] and math.isfinite(u[0])


# ------------------------------------------------------------------------- robustness
def test_robustness_blocks_give_the_same_runs(monkeypatch):
    """One row per compiled call (noise, pulses drawn per block) = everything at once."""
    from acrobot.analysis import robustness as rb

    cfg = rb.RobustnessConfig.quick(n_starts=3, t_final=2.0)
    ctrls = {"comsip": ComSip(P), "lqr": LQR(P)}
    monkeypatch.setattr(rb.benchmark, "BLOCK_STEPS", 1 << 40)
    whole = rb.robustness_benchmark(P, ctrls, cfg, seed=5)
    monkeypatch.setattr(rb.benchmark, "BLOCK_STEPS", 2001)  # n + 1 = 2001 samples: one row a call
    blocked = rb.robustness_benchmark(P, ctrls, cfg, seed=5)
    assert whole.runs.keys() == blocked.runs.keys()
    for k in whole.runs:
        assert whole.runs[k].dtype == blocked.runs[k].dtype, k
        np.testing.assert_array_equal(whole.runs[k], blocked.runs[k], err_msg=k)
    size = rb.robustness_size(cfg, P, len(ctrls))
    assert size.runs == len(whole.runs["held"]) and size.steps == whole.info["steps"]
    assert not whole.runs["held"].all() and whole.runs["held"].any()
