"""``--fast`` (one option of :mod:`acrobot.cli.options`) on ``basin``, ``compare``,
``robustness`` and ``tune``: accepted, said in the output, its errors one line, exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from acrobot.cli import main


def cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


SMALL = {
    "basin": ["--thp", "-20,20,3", "--tha", "-20,20,3", "--t-final", "3"],
    "compare": [
        "--controllers",
        "comsip,lqr",
        "--thp",
        "-3,3,2",
        "--tha",
        "0,0,1",
        "--t-final",
        "2.5",
    ],  # fmt: skip
    "robustness": [
        "--quick",
        "--n-starts",
        "2",
        "--categories",
        "lag,pulses",
        "--controllers",
        "lqr",
    ],  # fmt: skip
}


@pytest.mark.parametrize("command", list(SMALL))
def test_fast_is_accepted_and_said(capsys, command):
    code, out, err = cli(capsys, command, *SMALL[command], "--fast")
    assert code == 0, err
    assert "fast SIMD kernel" in out
    code, out, err = cli(capsys, command, *SMALL[command])
    assert code == 0, err
    assert "fast SIMD" not in out


def test_tune_fast_says_the_kernel(capsys, tmp_path):
    code, out, err = cli(capsys, "tune", "--budget", "2", "--n", "2", "--t-final", "2.5",
                         "--fast")  # fmt: skip
    assert code == 0, err
    assert "fast SIMD kernel" in out


def test_help_of_every_command_offers_the_one_fast_option(capsys):
    for command in (*SMALL, "tune"):
        code, out, err = cli(capsys, command, "--help")
        assert code == 0, err
        assert "--fast" in out and "precision='fast'" in out


@pytest.mark.parametrize(
    "args, match",
    [
        (["basin", "--fast=yes"], "ignored explicit argument"),
        (["robustness", "--quick", "--fast", "--delay-ms", "-1"], "delay"),
        (["compare", "--fast", "--t-final", "2.5", "--thp", "3,-3,2"], "LO must not exceed HI"),
    ],
)
def test_fast_errors_are_one_line_exit_2(capsys, args, match):
    code, out, err = cli(capsys, *args)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and match in err, err
    assert "Traceback" not in err


def test_basin_store_of_the_other_kernel_is_refused(capsys, tmp_path):
    """An exact store is not resumed by a --fast run (nor the other way): one line, exit 2."""
    store = str(tmp_path / "b.zarr")
    code, out, err = cli(capsys, "basin", *SMALL["basin"], "--store", store)
    assert code == 0, err
    code, out, err = cli(capsys, "basin", *SMALL["basin"], "--store", store, "--fast")
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "precision" in err, err


def test_robustness_fast_counts_a_delay_buffer_per_lane(capsys):
    """The ring buffers of a delay are per lane with --fast (LANES per thread): a request the
    exact kernel's buffers fit is refused before any work when the fast ones do not."""
    args = ["robustness", "--quick", "--controllers", "lqr", "--n-starts", "2", "--categories",
            "delay", "--delay-ms", "2000", "--workers", "1", "--max-memory", "300K"]  # fmt: skip
    code, out, err = cli(capsys, *args)
    assert code == 0, err
    code, out, err = cli(capsys, *args, "--fast")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "--delay-ms" in err and "buffers" in err, err


def test_basin_stop_keeps_the_outcomes_and_saves_steps(tmp_path, capsys):
    """``basin --fast --stop``: the same converged map and settle times as ``--fast`` alone,
    a ``t_stopped`` variable, the steps saved in the summary; refused without ``--fast`` or
    for a controller with no LQR catch (one line, exit 2)."""
    import numpy as np
    import xarray as xr

    from acrobot.cli import main

    design = str(Path(__file__).resolve().parents[1] / "designs/paper/comsip_then_lqr_500.json")
    base = ["basin", "--design", design, "--thp", "-30,30,4", "--tha", "-30,30,4", "--t-final",
            "15", "--fast"]  # fmt: skip
    a, b = tmp_path / "a.zarr", tmp_path / "b.zarr"
    assert main([*base, "--store", str(a)]) == 0
    capsys.readouterr()
    assert main([*base, "--stop", "--store", str(b)]) == 0
    assert "trajectory-steps saved" in capsys.readouterr().out
    full, cut = xr.open_zarr(a), xr.open_zarr(b)
    assert "t_stopped" in cut and "t_stopped" not in full
    np.testing.assert_array_equal(full.converged.values, cut.converged.values)
    np.testing.assert_array_equal(full.settle_time.values, cut.settle_time.values)
    assert full.converged.values.sum() >= 12 and np.isfinite(cut.t_stopped.values).any()
    assert main(["basin", "--thp", "-10,10,2", "--tha", "-10,10,2", "--stop"]) == 2
    assert "needs --fast" in capsys.readouterr().err
    assert main(["basin", "--thp", "-10,10,2", "--tha", "-10,10,2", "--stop", "--fast"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "LQR catch" in err[0]
