"""Sweep stores: readable by xarray alone, one writer at a time (issue 13, defects 11, 12).

- ``xr.open_zarr(path)`` on a fresh basin store: no warning, the Dataset of ``basin_map``
  (named coordinates θp, θa in degrees, the velocity slices with their rates, units in the
  attributes; ``x_final`` along its own ``component`` dimension), the bookkeeping out of
  sight in the ``_sweep`` group; with the ``velocity`` index set again from its rates
  (``open_basin``, or ``set_index`` without the package) it is that Dataset exactly, and a
  slice is selected by its rates. A store of the layout before (a ``state`` dimension, an
  integer ``velocity``) reads the same through ``open_basin``.
- A second writer of a store is refused with one line naming the holder, or waits
  (``--wait``) and then finds the work done: the total work is done once. A lock left by a
  SIGKILLed writer is stale and taken over.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from acrobot import AcrobotParams, ComSip
from acrobot.analysis.basin import (
    COMPONENT_UNITS,
    COMPONENTS,
    basin_map,
    basin_rows,
    basin_sweep,
    open_basin,
    run_basin,
)
from acrobot.analysis.sweep import (
    ATTRS_KEY,
    BOOKKEEPING,
    DONE,
    StoreLock,
    StoreLocked,
    SweepInterrupted,
    run_sweep,
)
from acrobot.grids import torus

P = AcrobotParams.paper()
COMSIP = ComSip(P)
SMALL = dict(
    thp_deg=torus(5), tha_deg=(-90.0, 45.0, 4), rates=((0.0, 0.0), (1.0, -3.0)),
    t_final=3.0,
)  # fmt: skip

_SCRIPT = Path(sys.executable).with_name("acrobot")
CLI = (
    [str(_SCRIPT)]
    if _SCRIPT.exists()
    else [sys.executable, "-c", "import sys; from acrobot.cli import main; sys.exit(main())"]
)
#: A long basin run, one grid point a chunk, one thread: 100 chunks of a 20 s run.
# the library's [-180, 180) in 10 points, as the command line spells it (LO,HI,N ends included)
LONG = ["basin", "--thp", "-180,144,10", "--tha", "-180,144,10", "--t-final", "20",
        "--chunk-rows", "1", "--workers", "1"]  # fmt: skip
LONG_GRID = dict(thp_deg=(-180.0, 144.0, 10), tha_deg=(-180.0, 144.0, 10), t_final=20.0)  # LONG


@pytest.fixture(scope="module")
def small_ref():
    return basin_map(P, COMSIP, **SMALL)


@pytest.fixture(scope="module")
def long_ref():
    """The long grid in one run, in memory, other chunks: what every store must hold."""
    return basin_map(P, COMSIP, **LONG_GRID, chunk_rows=50)


def _lock_file(store: Path) -> Path:
    return store.parent / f".{store.name}.lock"


def _done(store: Path) -> int:
    d = store / BOOKKEEPING / DONE / "c"
    return len([f for f in os.listdir(d) if not f.endswith(".partial")]) if d.is_dir() else 0


def _wait_for(cond, timeout: float = 90.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.01)


# ------------------------------------------------------------------ stores for everyone
def test_fresh_store_opens_with_plain_xarray_as_the_basin_dataset(tmp_path, small_ref):
    store = tmp_path / "b.zarr"
    basin_map(P, COMSIP, **SMALL, store=store, chunk_rows=7)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning at all, consolidated metadata included
        ds = xr.open_zarr(store)
        loaded = ds.load()
    assert dict(ds.sizes) == {"velocity": 2, "theta_p": 5, "theta_a": 4, "component": 4}
    assert ds.converged.dims == ("velocity", "theta_p", "theta_a")
    assert ds.x_final.dims == ("velocity", "theta_p", "theta_a", "component")
    # the final state's components: named apart from the coordinates, with their units
    assert list(ds.component.values) == list(COMPONENTS)
    assert list(ds.component_units.values) == list(COMPONENT_UNITS)
    assert not set(COMPONENTS) & set(ds.coords) - {"component"}
    # named coordinates: the angles in degrees, the rates of each velocity slice in rad/s
    np.testing.assert_array_equal(ds.theta_p, [-180.0, -108.0, -36.0, 36.0, 108.0])
    np.testing.assert_array_equal(ds.theta_a, [-90.0, -45.0, 0.0, 45.0])
    assert ds.theta_p.attrs["units"] == ds.theta_a.attrs["units"] == "deg"
    np.testing.assert_array_equal(ds.dthp, [0.0, 1.0])
    np.testing.assert_array_equal(ds.dtha, [0.0, -3.0])
    assert ds.dthp.attrs["units"] == "rad/s" and "dthp" in ds.coords
    assert ds.settle_time.attrs["units"] == "s" and ds.max_abs_torque.attrs["units"] == "N m"
    # the bookkeeping stays out of the data
    assert not {DONE, BOOKKEEPING, ATTRS_KEY} & (set(ds.variables) | set(ds.attrs))
    # values (and attributes) equal basin_map's Dataset, the index of the rates set again
    # (Zarr keeps coordinates, not indexes)
    assert "velocity" not in ds.coords
    xr.testing.assert_identical(loaded.set_index(velocity=["dthp", "dtha"]), small_ref)
    xr.testing.assert_identical(open_basin(store).load(), small_ref)
    assert small_ref.converged.any() or small_ref.helicopter.any()
    # selection by coordinate value, as a user without the package would do it: the slice
    # by its rates [rad/s], the cell by its angles [deg]
    point = ds.set_index(velocity=["dthp", "dtha"]).sel(dthp=1.0, dtha=-3.0, theta_p=36.0,
                                                        theta_a=-45.0)  # fmt: skip
    assert bool(point.converged) == bool(small_ref.converged.values[1, 3, 1])
    x = small_ref.x_final.sel(dthp=1.0, dtha=-3.0, theta_p=36.0, theta_a=-45.0)
    np.testing.assert_array_equal(x.sel(component="rate_a"), small_ref.x_final.values[1, 3, 1, 3])


def test_a_store_of_the_layout_before_reads_in_today_s(tmp_path, small_ref):
    """A store written before ``x_final`` had its ``component`` dimension (the same
    configuration hash: it resumes) holds ``state`` labelled like the coordinates and an
    integer ``velocity``; ``open_basin`` reads it as today's Dataset."""
    store = tmp_path / "b.zarr"
    basin_map(P, COMSIP, **SMALL, store=store)
    old = xr.open_zarr(store).load()
    old = old.rename_dims(component="state").drop_vars(["component", "component_units"])
    labels = np.array(["theta_p", "theta_a", "dtheta_p", "dtheta_a"], dtype=object)
    old = old.assign_coords(state=("state", labels), velocity=("velocity", [0, 1]))
    old["x_final"].attrs = {"units": "rad, rad/s", "long_name": "state at t_final"}
    before = tmp_path / "before.zarr"
    with warnings.catch_warnings():  # zarr's note that consolidated metadata is not in v3
        warnings.simplefilter("ignore")
        old.to_zarr(before, zarr_format=3, consolidated=True)
    xr.testing.assert_identical(open_basin(before).load(), small_ref)


def test_docs_example_reads_a_store_without_the_package(tmp_path):
    """The three lines of the site's usage page (docs/usage.md, formerly the README's), in a
    fresh interpreter that never imports acrobot."""
    store = tmp_path / "run.zarr"
    basin_map(P, COMSIP, **SMALL, store=store)
    readme = (Path(__file__).parents[1] / "docs" / "usage.md").read_text(encoding="utf-8")
    start = readme.index("<!-- store-example -->")
    block = readme[start:].split("```python\n", 1)[1].split("```", 1)[0]
    assert len(block.strip().splitlines()) == 3 and "acrobot" not in block
    code = block + "\nimport sys\nassert not any(m.startswith('acrobot') for m in sys.modules)\n"
    r = subprocess.run([sys.executable, "-W", "error", "-c", code], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() and r.stderr == ""


def _stop_at_chunk_3(config, start, stop, workers):
    if start >= 21:
        raise KeyboardInterrupt
    return basin_rows(config, start, stop, workers)


def test_an_interrupted_store_reads_as_fill_values_then_resumes(tmp_path, small_ref):
    """Rows not computed yet read as NaN / False (a run under way, or interrupted)."""
    sweep = basin_sweep(P, COMSIP, **SMALL)
    store = tmp_path / "b.zarr"
    with pytest.raises(SweepInterrupted):
        run_basin(dataclasses.replace(sweep, compute=_stop_at_chunk_3), store=store, chunk_rows=7)
    part = xr.open_zarr(store).load()
    flat = {k: part[k].values.reshape(40, -1) for k in ("converged", "settle_time", "x_final")}
    ref = {k: small_ref[k].values.reshape(40, -1) for k in flat}
    for k in flat:
        np.testing.assert_array_equal(flat[k][:21], ref[k][:21])
    assert not flat["converged"][21:].any() and np.isnan(flat["x_final"][21:]).all()
    assert "converged_fraction" not in part.attrs  # summaries once finished only
    assert not _lock_file(store).exists()
    assert run_basin(sweep, store=store).report.chunks_computed == 3
    xr.testing.assert_identical(open_basin(store).load(), small_ref)


def test_close_awaits_zarrs_work_under_way_before_it_releases_the_lock(tmp_path):
    """Ctrl-C ends the main thread's wait for a Zarr 3 write, not the write: that goes on as
    a task on Zarr's event loop (its I/O thread). :meth:`SweepStore.close` awaits every such
    task and only then releases the lock (else a second writer could start beside it, and at
    exit asyncio reports the task destroyed pending after the command's last line). The
    task left by an interrupted wait is made here directly: one still under way when
    ``close`` is called, which records whether the lock was still held when it ended."""
    import asyncio

    from acrobot.analysis.sweep import SweepStore
    from acrobot.analysis.sweep.store import settle_zarr

    store = tmp_path / "b.zarr"
    st = SweepStore.open(store, basin_sweep(P, COMSIP, **SMALL), 8)
    assert st.lock is not None and st.lock.held
    loop = sys.modules["zarr.core.sync"].loop[0]  # started by the store's first write
    seen = []
    gate = asyncio.Event()

    async def write_under_way():
        await gate.wait()
        seen.append(_lock_file(store).exists())

    asyncio.run_coroutine_threadsafe(write_under_way(), loop)  # no one waits for it
    loop.call_soon_threadsafe(loop.call_later, 0.05, gate.set)  # it ends only later
    st.close()
    assert seen == [True]  # it ended while the lock was held ...
    assert not _lock_file(store).exists()  # ... which close released after it
    assert settle_zarr() is True  # nothing left under way


def test_a_store_of_the_old_flat_layout_is_refused(tmp_path):
    import zarr

    store = tmp_path / "old.zarr"
    zarr.open_group(str(store), mode="w").attrs[ATTRS_KEY] = {"format": 1, "config_sha256": "x"}
    with pytest.raises(ValueError, match="layout format 1, this version reads 2: delete it"):
        basin_map(P, COMSIP, **SMALL, store=store)


# --------------------------------------------------------------------- one writer
#: A process holding a store's lock until it reads a line on stdin (or the pipe closes).
_HOLDER = textwrap.dedent("""
    import sys
    from acrobot.analysis.sweep import StoreLock
    lock = StoreLock(sys.argv[1])
    lock.acquire(0)
    print("locked", flush=True)
    sys.stdin.readline()
    lock.release()
    print("released", flush=True)
""")


def _holder(store: Path) -> subprocess.Popen:
    """Start :data:`_HOLDER` on ``store``; returns once it holds the lock."""
    proc = subprocess.Popen([sys.executable, "-c", _HOLDER, str(store)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)  # fmt: skip
    assert proc.stdout.readline().strip() == "locked"
    return proc


def test_second_writer_is_refused_naming_the_holder_then_takes_over_a_stale_lock(tmp_path):
    store = tmp_path / "b.zarr"
    sweep = basin_sweep(P, COMSIP, **SMALL)
    holder = _holder(store)
    try:
        with pytest.raises(StoreLocked) as info:
            run_sweep(sweep, store=store)
        msg = str(info.value)
        assert f"pid {holder.pid} on " in msg and "being written by" in msg
        assert "\n" not in msg and info.value.holder["pid"] == holder.pid
        t0 = time.monotonic()
        with pytest.raises(StoreLocked, match=r"after waiting 0\.3 s"):
            run_sweep(sweep, store=store, lock_timeout=0.3)
        assert time.monotonic() - t0 >= 0.3
        assert not store.exists()  # nothing was written by the refused runs
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
        holder.stdin.close()
        holder.stdout.close()
    assert _lock_file(store).exists()  # left behind by the killed holder: stale
    res = run_sweep(sweep, store=store)
    assert res.report.lock_taken_over["pid"] == holder.pid
    assert res.report.chunks_computed == res.report.n_chunks
    assert not _lock_file(store).exists()  # released and removed


def test_a_waiting_writer_gets_the_lock_when_the_holder_releases_it(tmp_path):
    """The holder releases only once the waiter has found the lock held (its ``on_wait``):
    the waiter must have waited, whatever the machine's load, and then takes the lock the
    holder released, not a stale one."""
    store = tmp_path / "b.zarr"
    holder = _holder(store)
    seen = []

    def release_once_waiting(found: dict) -> None:
        seen.append(found)
        holder.stdin.write("release\n")
        holder.stdin.flush()

    lock = StoreLock(store)
    try:
        lock.acquire(timeout=120, on_wait=release_once_waiting)  # a hang guard only
        try:
            assert [found["pid"] for found in seen] == [holder.pid]  # it waited, for it
            assert lock.held and lock.taken_over is None
            assert lock.holder()["pid"] == os.getpid()
        finally:
            lock.release()
        assert holder.stdout.readline().strip() == "released"
        holder.wait(timeout=30)
    finally:
        if holder.poll() is None:
            holder.kill()
            holder.wait()
        holder.stdin.close()
        holder.stdout.close()
    assert holder.returncode == 0 and not _lock_file(store).exists()


def test_two_concurrent_cli_basins_do_the_work_once(tmp_path, long_ref):
    """The second is refused naming the first; a third with --wait waits and computes
    nothing; the store is that of a single run. The first is held (SIGSTOP) while it holds
    the lock, until the second has been refused and the third says it waits: no outcome
    rests on how fast the first runs."""
    store = tmp_path / "b.zarr"
    first = subprocess.Popen([*CLI, *LONG, "--store", str(store)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)  # fmt: skip
    third = None
    try:
        _wait_for(lambda: StoreLock(store).holder().get("pid") == first.pid
                  or first.poll() is not None)  # fmt: skip
        first.send_signal(signal.SIGSTOP)  # alive, holding the lock, at work no more
        assert first.poll() is None, first.stderr.read()
        assert StoreLock(store).holder()["pid"] == first.pid
        third = subprocess.Popen([*CLI, *LONG, "--store", str(store), "--wait", "inf"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True)  # fmt: skip
        waiting = third.stderr.readline()  # its readiness: it found the lock held
        assert f"waiting for {store}: being written by pid {first.pid} on " in waiting
        second = subprocess.run([*CLI, *LONG, "--store", str(store)], capture_output=True,
                                text=True, timeout=120)  # fmt: skip
        first.send_signal(signal.SIGCONT)
        out1, err1 = first.communicate(timeout=300)
        out3, err3 = third.communicate(timeout=300)
    finally:
        for proc in (first, third):
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGCONT)
                proc.kill()
                proc.wait()
    assert first.returncode == 0, err1
    assert "100 computed (local), 0 found done" in out1
    assert second.returncode == 2 and second.stdout == ""
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and f"being written by pid {first.pid} on " in lines[0], lines
    assert third.returncode == 0, err3
    assert "0 computed (local), 100 found done" in out3
    assert err3 == ""  # nothing after its one "waiting for" line
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        stored = open_basin(store).load()
    xr.testing.assert_identical(stored, long_ref)
    assert not _lock_file(store).exists()


def test_a_sigkilled_cli_writer_leaves_a_stale_lock_that_is_taken_over(tmp_path, long_ref):
    store = tmp_path / "b.zarr"
    cmd = [*CLI, *LONG, "--store", str(store)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _wait_for(lambda: _done(store) >= 2 or proc.poll() is not None)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert _lock_file(store).exists() and StoreLock(store).holder()["pid"] == proc.pid
    kept = _done(store)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"stale lock of pid {proc.pid} on " in r.stdout and "taken over" in r.stdout
    assert f"{100 - kept} computed (local), {kept} found done" in r.stdout
    assert not _lock_file(store).exists()
    xr.testing.assert_identical(open_basin(store).load(), long_ref)
