"""``precision="fast"`` of the perturbed-loop and metrics kernels (``batch/simd/perturbed.py``)
against their exact kernels, and the analyses that use them (robustness, compare, basin)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobot.analysis.basin import basin_map, basin_sweep, engine_digest
from acrobot.analysis.compare import compare_controllers
from acrobot.analysis.robustness import RobustnessConfig, robustness_benchmark
from acrobot.batch.metrics import run_metrics
from acrobot.batch.perturbed import run_perturbed
from acrobot.controllers import LQR, ComSip, ComSipThenLQR, Saturated
from acrobot.kernels import controller_spec
from acrobot.params import AcrobotParams

P = AcrobotParams.preset("paper")
N = 1000  # 1 s at dt = 1e-3
DT = 1e-3
ROWS = 24
_RNG = np.random.default_rng(7)
X0 = np.column_stack([_RNG.uniform(-0.02, 0.02, (ROWS, 2)), _RNG.uniform(-0.05, 0.05, (ROWS, 2))])
BOX = {"runaway": 1e5, "ang_tol": math.radians(1.0), "rate_tol": 0.05}

PERTURBATIONS = {
    "none": {},
    "delay": {"delays": np.arange(ROWS) % 9},  # several delays in one block
    "lag": {"lags": np.linspace(0.2, 1.8, ROWS)},
    "velocity_noise": {"vnoise": _RNG.normal(0, 0.2, (ROWS, N + 1, 2)), "v_idx": np.arange(ROWS)},
    "torque_noise": {"tnoise": _RNG.normal(0, 1.0, (ROWS, N + 1)), "t_idx": np.arange(ROWS)},
    "pulses": {
        "pulses": np.array(
            [
                [
                    [0.3, 0.02, 15.0, 0.0],
                    [0.5, 0.03, -15.0, 1.0],
                    [0.7, 0.02, 10.0, 2.0],
                    [0.8, 0.02, -10.0, 3.0],
                ]
            ]
        ),
        "q_idx": np.zeros(ROWS, dtype=np.int64),
    },  # fmt: skip
    "mismatch": {"p_idx": np.arange(ROWS) % 2},
}


def _plants(kw):
    if "p_idx" in kw:
        return np.stack([P.plant_array(), P.replace(ma=1.1 * P.ma, damping_p=0.5).plant_array()])
    return P.plant_array()[None]


@pytest.mark.parametrize("what", list(PERTURBATIONS))
@pytest.mark.parametrize(
    "ctrl",
    [ComSip(P), LQR(P), Saturated(ComSipThenLQR(ComSip(P), LQR(P)), 60.0)],
    ids=["comsip", "lqr", "comsip_then_lqr"],
)
def test_fast_perturbed_equals_exact_to_rounding(ctrl, what):
    """Every perturbation, three kinds: the same outcomes, states and sums to rounding on the
    regular rows (the paper plant's LQR loses some under the harder perturbations: a
    runaway's course is chaotic, so those rows are only required to run away in both)."""
    kw = PERTURBATIONS[what]
    specs = [controller_spec(ctrl)]
    exact = run_perturbed(_plants(kw), specs, X0, N, DT, **BOX, **kw)
    fast = run_perturbed(_plants(kw), specs, X0, N, DT, **BOX, **kw, precision="fast")
    assert np.mean((fast["k_fail"] < 0) == (exact["k_fail"] < 0)) >= 0.9
    up = (exact["k_fail"] < 0) & np.all(np.abs(exact["x_final"][:, 2:]) < 50.0, axis=1)
    assert up.mean() >= 0.2
    np.testing.assert_array_equal(fast["last_out"][up], exact["last_out"][up])
    xe, xf = exact["x_final"][up], fast["x_final"][up]
    assert np.max(np.abs(xf - xe) / (1.0 + np.abs(xe))) < 1e-9
    for key in ("max_abs_torque", "max_dev", "effort"):
        np.testing.assert_allclose(fast[key][up], exact[key][up], rtol=1e-8, atol=1e-12,
                                   err_msg=key)  # fmt: skip
    assert not np.array_equal(xf, xe)  # really the other kernel


def test_fast_metrics_equal_exact_to_rounding():
    """The comparison's sums (effort, energy, std(Δτ)) on the SIMD kernel."""
    specs = [controller_spec(ComSip(P)), controller_spec(LQR(P))]
    c_idx = np.arange(ROWS) % 2
    z = np.zeros(ROWS, dtype=np.int64)
    args = (P.plant_array()[None], z, specs, c_idx, X0, N, DT, 1e5, BOX["ang_tol"], 0.05)
    exact = run_metrics(*args)
    fast = run_metrics(*args, precision="fast")
    up = (exact["k_fail"] < 0) & np.all(np.abs(exact["x_final"][:, 2:]) < 50.0, axis=1)
    assert up.mean() >= 0.5  # the regular rows (the others: a runaway's course is chaotic)
    for key in exact:
        if key in ("k_fail", "last_out"):
            np.testing.assert_array_equal(fast[key][up], exact[key][up])
        else:
            np.testing.assert_allclose(fast[key][up], exact[key][up], rtol=1e-9, atol=1e-12,
                                       err_msg=key)  # fmt: skip


def test_fast_rejects_recording_and_unknown_precision():
    specs = [controller_spec(LQR(P))]
    with pytest.raises(ValueError, match="records nothing"):
        run_perturbed(P.plant_array()[None], specs, X0, 10, DT, record_every=1, precision="fast")
    with pytest.raises(ValueError, match="precision"):
        run_perturbed(P.plant_array()[None], specs, X0, 10, DT, precision="fastest")
    with pytest.raises(ValueError, match="precision"):
        robustness_benchmark(P, {"lqr": LQR(P)}, RobustnessConfig.quick(), precision="simd")


CONFIG = RobustnessConfig.quick(n_starts=6, t_final=2.0, pulse=(0.2, 0.4), start_deg=5.0)
CTRLS = {"lqr": LQR(P), "comsip": ComSip(P), "comsip_then_lqr": ComSipThenLQR(ComSip(P), LQR(P))}


def test_robustness_fast_agrees_with_exact_and_the_default_stays_exact():
    """The outcome (held) agrees on >= 99 % of the runs (those that differ are named: chaotic
    edges); the default is the exact kernel, bit for bit. (Whether a run that was not held
    also ran away past the rate bound within the run is chaotic and not compared.)"""
    default = robustness_benchmark(P, CTRLS, CONFIG, seed=3)
    exact = robustness_benchmark(P, CTRLS, CONFIG, seed=3, precision="exact")
    fast = robustness_benchmark(P, CTRLS, CONFIG, seed=3, precision="fast")
    assert default.info["precision"] == "exact" and fast.info["precision"] == "fast"
    for key in ("held", "diverged", "converged", "max_dev_deg", "max_abs_torque", "effort"):
        np.testing.assert_array_equal(default.runs[key], exact.runs[key])  # bit for bit
    assert not np.array_equal(fast.runs["effort"], exact.runs["effort"])
    same = fast.runs["held"] == exact.runs["held"]
    differ = [tuple(exact.runs[k][i] for k in ("controller", "case", "index", "start"))
              for i in np.flatnonzero(~same)]  # fmt: skip
    assert same.mean() >= 0.99, differ
    assert "fast SIMD kernel" in fast.describe() and "fast" not in exact.describe()
    assert "fast SIMD kernel" in fast.to_markdown()


def test_compare_fast_agrees_and_says_so():
    x0s = np.column_stack([np.radians(np.linspace(-20, 20, 12)),
                           np.radians(np.linspace(15, -15, 12)), np.zeros((12, 2))])  # fmt: skip
    ctrls = {"comsip": ComSip(P), "comsip_then_lqr": ComSipThenLQR(ComSip(P), LQR(P))}
    exact = compare_controllers(P, ctrls, x0s, 5.0)
    fast = compare_controllers(P, ctrls, x0s, 5.0, precision="fast")
    for name in ctrls:
        e, f = exact.rows[name], fast.rows[name]
        np.testing.assert_array_equal(f["converged"], e["converged"])
        np.testing.assert_allclose(f["effort"], e["effort"], rtol=1e-8)
    assert "fast SIMD kernel" in fast.describe() and "fast SIMD" in fast.to_markdown()
    assert fast.info["precision"] == "fast" and exact.info["precision"] == "exact"


def test_basin_fast_has_its_own_configuration_and_store(tmp_path):
    """A fast sweep's configuration (and so its store) differs from an exact one's: neither
    is resumed as the other; the exact configuration is unchanged by the option."""
    grid = {"thp_deg": (-40.0, 20.0, 4), "tha_deg": (-40.0, 20.0, 4)}
    ex = basin_sweep(P, ComSip(P), **grid, t_final=4.0)
    fa = basin_sweep(P, ComSip(P), **grid, t_final=4.0, precision="fast")
    assert "precision" not in ex.config and fa.config["precision"] == "fast"
    assert ex.config_hash != fa.config_hash
    assert fa.config["engine_sha256"] == engine_digest("fast") != engine_digest()
    store = tmp_path / "b.zarr"
    exact = basin_map(P, ComSip(P), **grid, t_final=4.0, store=store)
    with pytest.raises(ValueError, match="precision"):
        basin_map(P, ComSip(P), **grid, t_final=4.0, store=store, precision="fast")
    fast = basin_map(P, ComSip(P), **grid, t_final=4.0, precision="fast")
    assert fast.attrs["precision"] == "fast" and "precision" not in exact.attrs
    np.testing.assert_array_equal(fast.converged.values, exact.converged.values)
    assert not np.array_equal(fast.x_final.values, exact.x_final.values)
