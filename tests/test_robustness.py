"""The robustness benchmark: its compiled loop, its seeding, its pulses and ``acrobot robustness``.

The perturbed-loop kernel (:mod:`acrobot.batch.perturbed`) with no perturbation does the
batch kernel's operations in the same order, so its recorded states and torques must equal
:func:`acrobot.batch.simulate_many`'s to ``TOL = 1e-10`` (absolute, on quantities of order
1-100: room for an equally correct rounding only; see ``tests/test_batch.py``).
The imperfections are checked against their definitions with LQR as a probe: its command is
``-K x̃`` of the state it is shown, so the applied torque of a recorded run can be recomputed
from the recorded states by hand (``PROBE_TOL = 1e-9`` N m absolute: LQR gains of order
1e3 times states of order 1e-2 give torques of order 10, evaluated in a different order by
NumPy; a wrong step index or formula is off by far more).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot.analysis.robustness import (
    CATEGORIES,
    RobustnessConfig,
    gravity_torque_scale,
    robustness_benchmark,
    robustness_starts,
)
from acrobot.batch import simulate_many
from acrobot.batch.perturbed import run_perturbed
from acrobot.cli import main
from acrobot.controllers import CONTROLLER_NAMES, make_controller
from acrobot.dynamics import _accel, bias, mass_matrix, tip_jacobian
from acrobot.dynamics import accel_tq_jit as _accel_tq
from acrobot.kernels import controller_spec
from acrobot.simulate import RUNAWAY_RATE

TOL = 1e-10  # see module docstring
PROBE_TOL = 1e-9  # see module docstring
N = 1000  # steps of 1 ms


def _run(params, ctrl, x0s, n=N, **kw):
    return run_perturbed(params.plant_array()[None], [controller_spec(ctrl)], x0s, n, 1e-3,
                         runaway=RUNAWAY_RATE, record_every=1, **kw)  # fmt: skip


# ------------------------------------------------------------------ the compiled loop
def test_accel_tq_is_accel_plus_a_passive_torque(spong_plant):
    """With τp = 0 it is _accel bit for bit; with τp it solves M q̈ = (τp, τa) + Jᵀ F − b
    (residual 1e-12: M of order 1-10 times q̈ of order 10-100, rounding of a 2x2 solve)."""
    rng = np.random.default_rng(0)
    for params in (spong_plant.replace(damping_p=0.1, coulomb_a=0.2), AcrobotParams.paper()):
        for p in (params.plant_array(), params.as_array()):
            for x in rng.uniform(-3, 3, (20, 4)):
                tau, fx, fy = rng.uniform(-5, 5, 3)
                assert _accel_tq(p, *x, 0.0, tau, fx, fy) == _accel(p, *x, tau, fx, fy)
        p = params.as_array()  # frictionless: the check below has no friction term
        for x in rng.uniform(-3, 3, (20, 4)):
            tp, tau, fx = rng.uniform(-5, 5, 3)
            acc = np.array(_accel_tq(p, *x, tp, tau, fx, 0.0))
            rhs = np.array([tp, tau]) + tip_jacobian(params, x).T @ [fx, 0.0] - bias(
                params, x[:2], x[2:])  # fmt: skip
            np.testing.assert_allclose(mass_matrix(params, x) @ acc, rhs, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_unperturbed_rows_equal_simulate_many(spong_plant, name):
    """No delay, noise, lag or pulse: the recorded states and torques are simulate_many's."""
    params = spong_plant.replace(damping_a=0.05, coulomb_p=0.02)
    ctrl = make_controller(name, params)
    x0s = np.random.default_rng(1).uniform(-0.05, 0.05, (4, 4))
    ref = simulate_many(params, ctrl, x0s, 1.0, record_every=1)
    out = _run(params, ctrl, x0s)
    np.testing.assert_allclose(out["x"], ref.x, rtol=0, atol=TOL)
    np.testing.assert_allclose(out["u"], ref.u, rtol=0, atol=TOL)
    np.testing.assert_allclose(out["x_final"], ref.x_final, rtol=0, atol=TOL)
    np.testing.assert_array_equal(out["k_fail"] >= 0, ref.diverged)


def _lqr_cmd(k: np.ndarray, x: np.ndarray) -> np.ndarray:
    ang = np.pi - np.mod(np.pi - x[..., :2], 2 * np.pi)
    return -(ang @ k[:2] + x[..., 2:] @ k[2:])


def test_delay_lag_and_noise_follow_their_definitions(spong_plant):
    """LQR as a probe: u_k = -K x_{k-d} (delay), u_k = u_{k-1} + κ (cmd_k − u_{k-1}) from
    u_{-1} = 0 (lag), u_k = -K (x_k + (0, 0, ν_k)) + ε_k (noise)."""
    lqr = make_controller("lqr", spong_plant)
    x0 = np.array([[0.01, -0.01, 0.0, 0.0]])
    d = 7
    out = _run(spong_plant, lqr, x0, delays=d)
    x, u = out["x"][0], out["u"][0]
    cmd = _lqr_cmd(lqr.K, x)
    np.testing.assert_allclose(u[d:], cmd[:-d], rtol=0, atol=PROBE_TOL)
    np.testing.assert_allclose(u[:d], cmd[0], rtol=0, atol=PROBE_TOL)  # sees x0 until then
    for kappa in (0.3, 1.7):
        out = _run(spong_plant, lqr, x0, lags=kappa)
        x, u = out["x"][0], out["u"][0]
        cmd = _lqr_cmd(lqr.K, x)
        prev = np.concatenate([[0.0], u[:-1]])
        np.testing.assert_allclose(u, prev + kappa * (cmd - prev), rtol=0, atol=PROBE_TOL)
    rng = np.random.default_rng(5)
    nu, eps = 0.05 * rng.standard_normal((1, N + 1, 2)), 0.3 * rng.standard_normal((1, N + 1))
    out = _run(spong_plant, lqr, x0, vnoise=nu, tnoise=eps)
    x, u = out["x"][0], out["u"][0]
    seen = x.copy()
    seen[:, 2:] += nu[0]
    np.testing.assert_allclose(u, _lqr_cmd(lqr.K, seen) + eps[0], rtol=0, atol=PROBE_TOL)


def test_a_shoulder_pulse_moves_the_passive_joint(spong_plant):
    """A Gaussian generalised-torque pulse on the PASSIVE joint, at exactly upright where the
    unpushed plant stays at rest: the rate change right after it is the impulse through
    M(0)⁻¹ (1 % tolerance: during the ±6σ = ±12 ms window gravity acts on the O(5e-3 rad)
    displacement and adds ~0.3 %; the held samples of a Gaussian 2 steps wide sum to its
    integral far more closely), and the passive angle then departs by a clear margin."""
    x0 = np.zeros((1, 4))
    mu, sigma, amp = 0.5, 0.002, 50.0  # [s, s, N m]
    pulse = np.array([[[mu, sigma, amp, 0.0]]])  # channel 0: the passive joint
    free = _run(spong_plant, None, x0)
    pushed = _run(spong_plant, None, x0, pulses=pulse)
    assert np.all(free["x"] == 0.0)  # an equilibrium: the unpushed plant does not move
    k = int(round((mu + 6 * sigma) / 1e-3))
    impulse = amp * sigma * math.sqrt(2 * math.pi)  # ∫ a exp(-(t-μ)²/2σ²) dt [N m s]
    expected = np.linalg.solve(mass_matrix(spong_plant, (0.0, 0.0)), [impulse, 0.0])
    np.testing.assert_allclose(pushed["x"][0, k, 2:], expected, rtol=0.01)
    assert abs(expected[0]) > 0.1  # [rad/s]: not a tiny effect
    assert np.max(np.abs(pushed["x"][0, :, 0] - free["x"][0, :, 0])) > math.radians(5.0)
    # under LQR the same pulse pushes the passive joint away from where it is held
    lqr = make_controller("lqr", spong_plant)
    held = _run(spong_plant, lqr, x0)
    hit = _run(spong_plant, lqr, x0, pulses=pulse)
    assert np.max(np.abs(hit["x"][0, :, 0] - held["x"][0, :, 0])) > math.radians(0.5)


def test_benchmark_pulses_reach_both_joints(spong_plant):
    """The pulses category draws pulses on channel 0 (passive) and 1 (elbow), each with the
    configured peak; with one controller the passive angle's excursion grows with the
    severity."""
    from acrobot.analysis.robustness import _cases, _pulse_rows

    cfg = RobustnessConfig(n_starts=3, t_final=4.0, categories=("pulses",), pulse=(0.0, 0.2))
    cases = [c for c in _cases(cfg, spong_plant, cfg.dt) if c.category == "pulses"]
    rows = _pulse_rows(cfg, cases[1], seed=3, starts=range(3), t_final=4.0)
    assert sorted(set(rows[:, :, 3].ravel())) == [0.0, 1.0]
    peak = 0.2 * gravity_torque_scale(spong_plant)
    assert np.all(np.abs(rows[:, :, 2]) <= peak) and np.all(np.abs(rows[:, :, 2]) >= peak / 2)
    res = robustness_benchmark(
        spong_plant, {"lqr": make_controller("lqr", spong_plant)}, cfg, seed=3
    )
    dev = {i: res.runs["max_dev_deg"][(res.runs["category"] == "pulses")
                                      & (res.runs["index"] == i)] for i in (0, 1)}  # fmt: skip
    assert np.all(dev[1] > dev[0])


# --------------------------------------------------------------------- the benchmark
def test_seed_decides_everything(spong_plant):
    """Same seed: identical runs. Other seed: other starts and noise, other outcomes."""
    ctrls = {n: make_controller(n, spong_plant) for n in ("lqr", "comsip_then_lqr")}
    cfg = RobustnessConfig.quick(n_starts=2)
    a = robustness_benchmark(spong_plant, ctrls, cfg, seed=1)
    b = robustness_benchmark(spong_plant, ctrls, cfg, seed=1)
    c = robustness_benchmark(spong_plant, ctrls, cfg, seed=2)
    for key in a.runs:
        np.testing.assert_array_equal(a.runs[key], b.runs[key])
    assert a.scores() == b.scores()
    assert not np.array_equal(robustness_starts(1, 2, 2.0), robustness_starts(2, 2, 2.0))
    noisy = np.isin(a.runs["category"], ["velocity_noise", "torque_noise", "pulses"])
    assert not np.array_equal(a.runs["max_dev_deg"][noisy], c.runs["max_dev_deg"][noisy])
    # the same draws for every controller (common random numbers): same starts per row
    np.testing.assert_array_equal(
        a.runs["start"][a.runs["controller"] == "lqr"],
        a.runs["start"][a.runs["controller"] == "comsip_then_lqr"],
    )


def test_held_rule_and_nominal_column(spong_plant):
    """Nominal runs are simulate_many's from the same starts; held is: not diverged and both
    wrapped angles below hold_deg at every sample (recomputed from the trajectories)."""
    ctrls = {n: make_controller(n, spong_plant) for n in ("lqr", "ncpfl")}
    cfg = RobustnessConfig(n_starts=4, t_final=2.0, categories=("lag",), lag=(1.0,))
    res = robustness_benchmark(spong_plant, ctrls, cfg, seed=4)
    for name, ctrl in ctrls.items():
        ref = simulate_many(spong_plant, ctrl, res.starts, 2.0, record_every=1)
        ang = np.abs(np.pi - np.mod(np.pi - ref.x[:, :, :2], 2 * np.pi))
        with np.errstate(invalid="ignore"):
            within = np.all(np.nan_to_num(ang, nan=np.inf) < math.radians(30.0), axis=(1, 2))
        held = ~ref.diverged & within
        for cat in ("nominal", "lag"):
            m = (res.runs["controller"] == name) & (res.runs["category"] == cat)
            np.testing.assert_array_equal(res.runs["held"][m], held)
        assert res.scores()[name]["nominal"] == held.mean()
    assert res.scores()["lqr"]["nominal"] > res.scores()["ncpfl"]["nominal"]


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"velocity_noise": (0.1, -0.1)}, "velocity noise σ must be finite and >= 0"),
        ({"torque_noise": (-1.0,)}, "torque noise σ"),
        ({"lag": (0.0, 1.0)}, "torque response κ must be finite and > 0"),
        ({"delay": (-0.01,)}, "measurement delay"),
        ({"model_factors": (0.0,)}, "model scale factors"),
        ({"categories": ("model", "wind")}, "categories must be"),
        ({"n_starts": 0}, "n_starts"),
        ({"pulse_sigma": (0.05, 0.01)}, "pulse_sigma"),
    ],
)
def test_config_rejects_impossible_severities(changes, match):
    with pytest.raises(ValueError, match=match):
        RobustnessConfig(**changes)


def test_inertia_cases_skipped_for_point_masses(spong_plant):
    from acrobot.analysis.robustness import _cases

    cfg = RobustnessConfig(categories=("model",))
    paper = {c.case for c in _cases(cfg, AcrobotParams.paper(), cfg.dt)}
    spong = {c.case for c in _cases(cfg, spong_plant, cfg.dt)}
    assert "Ip" not in paper and "Ia" not in paper and {"Ip", "Ia"} <= spong


# ----------------------------------------------------------------------------- the CLI
def cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def _score_lines(out: str) -> list[str]:
    return [line for line in out.splitlines() if line.split(" ")[0] in CONTROLLER_NAMES]


#: The static controllers: the planning one (``mpc``, about 25 s of planning for one
#: ``--quick`` run) is benchmarked on its own in ``test_cli_runs_every_controller_by_default``.
_STATIC = [n for n in CONTROLLER_NAMES if n != "mpc"]


def test_cli_quick_is_reproducible(capsys, tmp_path):
    """``acrobot robustness --quick --seed 1`` twice: identical scores and per-severity
    tables; ``--seed 2``: different draws, so a different per-severity table."""
    runs = {}
    for tag, seed in (("a", "1"), ("b", "1"), ("c", "2")):
        code, out, err = cli(capsys, "robustness", "--quick", "--seed", seed, "--out",
                             str(tmp_path / tag), "--controllers", ",".join(_STATIC))  # fmt: skip
        assert code == 0, err
        runs[tag] = (_score_lines(out), (tmp_path / tag / "scores.csv").read_text(),
                     (tmp_path / tag / "levels.csv").read_text())  # fmt: skip
    assert len(runs["a"][0]) == len(_STATIC)
    assert runs["a"] == runs["b"]
    assert runs["a"][2] != runs["c"][2]
    header = runs["a"][1].splitlines()[0].split(",")
    assert header == ["controller", "nominal", *CATEGORIES, "mean"]
    for cat in CATEGORIES:
        assert (tmp_path / "a" / f"robustness_{cat}.png").stat().st_size > 0


def test_cli_runs_every_controller_by_default(capsys, tmp_path):
    """Without ``--controllers`` every registered controller is benchmarked, the planning
    ``mpc`` too (one quick run: its scores are in range)."""
    code, out, err = cli(capsys, "robustness", "--quick", "--n-starts", "2", "--categories",
                         "model", "--out", str(tmp_path))  # fmt: skip
    assert code == 0, err
    lines = _score_lines(out)
    assert [ln.split(" ")[0] for ln in lines] == list(CONTROLLER_NAMES)
    scores = (tmp_path / "scores.csv").read_text().splitlines()[1:]
    assert len(scores) == len(CONTROLLER_NAMES)
    assert all(0.0 <= float(v) <= 1.0 for row in scores for v in row.split(",")[1:])


@pytest.mark.parametrize(
    "args, match",
    [
        (["--velocity-noise", "0.1,-0.2"], "velocity noise σ"),
        (["--lag", "0"], "torque response κ"),
        (["--lag", "-1,1"], "torque response κ"),
        (["--delay-ms", "-5"], "measurement delay"),
        (["--torque-noise", "-1.1"], "torque noise σ"),
        (["--controllers", "lqr,pid"], "unknown controller"),
        (["--preset", "moon"], "invalid choice"),
        (["--categories", "model,wind"], "unknown category"),
        (["--seed", "-1"], "--seed"),
    ],
)
def test_cli_bad_input_one_line_exit_2(capsys, args, match):
    code, out, err = cli(capsys, "robustness", "--quick", *args)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and match in err, err
    assert "Traceback" not in err


def test_cli_unusable_out_dir_fails_before_the_work(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, out, err = cli(capsys, "robustness", "--quick", "--out", str(blocker / "sub"))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1


def test_script_bad_severity_no_traceback():
    """The installed console script: one stderr line, exit code 2, no traceback."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(sys.executable).with_name("acrobot")
    cmd = (
        [str(script)]
        if script.exists()
        else [sys.executable, "-c", "import sys; from acrobot.cli import main; sys.exit(main())"]
    )
    r = subprocess.run([*cmd, "robustness", "--quick", "--lag", "0.5,-2"], capture_output=True,
                       text=True, timeout=120)  # fmt: skip
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "κ" in r.stderr, r.stderr
