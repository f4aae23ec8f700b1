"""Controller families, design files, the graded objective, CMA-ES/TPE searches and the LQR
region-of-attraction estimate (the almost-global-balance machinery).

Runs are short (a few seconds of simulated time on a handful of states): these tests check
the machinery and the physics of the new law, not the designs found (those are checked
cheaply against their committed files in ``test_designs_committed.py``).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from acrobot import simulate
from acrobot.analysis.roa import cost_to_go, estimate_lqr_roa, mode_switches, sample_shell
from acrobot.analysis.tune import Score, closeness, design_set, evaluate, tune_design
from acrobot.batch import simulate_many
from acrobot.controllers import FAMILIES, EnergyLQR, gain_bounds, make_controller
from acrobot.controllers.registry import family, family_of
from acrobot.design import Design, load, save
from acrobot.dynamics import _bias, _energy, _mass


# ------------------------------------------------------------------------ the registry
@pytest.mark.parametrize("name", list(FAMILIES))
def test_every_family_builds_from_defaults_and_from_a_vector(paper, name):
    fam = family(name)
    c = fam.build(paper, torque_limit=150.0)  # mpc plans inside the run's box
    assert family_of(c) is fam
    vec = fam.vector(None, paper)
    c2 = fam.build(paper, vec, torque_limit=150.0)
    x = np.array([0.3, -0.2, 0.1, 0.4])
    assert c(0.0, x) == c2(0.0, x)
    for p in fam.parameters:  # every default lies in its search range on this plant
        if p.name == fam.torque_parameter and math.isinf(p.default_on(paper)):
            continue  # no clip of its own: the run's limit
        lo, hi = p.bounds(paper)
        assert lo <= p.default_on(paper) <= hi, p.name


@pytest.mark.parametrize("name", list(FAMILIES))
def test_compiled_twin_equals_the_python_form(paper, name):
    """The batch kernel (kind of kernel_spec) gives the same run as simulate's Python RK4."""
    ctrl = make_controller(name, paper, torque_limit=200.0)
    x0 = np.array([[2.0, -1.0, 0.5, -0.3], [0.05, 0.02, 0.0, 0.0]])
    res = simulate_many(paper, ctrl, x0, 0.5, record_every=1, torque_limit=200.0)
    for i in range(2):
        tr = simulate(paper, ctrl, x0[i], 0.5, method="rk4", torque_limit=200.0)
        np.testing.assert_allclose(res.x[i], tr.x, rtol=0, atol=1e-10)


def test_values_refuse_unknown_names_wrong_lengths_and_non_finite(paper):
    fam = family("comsip_then_lqr")
    with pytest.raises(ValueError, match="no parameter 'Kq'"):
        fam.values({"Kq": 1.0})
    with pytest.raises(ValueError, match="takes 10 values"):
        fam.values([1.0, 2.0])
    with pytest.raises(ValueError, match="finite"):
        fam.values({"threshold": math.nan})
    with pytest.raises(ValueError, match="unknown variant"):
        fam.build(paper, None, variant="sideways")


def test_search_coordinates_round_trip(paper):
    for name in FAMILIES:
        for p in family(name).parameters:
            lo, hi = p.bounds(paper)
            for v in (lo, hi, p.default_on(paper)):
                if p.scale == "log" and v <= 0:
                    continue
                assert p.from_search(p.to_search(v), 12) == pytest.approx(v, rel=1e-9)


# ---------------------------------------------------------------- Xin-Kaneda physics
def _w(ctrl: EnergyLQR, x) -> float:
    return ctrl.lyapunov(np.asarray(x))


def test_energy_law_makes_w_non_increasing_without_saturation(paper):
    """Along the unsaturated swing-up law (LQR switched off), W decreases at rate k_V θ̇a²:
    checked with the adaptive integrator (1e-10 tolerances), sampled every 10 ms."""
    ctrl = EnergyLQR(paper, threshold=-1.0, kick_energy=0.0)  # never LQR, no kick
    for x0 in ([2.5, 0.5, 0.0, 0.0], [1.0, -1.0, 0.3, 0.0], [-2.0, 2.0, 0.0, 1.0]):
        tr = simulate(paper, ctrl, np.array(x0), 3.0, dt=1e-2, method="adaptive",
                      rtol=1e-10, atol=1e-10)  # fmt: skip
        w = np.array([_w(ctrl, x) for x in tr.x])
        # wrapped θa is constant in sign over these runs (no wrap crossing): W is smooth
        assert np.all(np.diff(w) <= 1e-6 * w[0]), np.diff(w).max()
        assert w[-1] < w[0]


def test_energy_law_denominator_is_positive_with_kd_above_its_bound(paper):
    b = gain_bounds(paper)
    p = paper.as_array()
    rng = np.random.default_rng(3)
    kd = 1.001 * b["k_D_min"]
    for _ in range(2000):
        thp, tha = rng.uniform(-np.pi, np.pi, 2)
        dthp, dtha = rng.uniform(-10, 10, 2)
        mpp, mpa, maa = _mass(p, thp, tha)
        kin, pot = _energy(p, thp, tha, dthp, dtha)
        den = (kin + pot - b["E_r"]) * (mpp * maa - mpa * mpa) + kd * mpp
        assert den > 0


def test_energy_law_kp_bound_leaves_only_straight_equilibria(paper):
    """Above k_P_min, no rest state with bp = 0 and θa ≠ 0 satisfies k_P θa = (E_r − V) ba;
    just below it, one does (the bound is tight on the grid)."""
    b = gain_bounds(paper)
    p = paper.as_array()
    a1 = paper.mp * paper.lcp + paper.ma * paper.lp
    a2 = paper.ma * paper.lca

    def residual_sign_changes(kp):
        changes = 0
        for branch in (0.0, math.pi):
            prev = None
            for a in np.linspace(-math.pi, math.pi, 4001)[1:-1]:
                if abs(a) < 1e-6:
                    prev = None
                    continue
                phi = math.atan2(a2 * math.sin(a), a1 + a2 * math.cos(a))
                thp = branch - phi
                _, pot = _energy(p, thp, a, 0.0, 0.0)
                _, ba = _bias(p, thp, a, 0.0, 0.0)
                r = kp * a - (b["E_r"] - pot) * ba
                s = np.sign(r) * np.sign(a)  # same sign as a: no root between
                if prev is not None and s != prev:
                    changes += 1
                prev = s
        return changes

    assert residual_sign_changes(1.01 * b["k_P_min"]) == 0
    assert residual_sign_changes(0.9 * b["k_P_min"]) > 0


def test_energy_law_refuses_gains_below_the_bounds(paper):
    b = gain_bounds(paper)
    with pytest.raises(ValueError, match="k_d must exceed"):
        EnergyLQR(paper, k_d=0.5 * b["k_D_min"])
    with pytest.raises(ValueError, match="k_p must exceed"):
        EnergyLQR(paper, k_p=0.5 * b["k_P_min"])


def test_kick_moves_the_hanging_rest_state(paper):
    x = np.array([math.pi, 0.0, 0.0, 0.0])
    c = EnergyLQR(paper, kick=25.0)
    assert c(0.0, x) == 25.0
    off = EnergyLQR(paper, kick_energy=0.0)
    assert abs(off(0.0, x)) < 1e-9  # an equilibrium of the bare law


# ----------------------------------------------------------------------- design files
def test_design_file_round_trips_and_refuses_bad_content(paper, tmp_path):
    d = Design("comsip_then_lqr", {"threshold": 300.0}, paper, 500.0,
               {"variant": "consistent"}, {"design_set": "torus 3"}, {"fraction": 0.5})  # fmt: skip
    path = save(d, tmp_path / "d.json")
    back = load(path)
    assert back == d and back.values["threshold"] == 300.0
    x = np.array([0.2, 0.1, 0.0, 0.0])
    assert back.controller(0.0, x) == d.controller(0.0, x)
    assert back.torque_limit == 500.0 and back.params == paper
    bad = json.loads(path.read_text())
    bad["colour"] = "red"
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    with pytest.raises(ValueError, match="unknown key"):
        load(tmp_path / "bad.json")
    (tmp_path / "junk.json").write_text("{nope")
    with pytest.raises(ValueError, match="junk.json: not JSON .line 1"):
        load(tmp_path / "junk.json")
    with pytest.raises(ValueError, match="cannot read design file"):
        load(tmp_path / "missing.json")


# ------------------------------------------------------------------ graded objective
def test_closeness_is_one_at_upright_and_monotone_in_distance():
    k = 5
    dist = np.linspace(0.0, 1.0, 6)
    x = np.zeros((6, k, 4))
    x[:, :, 0] = dist[:, None]
    c = closeness(x)
    assert c[0] == 1.0
    assert np.all(np.diff(c) < 0)  # farther from upright: strictly less close
    x[1, 2] = np.nan  # a diverged sample counts 0
    assert closeness(x)[1] < c[1]
    y = x[:1].copy()
    y[..., 0] = 2 * np.pi  # wrapped: one turn is upright again
    assert closeness(y)[0] == 1.0


def test_graded_objective_ranks_designs_that_converge_nowhere():
    """Two designs with k = 0: the lexicographic value ties, the graded one ranks the closer."""
    base = dict(n=10, converged=0, settle_steps=0, steps=1000, mean_settle=math.nan,
                max_torque=50.0)  # fmt: skip
    far, near = Score(**base, closeness=0.1), Score(**base, closeness=0.4)
    assert far.value == near.value
    assert near.graded_value > far.graded_value and near.graded_key < far.graded_key
    one = Score(**{**base, "converged": 1, "settle_steps": 999}, closeness=0.0)
    assert one.graded_value > near.graded_value  # one more converged row always wins


def test_graded_evaluation_prefers_the_controller_that_holds_closer(paper):
    """On the toy case of LQR near upright, a start nearer upright is closer on average."""
    lqr_near = evaluate("lqr", paper, None, np.array([[0.001, 0.0, 0.0, 0.0]]), 3.0)
    lqr_far = evaluate("lqr", paper, None, np.array([[0.2, 0.3, 0.0, 0.0]]), 3.0)
    assert lqr_near.converged == 1 and lqr_far.converged == 0
    assert lqr_far.closeness < 1.0 and lqr_near.closeness == 1.0  # C = 1 when all converge


# ------------------------------------------------------------------------- the search
@pytest.mark.parametrize("sampler", ["tpe", "cmaes"])
def test_searches_are_reproducible_per_seed_and_resume_bit_for_bit(paper, sampler, tmp_path):
    x0s = design_set("torus", n=2)
    kw = dict(sampler=sampler, torque_limit=300.0, t_final=2.5, n_startup=2,
              search=("Kpt", "threshold"))  # fmt: skip
    a = tune_design("comsip_then_lqr", paper, x0s, 4, seed=3, **kw)
    b = tune_design("comsip_then_lqr", paper, x0s, 4, seed=3, **kw)
    np.testing.assert_array_equal(a.history["vectors"], b.history["vectors"])
    url = f"sqlite:///{tmp_path / 's.db'}"
    tune_design("comsip_then_lqr", paper, x0s, 2, seed=3, storage=url, **kw)
    c = tune_design("comsip_then_lqr", paper, x0s, 4, seed=3, storage=url, **kw)
    np.testing.assert_array_equal(a.history["vectors"], c.history["vectors"])
    assert c.resumed_from == 2 and a.history["reference"][0]
    assert a.values["threshold"] > 0 and set(a.values) == set(family("comsip_then_lqr").names)


def test_search_refuses_a_reference_outside_its_range(paper):
    with pytest.raises(ValueError, match="outside the search ranges of threshold"):
        tune_design("comsip_then_lqr", paper, design_set("torus", n=2), 1, t_final=2.5,
                    search=("threshold",), ranges={"threshold": (1.0, 10.0)})  # fmt: skip


# ------------------------------------------------------------------------- the ROA
def test_shell_samples_lie_on_the_level(paper):
    rng = np.random.default_rng(0)
    S = make_controller("lqr", paper).S
    x = sample_shell(S, 2.5, 50, rng)
    np.testing.assert_allclose(cost_to_go(S, x), 2.5, rtol=1e-9)


def test_roa_estimate_is_conservative_on_fresh_samples(paper):
    """No fresh sample inside the estimated level fails (LQR, 300 N m)."""
    est = estimate_lqr_roa(paper, torque_limit=300.0, rho_max=20.0, n_samples=200,
                           t_final=6.0, seed=1)  # fmt: skip
    assert 0 < est.rho < 20.0 and len(est.counterexamples) >= 1
    assert np.all(cost_to_go(est.S, est.counterexamples) > est.rho)
    rng = np.random.default_rng(99)
    x = sample_shell(est.S, est.rho * np.sqrt(rng.random(200)), 200, rng)
    lqr = make_controller("lqr", paper)
    res = simulate_many(paper, lqr, x, 6.0, torque_limit=300.0)
    assert res.converged.all()


def test_mode_switches_counts_changes_of_the_stateless_switch():
    S = np.eye(4)
    x = np.zeros((1, 6, 4))
    x[0, :, 0] = [0.0, 2.0, 0.0, 2.0, 2.0, np.nan]  # in, out, in, out, out, (gone)
    assert mode_switches(x, S, 1.0).tolist() == [3]


# ------------------------------------------------------------------------------ the CLI
def test_cli_family_search_writes_a_design_that_every_command_takes(tmp_path, capsys):
    from acrobot.cli import main

    out = tmp_path / "best.json"
    code = main(["tune", "--controller", "comsip_then_lqr", "--sampler", "cmaes", "--set",
                 "torus", "--n", "2", "--t-final", "2.5", "--torque-limit", "400", "--budget",
                 "2", "--fast", "--write-design", str(out)])  # fmt: skip
    text = capsys.readouterr().out
    assert code == 0 and "exact kernel:" in text and out.exists()
    d = load(out)
    assert d.family == "comsip_then_lqr" and d.torque_limit == 400.0
    assert d.found_for["design_set"]["kind"] == "torus" and d.scores["n"] == 4
    assert main(["simulate", "--design", str(out), "--t-final", "0.5"]) == 0
    assert "comsip" in capsys.readouterr().out.lower()


def test_cli_family_search_refuses_bad_requests_in_one_line(capsys):
    from acrobot.cli import main

    assert main(["tune", "--controller", "lqr", "--t-final", "3", "--budget", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nothing to search" in err[0]
    assert main(["tune", "--controller", "spong", "--range", "k_e=5,1", "--budget", "1"]) == 2
    assert "lo must not exceed hi" in capsys.readouterr().err
