"""The caller's torque limit is the one that applies (issue 22, item 2): for every registered
family, built through the registry (:func:`make_controller`, :class:`Design`) or searched by
:func:`tune_design`, the peak torque of a run under ``torque_limit`` is at most that limit and
reaches it when the law asks for more; a family's own clip (Spong's ``limit``, the MPC's plan
box) follows the run's limit instead of a default of its own."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot.analysis.tune import tune_design
from acrobot.batch import simulate_many
from acrobot.controllers import FAMILIES, make_controller
from acrobot.design import Design
from acrobot.params import AcrobotParams

PAPER = AcrobotParams.paper()
#: states far from upright (hanging, horizontal, a bent pose): every law asks for torque
X0S = np.array([[math.pi, 0, 0, 0], [math.pi / 2, 0.3, 0, 0], [0.4, -0.5, 0, 0], [2.5, 1, 0, 0]])
#: small MPC settings, so that its runs stay short
SMALL = {"mpc": {"horizon": 60.0, "guesses": 2.0, "cold_iterations": 20.0}}
#: a tight limit every family reaches from X0S, and one above the old own clips (20, 150 N m)
LIMITS = (10.0, 500.0)
T_FINAL = 2.5


def _peak(ctrl, limit):
    r = simulate_many(PAPER, ctrl, X0S, T_FINAL, dt=1e-3, torque_limit=limit)
    return r.max_abs_torque


def _wants_more(name: str, limit: float) -> bool:
    """Whether the family's law asks for more than ``limit`` from X0S with no limit at all
    (the MPC plans inside a box: from X0S it asks for all of the box it is given)."""
    if name == "mpc":
        return True
    free = _peak(make_controller(name, PAPER, values=SMALL.get(name)), None)
    return bool(np.nanmax(free) > limit)


@pytest.mark.parametrize("name", list(FAMILIES))
@pytest.mark.parametrize("limit", LIMITS)
def test_every_family_runs_under_the_callers_limit_and_reaches_it(name, limit):
    ctrl = make_controller(name, PAPER, values=SMALL.get(name), torque_limit=limit)
    peak = _peak(ctrl, limit)
    assert np.all(peak <= limit)
    if _wants_more(name, limit):
        assert np.nanmax(peak) == pytest.approx(limit, rel=1e-12)


@pytest.mark.parametrize("name", [n for n, f in FAMILIES.items() if f.torque_parameter])
def test_a_family_clip_follows_the_run_limit(name):
    fam = FAMILIES[name]
    tp = fam.torque_parameter
    vals = SMALL.get(name, {})
    # not given: the run's limit
    assert fam.run_values(vals, PAPER, 500.0)[tp] == 500.0
    assert fam.run_values(vals, PAPER, 5.0)[tp] == 5.0
    # a value above the run's limit cannot apply: the run's does; one below is the caller's
    assert fam.run_values({**vals, tp: 800.0}, PAPER, 300.0)[tp] == 300.0
    assert fam.run_values({**vals, tp: 80.0}, PAPER, 300.0)[tp] == 80.0
    # a design file's controller follows its torque limit, and an override of it
    d = Design(name, {**vals, tp: 800.0}, PAPER, torque_limit=300.0)
    assert d.values[tp] == 800.0  # the file's value is kept as recorded
    assert _clip(d.unclipped) == 300.0 and _clip(d.controller_under(100.0)) == 100.0
    assert Design(name, vals, PAPER, torque_limit=400.0).values[tp] == 400.0


def _clip(ctrl) -> float:
    return float(getattr(ctrl, "torque_limit", math.nan))


def test_spong_has_no_clip_of_its_own_and_mpc_names_its_default_box():
    """Without a run limit Spong does not clip (Drake's 20 N m is no default of ours); the
    MPC, which plans inside a box, keeps its default box and says so in its label."""
    assert math.isinf(make_controller("spong", PAPER).torque_limit)
    assert "|τa|" not in FAMILIES["spong"].describe(make_controller("spong", PAPER))
    mpc = make_controller("mpc", PAPER)
    assert "|τa| ≤ 150 N m" in FAMILIES["mpc"].describe(mpc)
    assert make_controller("mpc", PAPER, torque_limit=60.0).torque_limit == 60.0


@pytest.mark.parametrize("name", list(FAMILIES))
def test_tune_design_searches_under_the_callers_limit(name):
    """The issue's case: a search at 500 N m returned a Spong design clipped at 20 N m."""
    limit = 500.0 if name == "spong" else 10.0
    fixed = SMALL.get(name)
    search = ["q_p"] if name == "lqr" else None  # lqr searches nothing by default
    res = tune_design(name, PAPER, X0S, budget=2, torque_limit=limit, fixed=fixed,
                      search=search, t_final=T_FINAL, n_startup=1)  # fmt: skip
    tp = FAMILIES[name].torque_parameter
    if tp is not None:
        assert res.values[tp] == limit and res.info["problem"]["fixed"][tp] == limit
    peaks = [r["max_torque"] for r in res.top]
    assert max(peaks) <= limit
    if _wants_more(name, limit):
        assert max(peaks) == pytest.approx(limit, rel=1e-12)


def test_tune_design_refuses_a_limit_the_caller_did_not_give():
    x0s = X0S[:1]
    with pytest.raises(ValueError, match="not a design parameter"):
        tune_design("spong", PAPER, x0s, 1, torque_limit=50.0, search=["k_e", "limit"],
                    t_final=T_FINAL)  # fmt: skip
    with pytest.raises(ValueError, match="below torque_limit"):
        tune_design("spong", PAPER, x0s, 1, torque_limit=50.0, fixed={"limit": 20.0},
                    t_final=T_FINAL)  # fmt: skip
    with pytest.raises(ValueError, match="give the search's torque_limit"):
        tune_design("mpc", PAPER, x0s, 1, fixed=SMALL["mpc"], t_final=T_FINAL)
