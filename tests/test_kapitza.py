"""The Kapitza analysis of Acrobot runs (:mod:`acrobot.analysis.kapitza.acrobot`) and its CLI.

- the "realised" CoM forces against finite differences of the simulated CoM motion;
- the binned effective potential on the classic Kapitza pendulum against its closed form and
  against the pendulum's own slow motion;
- the paper's Fig. 2 case, the grid confusion matrix, the figures and ``acrobot kapitza``.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from acrobot.analysis.kapitza.acrobot import kapitza_analysis
from acrobot.analysis.kapitza.fig2 import (
    FIG2_GAINS,
    envelope_decay,
    fig2_spectrum,
    simulate_recorded,
)
from acrobot.analysis.kapitza.forces import com_forces
from acrobot.analysis.kapitza.method import select_peaks, split_slow_fast
from acrobot.analysis.kapitza.pendulum import (
    pendulum_effective_potential,
    pendulum_is_stable,
    pendulum_threshold_omega,
)
from acrobot.analysis.kapitza.potential import direction_potential
from acrobot.analysis.kapitza.prediction import kapitza_prediction_vs_convergence
from acrobot.cli import main
from acrobot.controllers import ComSip
from acrobot.params import AcrobotParams
from acrobot.simulate import Push, simulate

PAPER = AcrobotParams.paper()

_SCRIPT = Path(sys.executable).with_name("acrobot")
CLI = (
    [str(_SCRIPT)]
    if _SCRIPT.exists()
    else [sys.executable, "-c", "import sys; from acrobot.cli import main; sys.exit(main())"]
)


def cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


# ----------------------------------------------------------------------- CoM forces
@pytest.fixture(scope="module")
def smooth_run():
    """2 s of the Fig. 3 case with the torque re-evaluated at every RK4 stage (zoh=False), so
    that u(t) and the accelerations are smooth and central differences apply; a constant tip
    push over the whole run checks that the push enters the accelerations."""
    ctrl = ComSip(PAPER)
    x0 = np.radians([10.0, -35.0, 0.0, 0.0])
    return simulate(PAPER, ctrl, x0, 2.0, dt=1e-3, zoh=False, push=Push(3.0, -2.0, 0.0, 10.0))


def test_realised_forces_match_finite_differences_of_the_com_motion(smooth_run):
    traj = smooth_run
    p = traj.params
    ms, g, dt = p.ms, p.g, traj.info["dt"]
    ths, rs, dths, _ = traj.sip.T
    F_t, F_r = com_forces(traj)
    # tangential: d/dt(ms rs² θ̇s) = rs F_t + ms g rs sin θs (torque about the base)
    L = ms * rs**2 * dths
    torque = rs * F_t + ms * g * rs * np.sin(ths)
    fd = (L[2:] - L[:-2]) / (2 * dt)
    # central-difference error dt²/6 |L'''|, L''' = torque'' estimated by second differences
    # of the torque itself; x2 safety. The RK4 states' own error is O(dt⁴), far below.
    d2 = np.abs(torque[2:] - 2 * torque[1:-1] + torque[:-2]) / dt**2
    tol_t = 2 * dt**2 / 6 * np.max(d2) + 1e-9 * np.max(np.abs(torque))
    assert np.max(np.abs(fd - torque[1:-1])) <= tol_t
    # radial: ms (r̈s - rs θ̇s²) + ms g cos θs = F_r, r̈s by the second central difference
    # (error dt²/12 |rs''''|, bounded with the second difference of F_r / ms, x2 safety)
    rdd = (rs[2:] - 2 * rs[1:-1] + rs[:-2]) / dt**2
    fr_fd = ms * (rdd - rs[1:-1] * dths[1:-1] ** 2) + ms * g * np.cos(ths[1:-1])
    d2r = np.abs(F_r[2:] - 2 * F_r[1:-1] + F_r[:-2]) / dt**2
    tol_r = 2 * dt**2 / 12 * np.max(d2r) + ms * 4e-16 / dt**2  # + rounding of rs at 1e-16
    assert np.max(np.abs(fr_fd - F_r[1:-1])) <= tol_r + 1e-6 * np.max(np.abs(F_r))
    # the check is not vacuous: the forces vary by far more than the tolerances
    assert np.ptp(F_t) > 100 * tol_t and np.ptp(F_r) > 100 * tol_r


@pytest.mark.parametrize("variant", ["literal", "consistent"])
def test_forces_at_rest_upright_are_the_weight(variant):
    # At x = 0 with τa = 0 the base carries the weight: F_r = ms g, F_t = 0, realised and
    # commanded (Ts = Rs = E = 0, G = ms g in both variants). Rounding level: 1e-9 N.
    ctrl = ComSip(PAPER, variant=variant)
    traj = simulate(PAPER, ctrl, np.zeros(4), 0.01, dt=1e-3)
    for kind in ("realised", "commanded"):
        F_t, F_r = com_forces(traj, ctrl, kind)
        np.testing.assert_allclose(F_t, 0.0, atol=1e-9)
        np.testing.assert_allclose(F_r, PAPER.ms * PAPER.g, rtol=1e-12)


def test_commanded_forces_need_the_comsip_controller(smooth_run):
    with pytest.raises(ValueError, match="controller"):
        com_forces(smooth_run, None, "commanded")
    with pytest.raises(ValueError, match="kind"):
        com_forces(smooth_run, None, "wished")


# ----------------------------------------------------------------------- Kapitza pendulum
@pytest.fixture(scope="module")
def kapitza_pendulum():
    """Inverted pendulum, pivot y_p = a cos(ωt), ω twice the Floquet threshold, released at
    0.2 rad: it rocks slowly about upright. Returns (t, φ, F, l, a, ω, m, g)."""
    length, amp, g, m = 1.0, 0.05, 9.81, 1.0
    w = 2.0 * pendulum_threshold_omega(length, amp, g)
    period = 2 * math.pi / w
    t = np.arange(0.0, 6.0, period / 128)

    def rhs(tt, y):
        return [y[1], (g - amp * w * w * math.cos(w * tt)) / length * math.sin(y[0])]

    sol = solve_ivp(rhs, (0, t[-1]), [0.2, 0.0], method="DOP853", t_eval=t, rtol=1e-10,
                    atol=1e-12)  # fmt: skip
    phi = sol.y[0]
    # tangential force on the bob beyond gravity, in the pivot frame: m y_p'' sin φ
    force = -m * amp * w * w * np.cos(w * t) * np.sin(phi)
    return t, phi, force, length, amp, w, m, g


def test_binned_effective_potential_of_the_kapitza_pendulum(kapitza_pendulum):
    t, phi, force, length, amp, w, m, g = kapitza_pendulum
    assert pendulum_is_stable(length, amp, w, g, method="floquet")
    d = direction_potential(t, phi, force, w, mass=m, scale=length, bins=12, x_sim=0.0,
                            static=lambda X: m * g * length * np.cos(X),
                            static_d2=-m * g / length, fit_range=0.3)  # fmt: skip
    ok = np.isfinite(d.U_eff)
    assert ok.sum() >= 10
    # eq. (47) in closed form (the validated pendulum_effective_potential of kapitza.pendulum, which
    # samples the forcing at frozen X): U_eff - U = m a² ω² sin²X / 4.
    X, U, U_eff = pendulum_effective_potential(length, amp, w, g, m, x_grid=d.X[ok])
    theory = U_eff - U
    np.testing.assert_allclose(theory, m * amp**2 * w**2 * np.sin(X) ** 2 / 4, rtol=1e-6)
    # Binned from the moving pendulum: each bin mixes windows over a width h (h²/12 spread of
    # X, i.e. ~0.2 % of the largest term) and the windowed X moves within a period; first-order
    # averaging neglects O((a/l)²) = 0.25 %. Allow 1 % of the largest value.
    assert np.max(np.abs(d.U_pond[ok] - theory)) <= 0.01 * np.max(theory)
    # the minimum sits at upright: one of the two bins around X = 0
    assert d.interior and abs(d.X_min) <= np.max(np.diff(d.edges))
    # The curvature of U_eff predicts the slow motion: m (2π f_slow)² = k_eff, with f_slow
    # from the half-cycles of the slow angle. Theory k = m a²ω²/(2 l²) - m g / l; the 0.2 rad
    # amplitude softens the sin² term by ~X²/3 ≈ 1.3 %; allow 5 %.
    slow, _ = split_slow_fast(t, phi, w)
    env = envelope_decay(t, slow, 2 * math.pi / w)
    k_motion = m * (2 * math.pi * env.lobe_frequency) ** 2
    k_theory = m * amp**2 * w**2 / (2 * length**2) - m * g / length
    assert d.stiffness["effective"] == pytest.approx(k_theory, rel=0.05)
    assert k_motion == pytest.approx(k_theory, rel=0.05)
    # no damping: the envelope neither grows nor decays on the slow time scale (|rate| << Ω)
    assert abs(env.decay_rate) < 0.05 * math.sqrt(k_theory / m)


def test_select_peaks_skips_harmonics_and_orders_fast_slow():
    peaks = [(3.2, 0.6), (6.4, 0.2), (0.08, 0.1)]
    fast, slow = select_peaks(peaks, separation=3.0)
    assert fast == (3.2, 0.6) and slow == (0.08, 0.1)
    assert select_peaks([(1.0, 1.0), (1.5, 0.5)]) == ((1.0, 1.0), None)
    assert select_peaks([]) == (None, None)


def test_envelope_decay_of_a_damped_oscillation():
    # x = e^{-σt} cos(Ωt): decay rate σ and lobe frequency Ω/2π. The envelope points are lobe
    # maxima, which sit slightly before the cosine's peaks: a shift common to all lobes, so σ
    # is exact up to rounding of the sampling (dt = 1 ms): allow 1 %.
    t = np.arange(0.0, 30.0, 1e-3)
    sigma, big_omega = 0.3, 2 * math.pi * 0.25
    env = envelope_decay(t, np.exp(-sigma * t) * np.cos(big_omega * t), period=0.1, tail=0.1)
    assert env.decays
    assert env.decay_rate == pytest.approx(sigma, rel=0.01)
    assert env.lobe_frequency == pytest.approx(0.25, rel=0.01)


# ----------------------------------------------------------------------- the Acrobot
@pytest.fixture(scope="module")
def fig2():
    return fig2_spectrum(t_final=12.0)


def test_fig2_has_two_separated_frequencies(fig2):
    r = fig2.analysis
    assert fig2.fast is not None and fig2.slow is not None
    # fast: the spinning active joint, at θa's rotation rate (1 % = the spectral resolution
    # 1/12 s against ~3 Hz plus the drift of the spin rate over the run)
    assert r.helicopter
    assert fig2.fast[0] == pytest.approx(abs(fig2.theta_a_rate), rel=0.02)
    # well above the gravity rate of the SIP, the slow one well below it
    assert 2 * math.pi * fig2.fast[0] > 3 * r.omega0
    assert 2 * math.pi * fig2.slow[0] < r.omega0
    assert fig2.fast[0] / fig2.slow[0] > 10
    assert r.fast_forcing
    # the paper: the slow waveform "seems to be diminishing as time increases"
    assert fig2.envelope.decays
    assert fig2.freq.shape == fig2.amplitude.shape


def test_kapitza_result_is_consistent(fig2):
    r = fig2.analysis
    for d in (r.tangential, r.radial):
        n_bins = d.edges.size - 1
        assert d.X.shape == d.counts.shape == d.U.shape == d.U_eff.shape == (n_bins,)
        assert d.a.shape == d.b.shape == d.power.shape == (n_bins, r.n_harmonics)
        ok = np.isfinite(d.U_eff)
        # eq. (47): U_eff - U = Σ power_k / k² / (4 m ω²) >= 0
        k = np.arange(1, r.n_harmonics + 1)
        pond = (d.power[ok] / k**2).sum(axis=1) / (4 * d.mass * r.omega**2)
        np.testing.assert_allclose(d.U_eff[ok] - d.U[ok], pond, rtol=1e-12)
        # power >= a² + b² of the bin means (Jensen), to rounding
        assert np.all(d.power[ok] >= (d.a[ok] ** 2 + d.b[ok] ** 2) * (1 - 1e-12))
        # every window counted once, X_min is one of the valid bins
        assert d.X_min in d.X[ok]
    assert r.window == pytest.approx(2 * math.pi / r.omega)
    assert r.predicted_stable == (
        r.fast_forcing and r.tangential.interior and abs(r.tangential.X_min) < r.tolerance
    )


def test_no_fast_forcing_at_rest_is_predicted_unstable():
    # at rest upright nothing oscillates: no spectral peak, no ω, U_eff = U (gravity, a
    # maximum at upright), so the rule says "not stable" although the run stays balanced
    ctrl = ComSip(PAPER)
    traj = simulate(PAPER, ctrl, np.zeros(4), 3.0, dt=1e-3)
    r = kapitza_analysis(traj)
    assert not r.fast_forcing and not r.predicted_stable
    assert math.isnan(r.omega)


def test_confusion_matrix_sums_to_the_grid():
    ang = np.radians([-20.0, 0.0, 20.0])
    x0s = np.array([[a, b, 0.0, 0.0] for a in ang for b in ang])
    out = kapitza_prediction_vs_convergence(
        PAPER, ComSip(PAPER, gains=FIG2_GAINS), x0s, 4.0, dt=2e-4, record_every=5
    )
    for key, actual in (("confusion", "converged"), ("confusion_slow", "slow_upright")):
        c = getattr(out, key)
        assert sum(c.values()) == len(x0s)
        assert c["TP"] == int(np.sum(out.predicted & getattr(out, actual)))
        assert c["TN"] == int(np.sum(~out.predicted & ~getattr(out, actual)))
    for key in ("predicted", "converged", "slow_upright", "fast_forcing", "x_min", "status"):
        assert getattr(out, key).shape == (len(x0s),)
    # the rule: a row predicted stable has a fast forcing
    assert np.all(out.fast_forcing[out.predicted])


def test_bad_arguments_raise_value_error(fig2):
    traj = fig2.traj
    with pytest.raises(ValueError):
        kapitza_analysis(traj, n_harmonics=0)
    with pytest.raises(ValueError):
        kapitza_analysis(traj, transient=1e3)
    with pytest.raises(ValueError):
        kapitza_analysis(traj, omega=-1.0)


# ----------------------------------------------------------------------- figures
def test_figures_draw(fig2, tmp_path):
    from acrobot.viz.kapitza import plot_effective_potential, plot_fig2

    f1 = plot_effective_potential(fig2.analysis)
    f2 = plot_fig2(fig2)
    assert len(f1.axes) == 2 and len(f2.axes) == 2
    # the simulated slow equilibrium is drawn as a vertical line in both panels
    for ax in f1.axes:
        assert any(len(set(line.get_xdata())) == 1 for line in ax.get_lines())
    out = tmp_path / "k.png"
    f1.savefig(out)
    assert out.stat().st_size > 0


# ----------------------------------------------------------------------- CLI
def test_cli_default_case_script_writes_the_plot(tmp_path):
    png = tmp_path / "k.png"
    r = subprocess.run([*CLI, "kapitza", "--plot", str(png)], capture_output=True, text=True,
                       timeout=180)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "gains 200,100,0,100" in r.stdout and "x0 28,0,0,0" in r.stdout
    assert "30 s, dt 0.0001 s kept every 10" in r.stdout
    for head in ("ω:", "θs fast peak:", "θs slow peak:", "slow envelope:", "tangential:",
                 "radial:", "prediction:"):  # fmt: skip
        assert head in r.stdout
    assert png.stat().st_size > 0


def test_cli_from_saved_trajectory(capsys, tmp_path):
    ctrl = ComSip(PAPER, gains=FIG2_GAINS)
    traj = simulate_recorded(PAPER, ctrl, np.radians([28.0, 0, 0, 0]), 6.0, 2e-4, 5)
    for suffix in (".npz", ".csv"):
        path = tmp_path / f"run{suffix}"
        traj.save(path)
        code, out, err = cli(capsys, "kapitza", "--from", str(path))
        assert code == 0, err
        assert f"trajectory {path}" in out and "ω:" in out
    code, out, err = cli(capsys, "kapitza", "--from", str(path), "--kind", "commanded",
                         "--gains", "200,100,0,100")  # fmt: skip
    assert code == 0, err
    assert "commanded forces" in out


@pytest.mark.parametrize(
    "args",
    [
        ["kapitza", "--from", "/nonexistent/run.npz"],
        ["kapitza", "--from", "x.npz", "--x0", "1,2,3,4"],
        ["kapitza", "--transient", "-1", "--t-final", "1"],
        ["kapitza", "--t-final", "1", "--dt", "1e-9"],
        ["kapitza", "--x0", "1,2"],
        ["kapitza", "--plot", "/nonexistent/dir/k.png"],
    ],
    ids=["missing-file", "from-and-sim", "transient", "too-many-steps", "usage", "plot-dir"],
)
def test_cli_bad_input_is_one_line_exit_2(capsys, args):
    code, out, err = cli(capsys, *args)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "error:" in err
    assert "Traceback" not in err


def test_cli_script_bad_input_has_no_traceback():
    r = subprocess.run([*CLI, "kapitza", "--from", "/nonexistent/run.npz"], capture_output=True,
                       text=True, timeout=120)  # fmt: skip
    assert r.returncode == 2
    assert len(r.stderr.splitlines()) == 1 and "Traceback" not in r.stderr


@pytest.mark.parametrize("variant", ["literal", "consistent"])
def test_commanded_forces_are_the_controller_terms(smooth_run, variant):
    # F_t = (E + Ts)/rs, F_r = Rs + G with E, G, Ts, Rs from ComSip.terms: the same compiled
    # _comsip, so equal to rounding of the division (1e-12 relative to the force scale).
    ctrl = ComSip(smooth_run.params, (900.0, 900.0, 350.0, -900.0), variant)
    F_t, F_r = com_forces(smooth_run, ctrl, "commanded")
    rs = smooth_run.r_s
    for k in range(0, smooth_run.t.size, max(1, smooth_run.t.size // 50)):
        terms = ctrl.terms(smooth_run.x[k])
        scale = 1.0 + abs(F_t[k]) + abs(F_r[k])
        assert F_t[k] == pytest.approx((terms["E"] + terms["Ts"]) / rs[k], abs=1e-12 * scale)
        assert F_r[k] == pytest.approx(terms["Rs"] + terms["G"], abs=1e-12 * scale)
    assert np.ptp(F_t) > 1e-3 and np.ptp(F_r) > 1e-3  # the run does move the forces
