"""The CoM-SIP controller eq. (6)–(28), LQR and the saturation wrapper."""

from __future__ import annotations

import numpy as np
import pytest

from acrobot import LQR, AcrobotParams, ComSip, Saturated, SimulationError, simulate
from acrobot import dynamics as dyn
from acrobot.analysis.linear import closed_loop_eigenvalues
from acrobot.criteria import ConvergenceCriterion

from .test_dynamics import RIGID, random_states

PAPER = AcrobotParams.paper()
PRINTED_GAINS = (900.0, 900.0, 350.0, -900.0)


@pytest.mark.parametrize("variant", ["literal", "consistent"])
def test_zero_torque_at_upright_for_any_gains(variant):
    rng = np.random.default_rng(20)
    for params in (PAPER, RIGID):
        for _ in range(20):
            gains = tuple(rng.uniform(-1000, 1000, size=4))
            assert ComSip(params, gains, variant)(0.0, np.zeros(4)) == 0.0


@pytest.mark.parametrize("variant", ["literal", "consistent"])
def test_realised_elbow_acceleration_equals_command(variant):
    for params in (PAPER, RIGID):
        ctrl = ComSip(params, PRINTED_GAINS, variant)
        for x in random_states(100, seed=21):
            terms = ctrl.terms(x)
            if abs(terms["denominator"]) < 1e-6:
                continue  # (25) is ill-conditioned there; studied in the reproduction
            realised = dyn.forward_dynamics(params, x, terms["tau"])[3]
            # (26) inverts the plant's elbow row exactly; rounding ~1e-12 relative to τ/Maa
            assert realised == pytest.approx(terms["ddtha_cmd"], rel=1e-9, abs=1e-9)


def test_literal_closed_loop_linearisation_matches_reading():
    """docs/reading.md (defect 13): eigenvalues about −57.1, −0.94, 0, 0 for the printed gains."""
    ev = closed_loop_eigenvalues(PAPER, ComSip(PAPER, PRINTED_GAINS, "literal"))
    assert ev[0].real == pytest.approx(-57.1, abs=0.05)
    assert ev[1].real == pytest.approx(-0.94, abs=0.005)
    # central differences at eps = 1e-6 leave ~1e-6 in the double zero; two zero
    # eigenvalues perturbed by δ split as ~√δ, hence the looser bound
    assert np.all(np.abs(ev[2:]) < 5e-3)
    assert np.all(np.abs(ev.imag[:2]) < 1e-6)


def test_consistent_variant_differs_and_is_an_equilibrium_too():
    lit = ComSip(PAPER, PRINTED_GAINS, "literal")
    con = ComSip(PAPER, PRINTED_GAINS, "consistent")
    x = np.array([0.2, -0.4, 0.1, 0.3])
    assert lit(0, x) != pytest.approx(con(0, x), rel=1e-3)
    ev = closed_loop_eigenvalues(PAPER, con)
    assert np.all(np.isfinite(ev))


def test_comsip_input_validation():
    with pytest.raises(ValueError, match="variant"):
        ComSip(PAPER, PRINTED_GAINS, "other")
    with pytest.raises(ValueError, match="gains"):
        ComSip(PAPER, (1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="gains"):
        ComSip(PAPER, (1.0, 2.0, 3.0, float("nan")))


@pytest.mark.parametrize("params", [PAPER, AcrobotParams.spong()])
def test_lqr_closed_loop_is_hurwitz(params):
    ctrl = LQR(params)
    a, b = dyn.linearize_upright(params)
    ev = np.linalg.eigvals(a - b @ ctrl.K[None, :])
    assert np.all(ev.real < 0)
    # and the nonlinear closed loop linearises to the same matrix
    ev_fd = closed_loop_eigenvalues(params, ctrl)
    np.testing.assert_allclose(np.sort_complex(ev_fd), np.sort_complex(ev), rtol=1e-5)


@pytest.mark.parametrize("offset", [(5, 0), (0, 5), (5, -5), (-5, 5)])
def test_lqr_settles_from_5_degree_offsets_on_spong_acrobot(spong_plant, offset):
    x0 = np.radians([offset[0], offset[1], 0.0, 0.0])
    tr = simulate(spong_plant, LQR(spong_plant), x0, t_final=6.0, dt=1e-3)
    converged, settle = ConvergenceCriterion().evaluate(tr.t, tr.x)
    assert converged and settle < 4.0


@pytest.mark.parametrize("offset", [(0.5, 0), (0, 0.5), (0.5, -0.5), (-0.5, 0.5)])
def test_lqr_on_paper_acrobot_settles_only_from_small_offsets(offset):
    """Measured: on the paper's plant LQR's region of attraction is tiny (its unstable
    ±3.0/s mode is barely controllable: the controllability matrix's smallest singular
    value is 0.012 against Spong's 0.076), so it settles from 0.5° but not from 5°."""
    x0 = np.radians([offset[0], offset[1], 0.0, 0.0])
    tr = simulate(PAPER, LQR(PAPER), x0, t_final=6.0, dt=1e-3)
    converged, _ = ConvergenceCriterion().evaluate(tr.t, tr.x)
    assert converged
    with pytest.raises(SimulationError):
        simulate(PAPER, LQR(PAPER), np.radians([5.0, 0, 0, 0]), t_final=3.0, dt=1e-3)


def test_saturated_clips():
    ctrl = Saturated(LQR(PAPER), 10.0)
    x = np.radians([20.0, 0.0, 0.0, 0.0])
    assert abs(LQR(PAPER)(0, x)) > 10
    assert abs(ctrl(0, x)) == 10.0
    spec = Saturated(Saturated(ComSip(PAPER), 50.0), 20.0).kernel_spec()
    assert spec.torque_limit == 20.0 and spec.kind == 1
    with pytest.raises(ValueError):
        Saturated(LQR(PAPER), 0.0)


@pytest.mark.parametrize("variant", ["literal", "consistent"])
def test_terms_e_and_g_follow_the_variant(variant):
    """``terms()`` exposes E (25) and G (22) of the variant, as the module docstring writes
    them from the SIP state; the torque is the same as the call's."""
    from acrobot.com import sip_state

    ms, g = PAPER.ms, PAPER.g
    ctrl = ComSip(PAPER, PRINTED_GAINS, variant)
    for x in random_states(50, seed=22):
        ths, rs, dths, drs = sip_state(PAPER, x)
        if variant == "literal":
            e = ms * g * np.sin(ths) + ms * rs * dths * drs  # (25): E as printed
            gg = ms * g * np.cos(ths) + ms * rs * dths**2  # (22): G as printed
        else:
            e = -ms * g * rs * np.sin(ths) + 2.0 * ms * rs * drs * dths  # (25): consistent
            gg = ms * g * np.cos(ths) - ms * rs * dths**2  # (22): consistent
        terms = ctrl.terms(x)
        # same formulas, evaluated in another order: rounding, ~1e-15 relative to the
        # largest term (ms g ~ 30 N; ms rs θ̇s² up to ~1e4 at these rates)
        scale = ms * g + ms * rs * (dths**2 + abs(dths * drs))
        assert terms["E"] == pytest.approx(e, rel=0, abs=1e-12 * scale)
        assert terms["G"] == pytest.approx(gg, rel=0, abs=1e-12 * scale)
        assert terms["tau"] == ctrl(0.0, x)
