"""Basin maps, the resumable sweep store, Dask scale-out and ``acrobot basin``.

Grids are tiny (at most 8 x 8, runs of 3-20 s) so the whole file stays fast. The LQR grid
near upright is used where the flags must mean something: it holds converged, non-converged,
diverged and helicopter rows at once (checked below). Every comparison of two ways of running
a sweep is exact (``xarray.testing.assert_identical`` / ``np.array_equal``): each row is its
own deterministic computation, so where and how it ran must not change a single bit.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from acrobot import LQR, AcrobotParams, ComSip, ConvergenceCriterion, __version__
from acrobot.analysis.basin import (
    COMPONENT_UNITS,
    COMPONENTS,
    basin_dataset,
    basin_map,
    basin_sweep,
    run_basin,
)
from acrobot.analysis.sweep import (
    BOOKKEEPING,
    DONE,
    Output,
    Sweep,
    SweepInterrupted,
    chunk_bounds,
    run_sweep,
)
from acrobot.batch import simulate_many
from acrobot.cli import main
from acrobot.grids import torus

P = AcrobotParams.paper()
LQR_CTRL = LQR(P)
COMSIP = ComSip(P)
#: Near upright: a mix of converged, diverging and helicoptering LQR runs (two slices).
LQR_GRID = dict(
    thp_deg=(-1.0, 0.5, 4), tha_deg=(-2.0, 1.0, 4), rates=((0.0, 0.0), (0.05, -0.1)),
    t_final=4.0,
)  # fmt: skip
#: Whole circle (the points of torus(5), as the command line spells them), two velocity
#: slices, short runs: 5 x 5 x 2 = 50 rows.
SMALL = dict(
    thp_deg=(-180.0, 108.0, 5), tha_deg=(-90.0, 54.0, 5), rates=((0.0, 0.0), (1.0, -3.0)),
    t_final=3.0,
)  # fmt: skip

#: SMALL's second velocity slice (1, -3) rad/s as the command line gives it [deg/s].
VEL_DEG = f"{math.degrees(1.0)!r},{math.degrees(-3.0)!r}"

_SCRIPT = Path(sys.executable).with_name("acrobot")
CLI = (
    [str(_SCRIPT)]
    if _SCRIPT.exists()
    else [sys.executable, "-c", "import sys; from acrobot.cli import main; sys.exit(main())"]
)


def cli(capsys, *args: str) -> tuple[int, str, str]:
    """``acrobot <args>`` in-process: (exit code, stdout, stderr)."""
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def grid_x0s(thp_deg, tha_deg, velocities) -> np.ndarray:
    """Initial states in the basin's row order (velocity, θp, θa), built independently
    (axes ``(lo, hi, n)``, both ends included)."""
    thp = np.linspace(thp_deg[0], thp_deg[1], thp_deg[2])
    tha = np.linspace(tha_deg[0], tha_deg[1], tha_deg[2])
    rows = [
        [np.radians(a), np.radians(b), v[0], v[1]] for v in velocities for a in thp for b in tha
    ]
    return np.array(rows)


@pytest.fixture(scope="module")
def lqr_ref():
    return basin_map(P, LQR_CTRL, **LQR_GRID, chunk_rows=5)


@pytest.fixture(scope="module")
def small_ref():
    return basin_map(P, COMSIP, **SMALL, chunk_rows=7)


# ------------------------------------------------------------------------------ dataset
def test_dataset_shape_coords_and_attrs(lqr_ref):
    ds = lqr_ref
    assert dict(ds.sizes) == {"velocity": 2, "theta_p": 4, "theta_a": 4, "component": 4}
    np.testing.assert_array_equal(ds.theta_p, [-1.0, -0.5, 0.0, 0.5])  # [lo, hi]
    np.testing.assert_array_equal(ds.theta_a, [-2.0, -1.0, 0.0, 1.0])
    np.testing.assert_array_equal(ds.dthp, [0.0, 0.05])
    np.testing.assert_array_equal(ds.dtha, [0.0, -0.1])
    # x_final along its own dimension: names apart from the coordinates, units given
    assert list(ds.component.values) == list(COMPONENTS)
    assert list(ds.component_units.values) == list(COMPONENT_UNITS) == [
        "rad", "rad", "rad/s", "rad/s"]  # fmt: skip
    assert not set(COMPONENTS) & {"theta_p", "theta_a", "dthp", "dtha", "velocity"}
    assert ds.converged.dims == ("velocity", "theta_p", "theta_a")
    assert ds.x_final.dims == ("velocity", "theta_p", "theta_a", "component")
    # the velocity slices by value: the levels dthp, dtha of the velocity index [rad/s]
    assert list(ds.indexes["velocity"].names) == ["dthp", "dtha"]
    assert ds.dthp.attrs["units"] == ds.dtha.attrs["units"] == "rad/s"
    one = ds.sel(dthp=0.05, dtha=-0.1)
    assert one.converged.dims == ("theta_p", "theta_a")
    np.testing.assert_array_equal(one.converged, ds.converged.isel(velocity=1))
    np.testing.assert_array_equal(ds.sel(velocity=(0.0, 0.0)).converged,
                                  ds.converged.isel(velocity=0))  # fmt: skip
    for name in ("converged", "diverged", "helicopter"):
        assert ds[name].dtype == bool
    assert ds.settle_time.attrs["units"] == "s" and ds.max_abs_torque.attrs["units"] == "N m"

    a = ds.attrs
    json.dumps(a, allow_nan=False)  # every attribute is a plain JSON value
    assert a["params"] == P.to_dict()
    assert a["controller"]["name"] == "lqr"
    assert a["controller"]["kernel_spec"]["data"] == list(LQR_CTRL.kernel_spec().data)
    crit = ConvergenceCriterion()
    assert a["criterion"]["description"] == crit.describe()
    c = a["criterion"]
    assert (c["angle_tol_deg"], c["rate_tol"], c["hold"]) == (
        crit.angle_tol_deg, crit.rate_tol, crit.hold
    )  # fmt: skip
    assert (a["t_final"], a["dt"]) == (4.0, 1e-3)
    assert a["grid"]["theta_p_deg"]["n"] == 4 and a["grid"]["velocities"] == [[0, 0], [0.05, -0.1]]
    assert a["acrobot_version"] == __version__
    assert a["converged_fraction"] == float(ds.converged.mean())
    assert a["converged_fraction_by_velocity"] == [
        float(ds.converged.isel(velocity=k).mean()) for k in range(2)
    ]
    # the grid is a meaningful test case: every kind of outcome occurs
    assert ds.converged.any() and not ds.converged.all()
    assert ds.diverged.any() and ds.helicopter.any()
    assert np.isnan(ds.settle_time.values[~ds.converged.values]).all()


def test_rows_equal_simulate_many_on_the_same_states(lqr_ref):
    x0s = grid_x0s(LQR_GRID["thp_deg"], LQR_GRID["tha_deg"], LQR_GRID["rates"])
    res = simulate_many(P, LQR_CTRL, x0s, LQR_GRID["t_final"])
    shape = lqr_ref.converged.shape
    for name in ("converged", "diverged", "helicopter", "settle_time", "max_abs_torque",
                 "t_diverged", "theta_a_range"):  # fmt: skip
        np.testing.assert_array_equal(lqr_ref[name].values, getattr(res, name).reshape(shape))
    np.testing.assert_array_equal(lqr_ref.x_final.values, res.x_final.reshape(*shape, 4))


def test_result_does_not_depend_on_chunks_or_threads(lqr_ref):
    one = basin_map(P, LQR_CTRL, **LQR_GRID, chunk_rows=3, workers=1)
    xr.testing.assert_identical(one, lqr_ref)
    whole = basin_map(P, LQR_CTRL, **LQR_GRID, chunk_rows=1000)
    xr.testing.assert_identical(whole, lqr_ref)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"thp_deg": (0.0, 10.0, 0)}, "positive integer"),
        ({"tha_deg": (10.0, 0.0, 3)}, "lo must be below hi"),
        ({"thp_deg": (-3.14, 3.14)}, r"\(lo, hi, n\) \[deg\]"),
        ({"rates": ((1.0, 2.0, 3.0),)}, "pairs"),
        ({"t_final": -1.0}, "positive"),
        ({"chunk_rows": 0}, "chunk_rows"),
    ],
)
def test_bad_arguments_are_value_errors(kwargs, match):
    args = {**SMALL, **kwargs}
    with pytest.raises(ValueError, match=match):
        basin_map(P, COMSIP, **args)


def test_a_torus_axis_is_the_whole_turn_without_its_duplicate_end():
    """torus(5) holds the points of (-180, 108, 5), and its record says it is half-open."""
    a = basin_sweep(P, COMSIP, **{**SMALL, "thp_deg": torus(5)}).config["grid"]["theta_p_deg"]
    b = basin_sweep(P, COMSIP, **SMALL).config["grid"]["theta_p_deg"]
    assert a["values"] == b["values"] == [-180.0, -108.0, -36.0, 36.0, 108.0]
    assert (a["start"], a["stop"], a["n"]) == (-180.0, 180.0, 5) and "ends" not in a
    assert (b["lo"], b["hi"], b["ends"]) == (-180.0, 108.0, "included")
    # both ends of (lo, hi, n) are points: a full turn given so repeats the angle ±180°
    c = basin_sweep(P, COMSIP, **{**SMALL, "thp_deg": (-180.0, 180.0, 5)}).config
    assert c["grid"]["theta_p_deg"]["values"][::4] == [-180.0, 180.0]


def test_controller_without_kernel_is_refused():
    with pytest.raises(ValueError, match="compiles"):
        basin_map(P, lambda t, x: 0.0, **SMALL)


# ------------------------------------------------------------------------------ store
def test_store_round_trip_and_reopen_without_work(tmp_path, small_ref):
    store = tmp_path / "b.zarr"
    sweep = basin_sweep(P, COMSIP, **SMALL)
    first = run_basin(sweep, store=store, chunk_rows=7)
    assert first.report.chunks_computed == first.report.n_chunks == 8  # ceil(50 / 7)
    xr.testing.assert_identical(basin_dataset(sweep, first.data), small_ref)
    again = run_basin(sweep, store=store)  # chunk_rows taken from the store
    assert again.report.chunks_computed == 0 and again.report.chunks_skipped == 8
    xr.testing.assert_identical(basin_dataset(sweep, again.data), small_ref)
    import zarr

    meta = zarr.open_group(str(store), mode="r")[BOOKKEEPING].attrs["acrobot_sweep"]
    assert meta["config_sha256"] == sweep.config_hash and meta["config"] == sweep.config
    assert meta["grid_dims"] == ["velocity", "theta_p", "theta_a"]


def test_partly_written_chunks_are_recomputed(tmp_path, small_ref):
    """A run killed mid-write leaves data without its marker (and Zarr temp files)."""
    import zarr

    store = tmp_path / "b.zarr"
    sweep = basin_sweep(P, COMSIP, **SMALL)
    run_basin(sweep, store=store, chunk_rows=7)
    g = zarr.open_group(str(store), mode="r+")
    # chunk 2 (rows 14-20: slice 0, θp index 2, 3, 4): garbage in every output, marker
    # cleared (killed between data and marker)
    for name in ("converged", "helicopter", "diverged"):
        g[name][0, 3, :] = ~np.asarray(g[name][0, 3, :])
    g["settle_time"][0, 3, :] = -1.0
    g["x_final"][0, 3, :] = np.nan
    g[f"{BOOKKEEPING}/{DONE}"][2] = 0
    # chunk 5 (rows 35-41: slice 1, θp index 2, 3): a truncated data file and a leftover
    # temporary file, marker cleared
    chunk_file = store / "max_abs_torque" / "c" / "1" / "2" / "0"  # never all NaN: a file
    chunk_file.write_bytes(chunk_file.read_bytes()[:3])
    (store / "x_final" / "c" / "1" / "2" / "0.0.deadbeef.partial").write_bytes(b"\x00")
    g[f"{BOOKKEEPING}/{DONE}"][5] = 0
    resumed = run_basin(sweep, store=store)
    assert resumed.report.chunks_computed == 2 and resumed.report.chunks_skipped == 6
    xr.testing.assert_identical(basin_dataset(sweep, resumed.data), small_ref)
    assert not list(store.rglob("*.partial"))


def test_store_of_another_configuration_is_refused(tmp_path, capsys):
    store = tmp_path / "b.zarr"
    basin_map(P, COMSIP, **SMALL, store=store, chunk_rows=10)
    before = sorted(p.name for p in store.rglob("*"))
    with pytest.raises(ValueError, match=r"another configuration.*t_final: 3\.0 in the store, 4"):
        basin_map(P, COMSIP, **{**SMALL, "t_final": 4.0}, store=store)
    with pytest.raises(ValueError, match=r"gains: \[900.*in the store, \[800"):
        basin_map(P, ComSip(P, gains=(800, 900, 350, -900)), **SMALL, store=store)
    with pytest.raises(ValueError, match="chunks of 10 rows, not 7"):
        basin_map(P, COMSIP, **SMALL, store=store, chunk_rows=7)
    assert sorted(p.name for p in store.rglob("*")) == before  # nothing was touched
    # the CLI: one line, exit code 2, nothing on stdout
    code, out, err = cli(capsys, "basin", "--thp", "-180,108,5", "--tha", "-90,54,5",
                         "--velocity", "0,0", "--velocity", VEL_DEG, "--t-final", "4",
                         "--store", str(store))  # fmt: skip
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "t_final" in err


def test_a_directory_that_is_not_a_store_is_refused(tmp_path):
    other = tmp_path / "notes"
    other.mkdir()
    (other / "readme.txt").write_text("mine")
    with pytest.raises(ValueError, match="not a sweep store"):
        basin_map(P, COMSIP, **SMALL, store=other)
    assert (other / "readme.txt").read_text() == "mine"


# ----------------------------------------------------------------- generic sweep runner
def _toy_rows(config, start, stop, workers):
    """Row r -> (r * scale, r odd); raises KeyboardInterrupt at ``stop_at`` (if set)."""
    if config.get("stop_at") is not None and start >= config["stop_at"] and _TOY["armed"]:
        raise KeyboardInterrupt
    r = np.arange(start, stop)
    return {"value": r * config["scale"], "odd": r % 2 == 1}


_TOY = {"armed": False}
_TOY_OUT = (Output("value", "float64"), Output("odd", "bool"))


def test_interrupted_sweep_keeps_finished_chunks(tmp_path):
    sweep = Sweep({"scale": 0.5, "stop_at": 9}, 23, _TOY_OUT, _toy_rows, label="toy")
    store = tmp_path / "toy.zarr"
    _TOY["armed"] = True
    try:
        with pytest.raises(SweepInterrupted) as info:
            run_sweep(sweep, store=store, chunk_rows=3)
    finally:
        _TOY["armed"] = False
    assert info.value.report.chunks_done == 3  # chunks 0-2 (rows 0-8) were written
    assert isinstance(info.value, KeyboardInterrupt) and "resume" in str(info.value)
    resumed = run_sweep(sweep, store=store)
    assert resumed.report.chunks_skipped == 3 and resumed.report.chunks_computed == 5
    whole = run_sweep(sweep, chunk_rows=4)
    for name in ("value", "odd"):
        np.testing.assert_array_equal(resumed.data[name], whole.data[name])
    np.testing.assert_array_equal(whole.data["value"], np.arange(23) * 0.5)
    assert chunk_bounds(23, 3, 7) == (21, 23)  # the last chunk is short


def test_sweep_config_must_be_json():
    with pytest.raises(ValueError, match="JSON"):
        Sweep({"x": np.float32(1.0)}, 3, _TOY_OUT, _toy_rows)
    with pytest.raises(ValueError, match="JSON"):
        Sweep({"x": float("nan")}, 3, _TOY_OUT, _toy_rows)


# ------------------------------------------------------------------------------ Dask
def test_dask_cluster_gives_the_same_bits(tmp_path, small_ref):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        sweep = basin_sweep(P, COMSIP, **SMALL)
        res = run_basin(sweep, store=tmp_path / "d.zarr", chunk_rows=7,
                        scheduler=cluster.scheduler_address)  # fmt: skip
    assert res.report.scheduler == cluster.scheduler_address
    assert res.report.chunks_computed == 8
    xr.testing.assert_identical(basin_dataset(sweep, res.data), small_ref)


@pytest.mark.slow
def test_dask_worker_processes_give_the_same_bits(small_ref):
    """Two worker processes of two threads: tasks import acrobot there, share no memory."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=2, processes=True, dashboard_address=None
    ) as cluster:
        ds = basin_map(P, COMSIP, **SMALL, chunk_rows=3, scheduler=cluster.scheduler_address)
    xr.testing.assert_identical(ds, small_ref)


def test_unreachable_scheduler_fails_fast_with_one_line(capsys, monkeypatch):
    """It gives up after the connect timeout, before any work, with one line. What bounds
    the wait is the timeout the connection is attempted with (distributed's ``connect``
    gives up at it), recorded here in-process: not a clock, which a loaded machine
    stretches. The real command is then run as the program against a closed port: one line,
    no traceback, and it ends (a Client that failed to connect used to hang at exit; the
    subprocess timeout is that hang's guard, not a measurement)."""
    import distributed.comm

    from acrobot.analysis.sweep import CONNECT_TIMEOUT

    timeouts = []

    async def refused(address, timeout=None, **kwargs):
        timeouts.append(timeout)
        raise OSError(f"connection to {address} refused")

    monkeypatch.setattr(distributed.comm, "connect", refused)
    args = ["basin", "--thp", "0,10,2", "--tha", "0,10,2", "--t-final", "3"]
    assert main([*args, "--scheduler", "tcp://127.0.0.1:9"]) == 2
    out, err = capsys.readouterr()
    assert timeouts == [CONNECT_TIMEOUT] and out == ""
    assert err.count("\n") == 1 and f"within {CONNECT_TIMEOUT:g} s" in err, err
    monkeypatch.undo()

    r = subprocess.run([*CLI, *args, "--scheduler", "tcp://127.0.0.1:9"], capture_output=True,
                       text=True, timeout=120)  # fmt: skip
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot connect to the Dask scheduler" in lines[0], r.stderr
    assert f"within {CONNECT_TIMEOUT:g} s" in lines[0]


# ------------------------------------------------------------------------------ CLI
def _done_count(store: Path) -> int:
    d = store / BOOKKEEPING / DONE / "c"
    return len([f for f in os.listdir(d) if not f.endswith(".partial")]) if d.is_dir() else 0


def test_cli_killed_then_rerun_equals_an_uninterrupted_run(tmp_path):
    """SIGKILL part way (after >= 2 chunks), rerun the same command, compare with a clean run."""
    grid = dict(thp_deg=(-180.0, 135.0, 8), tha_deg=(-180.0, 135.0, 8), t_final=20.0)
    store = tmp_path / "killed.zarr"
    # one grid convention: the command line's LO,HI,N is the library's (lo, hi, n)
    cmd = [*CLI, "basin", "--thp", "-180,135,8", "--tha", "-180,135,8", "--t-final", "20",
           "--chunk-rows", "1", "--workers", "1", "--store", str(store)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60.0
    while _done_count(store) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    sweep = basin_sweep(P, COMSIP, **grid)
    import zarr

    done = np.asarray(zarr.open_group(str(store), mode="r")[f"{BOOKKEEPING}/{DONE}"][:])
    # 64 chunks of one 20 s run (~10-30 ms each): the kill lands long before the end
    assert 2 <= done.sum() < 64

    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"{int(done.sum())} found done in {store}" in r.stdout
    assert r.stderr == ""  # no progress bar without a terminal
    resumed = run_basin(sweep, store=store)
    assert resumed.report.chunks_computed == 0
    clean = basin_map(P, COMSIP, **grid, store=tmp_path / "clean.zarr", chunk_rows=5)
    xr.testing.assert_identical(basin_dataset(sweep, resumed.data), clean)


def test_cli_summary_and_plot(tmp_path, capsys, small_ref):
    png = tmp_path / "basin.png"
    # SMALL's grid as the command line spells it (rates in deg/s)
    code, out, err = cli(capsys, "basin", "--thp", "-180,108,5", "--tha", "-90,54,5",
                         "--velocities", "0:0," + VEL_DEG.replace(",", ":"), "--t-final", "3",
                         "--chunk-rows", "7",
                         "--plot", str(png))  # fmt: skip
    assert code == 0 and err == ""
    conv = small_ref.converged.values
    assert f"converged:   {100 * conv.mean():.1f}% ({conv.sum()} of 50)" in out
    for k, (dthp, dtha) in enumerate(SMALL["rates"]):
        frac = 100 * conv[k].mean()
        d = f"({math.degrees(dthp):g}, {math.degrees(dtha):g}) °/s"
        assert f"(θ̇p, θ̇a) = {d}: {frac:.1f}% ({conv[k].sum()} of 25)" in out
    heli = small_ref.helicopter.values
    assert f"helicopter:  {100 * heli.mean():.1f}% ({heli.sum()} of 50)" in out
    assert f"diverged:    {int(small_ref.diverged.sum())}" in out
    assert "steps/s" in out and "wall time:" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "args, match",
    [
        (["--thp", "0,10,0"], "N must be a positive integer"),
        (["--tha", "10,0,3"], "LO must not exceed HI"),
        (["--thp", "0,10,2.5"], "integer"),
        (["--controller", "pid"], "invalid choice"),
        (["--controller", "lqr", "--gains", "1,2,3,4"], "lqr has no parameter"),
        (["--velocities", "1:2,3"], "DTHP:DTHA"),
        (["--store", "/nonexistent-dir/b.zarr"], "no directory"),
        (["--store", os.devnull], "not a directory"),
        (["--workers", "64"], "workers must be between"),
        (["--scheduler", "nonsense://x"], "unknown scheme"),
    ],
)
def test_cli_bad_input_is_one_line_and_exit_2(capsys, args, match):
    code, out, err = cli(capsys, "basin", "--thp", "0,10,2", "--tha", "0,10,2",
                         "--t-final", "3", *args)  # fmt: skip
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and match in err, err


def test_cli_unwritable_store(tmp_path, capsys):
    if os.geteuid() == 0:
        pytest.skip("root may write anywhere")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        code, out, err = cli(capsys, "basin", "--thp", "0,10,2", "--tha", "0,10,2",
                             "--t-final", "3", "--store", str(ro / "b.zarr"))  # fmt: skip
    finally:
        ro.chmod(0o700)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "permission" in err


# ------------------------------------------------------------------------------ plot
def test_plot_basin_panels_title_and_variables(lqr_ref):
    from acrobot.viz.basin import plot_basin

    fig = plot_basin(lqr_ref)
    maps = [a for a in fig.axes if a.get_xlabel() == "initial θp [deg]"]
    assert len(maps) == 2  # one per velocity slice (plus the colour bar)
    assert ConvergenceCriterion().describe() in " ".join(fig.get_suptitle().split())  # wrapped
    for k, a in enumerate(maps):
        frac = 100 * float(lqr_ref.converged.isel(velocity=k).mean())
        assert f"converged {frac:.1f}%" in a.get_title()
    # helicopter marks only on cells that did not diverge (viz.basin.draw_outcomes), beside
    # the legend's proxy mark (this map is not dense: marks, not an outline)
    v0 = lqr_ref.isel(velocity=0)
    n_heli = int((v0.helicopter & ~v0.diverged).sum())
    marks = [ln for ln in maps[0].lines if ln.get_marker() == "x" and ln.get_linestyle() == "None"]
    drawn = sum(len(ln.get_xdata()) for ln in marks if len(ln.get_xdata()) == n_heli)
    assert n_heli > 0 and drawn == n_heli

    from acrobot.viz import new_figure

    own = new_figure()
    axes = own.subplots(1, 2)
    assert plot_basin(lqr_ref, ax=axes, variable="max_abs_torque") is own
    with pytest.raises(ValueError, match="one Axes per velocity slice"):
        plot_basin(lqr_ref, ax=axes[0])
    with pytest.raises(ValueError, match="no variable"):
        plot_basin(lqr_ref, variable="nope")
