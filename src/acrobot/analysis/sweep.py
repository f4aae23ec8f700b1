"""Chunked, resumable sweeps: many independent rows, computed chunk by chunk, kept in a store.

A :class:`Sweep` is ``n_rows`` independent computations (one initial state each, say) described
by a JSON-serialisable ``config`` and a pure, module-level function
``compute(config, start, stop, workers) -> {output name: array}`` that returns rows
``start:stop``. :func:`run_sweep` splits the rows into chunks of ``chunk_rows`` and runs them

- locally (``scheduler=None``): one chunk after the other in this process, each chunk's rows
  spread over numba's thread pool (``workers`` threads, default all of them: both cores here).
  Threads rather than processes: numba's parallel kernel already spreads a chunk's
  independent rows over the cores, and nothing has to be pickled, imported or loaded from
  the numba cache again in another process;
- on a Dask cluster (``scheduler="tcp://HOST:8786"``, or a ``distributed.Client``): every
  chunk is a task ``compute(config, start, stop, None)`` that imports the package on the
  worker; this process (the driver) gathers the results as they complete and is the only
  writer of the store.

A chunk's result does not depend on where or with how many threads it ran (each row is its
own deterministic computation), so every way of running a sweep gives the same arrays, bit
for bit.

The store (``store="run.zarr"``) keeps every finished chunk. It is a Zarr (v3) directory in
the layout of the sweep's own Dataset (``Sweep.dataset``, e.g. the basin's: dimensions
``(velocity, theta_p, theta_a)``), so that ``xarray.open_zarr(path)`` alone reads it, with
no warning (consolidated metadata) and without this package::

    run.zarr/
      zarr.json      root group: the Dataset's attributes (configuration; once finished, the
                     summaries) and the consolidated metadata of everything below
      <output>/      one array per output, shape (*grid, ...), named dimensions, units and
                     long names in its attributes; unwritten rows read as the fill value
                     (NaN, False, -1)
      <coordinate>/  the Dataset's coordinates (e.g. theta_p, theta_a [deg], dthp [rad/s])
      _sweep/        the bookkeeping, out of the Dataset's way:
        zarr.json    attribute "acrobot_sweep": {"format", "label", "config" (the full
                     configuration), "config_sha256" (hash of config, n_rows and outputs),
                     "n_rows", "chunk_rows", "n_chunks", "outputs", "grid_dims",
                     "grid_shape", "finalised"}
        done/        uint8, shape (n_chunks,), one Zarr chunk (file) per sweep chunk:
                     1 once every output of that chunk has been written

Sweep rows are the grid's cells in C order (the last dimension fastest); a sweep chunk's
rows are written as the few boxes of the grid they cover. A chunk is written data first,
marker second; Zarr writes every file to a temporary name and renames it into place
(``os.replace``), so a marker is either absent or complete. A run killed at any moment
therefore leaves finished chunks marked and any chunk it was writing unmarked: the next run
with the same configuration skips the marked chunks, computes the others again (overwriting
whatever half-written data they hold) and ends with exactly the arrays of an uninterrupted
run (Zarr deletes, rather than writes, a chunk that is all fill value, which reads back the
same). The store is created in a temporary directory and renamed into place, so it is never
seen half-initialised. A store written with another configuration (or an older layout) is
refused with a :class:`ValueError` that names what differs; results are never mixed. When
the last chunk is written, the Dataset's summary attributes are added and the store is
marked ``finalised``.

One writer per store (:class:`StoreLock`): a run that has anything to write holds an
exclusive ``flock`` on ``.<store>.lock`` beside the store, which records its pid, host,
start time and command line. A second writer is refused with one line naming the holder
(:class:`StoreLocked`, a ``ValueError``), or waits ``lock_timeout`` seconds for it and then
resumes what is left (nothing, if the first finished): the work is done once. The kernel
drops a ``flock`` when its process dies, so the file a SIGKILLed writer leaves behind is
stale by construction; the next writer takes it over (``SweepReport.lock_taken_over``).
Readers of a finished store take no lock.

Ctrl-C stops a run between two writes (a chunk's computation returns to Python every
fraction of a second: :data:`acrobot.batch.engine.BLOCK_STEPS`): :class:`SweepInterrupted`
(a ``KeyboardInterrupt``) says how many chunks are kept, and the lock is released. A
progress bar (tqdm, on stderr) is shown only when stderr is a terminal.

Running on a Dask cluster
-------------------------
Every machine needs this package installed (same version: a worker whose model or engine
sources differ from the driver's refuses the task). Start a scheduler and workers::

    dask scheduler                                      # prints tcp://HOST:8786
    dask worker tcp://HOST:8786 --nworkers 1 --nthreads 1   # on each machine

then ``acrobot basin --scheduler tcp://HOST:8786 --store run.zarr`` (or
``basin_map(..., scheduler="tcp://HOST:8786")``). One worker process with one Dask thread
per machine is best: each task already uses all of numba's threads (set
``NUMBA_NUM_THREADS`` on the worker to change that); tasks sharing a process run one at a
time. A scheduler that cannot be reached within ``connect_timeout`` (5 s), or that has no
worker within :data:`WORKER_WAIT` seconds, is a :class:`ValueError`.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import shutil
import socket
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._interrupt import on_hard_exit

__all__ = [
    "Output",
    "Sweep",
    "SweepReport",
    "SweepResult",
    "SweepInterrupted",
    "SweepStore",
    "StoreLock",
    "StoreLocked",
    "describe_holder",
    "flat_dataset",
    "run_sweep",
    "chunk_bounds",
    "config_hash",
    "STORE_FORMAT",
    "ATTRS_KEY",
    "DONE",
    "BOOKKEEPING",
    "DEFAULT_CHUNK_ROWS",
    "CONNECT_TIMEOUT",
    "WORKER_WAIT",
]

#: Version of the store layout written by :class:`SweepStore` (1: flat rows, done at the root).
STORE_FORMAT = 2
#: Attribute of the bookkeeping group holding the sweep's description.
ATTRS_KEY = "acrobot_sweep"
#: Name of the per-chunk completion array (in the bookkeeping group).
DONE = "done"
#: Sub-group holding the resumability bookkeeping (``done``, the configuration and its hash).
BOOKKEEPING = "_sweep"
#: Rows per chunk unless told otherwise (an existing store keeps its own).
DEFAULT_CHUNK_ROWS = 64
#: Seconds allowed to reach a Dask scheduler [s].
CONNECT_TIMEOUT = 5.0
#: Seconds to wait for a first Dask worker once the scheduler answers [s].
WORKER_WAIT = 10.0

#: Chunk computations of one process run one at a time (each uses all numba threads; this
#: also keeps a Dask worker with several threads from calling the kernels concurrently).
_COMPUTE_LOCK = threading.Lock()

ComputeFn = Callable[[dict, int, int, "int | None"], Mapping[str, np.ndarray]]
DatasetFn = Callable[["Sweep", "Mapping[str, np.ndarray] | None"], Any]


# ------------------------------------------------------------------------- description
@dataclass(frozen=True)
class Output:
    """One array a sweep produces: ``n_rows`` entries of shape ``shape``.

    Parameters
    ----------
    name : str
        Array name (not ``"done"``).
    dtype : str
        NumPy dtype name: ``"float64"``, ``"bool"``, ``"int64"``, ...
    shape : tuple of int
        Shape of one row's entry (``()`` for a scalar).
    dims : tuple of str
        Names of those trailing dimensions.
    """

    name: str
    dtype: str
    shape: tuple[int, ...] = ()
    dims: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.name or self.name == DONE or "/" in self.name or self.name.startswith("."):
            raise ValueError(f"bad output name {self.name!r}")
        object.__setattr__(self, "dtype", np.dtype(self.dtype).name)
        object.__setattr__(self, "shape", tuple(int(s) for s in self.shape))
        object.__setattr__(self, "dims", tuple(str(d) for d in self.dims))
        if len(self.dims) != len(self.shape):
            raise ValueError(f"output {self.name}: {len(self.shape)} trailing dims need names")

    @property
    def fill(self) -> Any:
        """Value of rows not computed yet: NaN, False or -1."""
        kind = np.dtype(self.dtype).kind
        return {"f": math.nan, "c": math.nan, "b": False}.get(kind, -1)

    def describe(self) -> dict[str, Any]:
        """JSON description (part of the configuration hash)."""
        return {"name": self.name, "dtype": self.dtype, "shape": list(self.shape),
                "dims": list(self.dims)}  # fmt: skip


def _canonical(config: Any, what: str = "config") -> Any:
    """``config`` as plain JSON values (tuples -> lists); ValueError if it is not JSON."""
    try:
        return json.loads(json.dumps(config, allow_nan=False))
    except (TypeError, ValueError) as e:
        raise ValueError(
            f"sweep {what} must be JSON-serialisable with finite numbers: {e}"
        ) from None


def config_hash(description: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of the canonical JSON of ``description`` (sorted keys, no spaces)."""
    text = json.dumps(description, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class Sweep:
    """A sweep: ``n_rows`` independent rows computed by ``compute`` from ``config``.

    Parameters
    ----------
    config : mapping
        Everything the result depends on, JSON-serialisable (stored and hashed).
    n_rows : int
        Number of rows, >= 1.
    outputs : sequence of Output
        The arrays ``compute`` returns.
    compute : callable ``(config, start, stop, workers) -> {name: array}``
        Rows ``start:stop`` (each array of shape ``(stop - start, *output.shape)``); ``workers``
        is a thread count or ``None`` (all). Must be a pure, module-level function (Dask
        pickles it by reference) that gives the same bits for the same rows wherever it runs.
    label : str
        Short name for progress bars and task keys.
    dataset : callable ``(sweep, data or None) -> xarray.Dataset``, optional
        The sweep's result as a Dataset, from ``data`` (``{name: (n_rows, ...) array}``);
        called with ``None`` it returns the layout only (any values, no attributes derived
        from the data). Every output must be a variable whose leading dimensions (the grid,
        in row order: C order, the last fastest) multiply to ``n_rows``, followed by the
        output's own. The store is written in this layout (module docstring). Default:
        :func:`flat_dataset` (one ``row`` dimension).
    """

    config: Mapping[str, Any]
    n_rows: int
    outputs: tuple[Output, ...]
    compute: ComputeFn
    label: str = "sweep"
    dataset: DatasetFn | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "config", _canonical(dict(self.config)))
        if isinstance(self.n_rows, bool) or int(self.n_rows) != self.n_rows or self.n_rows < 1:
            raise ValueError(f"a sweep needs at least one row, got n_rows = {self.n_rows}")
        object.__setattr__(self, "n_rows", int(self.n_rows))
        outs = tuple(self.outputs)
        names = [o.name for o in outs]
        if not outs or len(set(names)) != len(names):
            raise ValueError(f"outputs must be non-empty with distinct names, got {names}")
        object.__setattr__(self, "outputs", outs)

    def description(self) -> dict[str, Any]:
        """What the store's hash covers: ``config``, ``n_rows`` and the output layout."""
        return {
            "config": self.config,
            "n_rows": self.n_rows,
            "outputs": [o.describe() for o in self.outputs],
        }

    @property
    def config_hash(self) -> str:
        """SHA-256 (hex) of :meth:`description`."""
        return config_hash(self.description())

    def to_dataset(self, data: Mapping[str, np.ndarray] | None):
        """The result as an :class:`xarray.Dataset` (``None``: the layout, filled)."""
        return (self.dataset or flat_dataset)(self, data)

    def grid_shape(self, ds) -> tuple[int, ...]:
        """The grid of ``ds`` (from :meth:`to_dataset`): leading dimensions of the outputs."""
        grids = set()
        for o in self.outputs:
            if o.name not in ds:
                raise ValueError(f"the sweep's dataset has no variable {o.name!r}")
            var = ds[o.name]
            if var.ndim < len(o.shape) + 1 or tuple(var.shape[var.ndim - len(o.shape) :]) != (
                o.shape
            ):
                raise ValueError(f"variable {o.name} has shape {var.shape}, not (grid, {o.shape})")
            grids.add(tuple(zip(var.dims, var.shape, strict=True))[: var.ndim - len(o.shape)])
        if len(grids) != 1:
            raise ValueError(f"the sweep's outputs lie on different grids: {sorted(grids)}")
        (grid,) = grids
        shape = tuple(n for _, n in grid)
        if math.prod(shape) != self.n_rows:
            raise ValueError(f"grid {shape} does not hold the sweep's {self.n_rows} rows")
        return shape


def flat_dataset(sweep: Sweep, data: Mapping[str, np.ndarray] | None):
    """Default layout of a sweep: every output along one ``row`` dimension (0 .. n_rows-1)."""
    import xarray as xr

    variables = {}
    for o in sweep.outputs:
        values = (
            np.full((sweep.n_rows, *o.shape), o.fill, dtype=o.dtype)
            if data is None
            else np.asarray(data[o.name])
        )
        variables[o.name] = (("row", *o.dims), values)
    return xr.Dataset(variables, coords={"row": np.arange(sweep.n_rows)},
                      attrs={"title": sweep.label})  # fmt: skip


def chunk_bounds(n_rows: int, chunk_rows: int, index: int) -> tuple[int, int]:
    """Rows ``start:stop`` of chunk ``index`` (the last chunk may be short)."""
    start = index * chunk_rows
    return start, min(n_rows, start + chunk_rows)


def _check_chunk_rows(chunk_rows: Any) -> int:
    if isinstance(chunk_rows, bool) or not isinstance(chunk_rows, (int, np.integer)):
        raise ValueError(f"chunk_rows must be a positive integer, got {chunk_rows!r}")
    if chunk_rows < 1:
        raise ValueError(f"chunk_rows must be a positive integer, got {chunk_rows}")
    return int(chunk_rows)


# ------------------------------------------------------------------------- results
@dataclass
class SweepReport:
    """How a :func:`run_sweep` call went.

    Attributes
    ----------
    n_rows, chunk_rows, n_chunks : int
    chunks_skipped : int
        Chunks found finished in the store.
    chunks_computed : int
        Chunks computed by this call.
    rows_computed : int
        Rows in those chunks.
    elapsed : float
        Wall time of the computation and writes [s] (store opening excluded).
    store : str or None
    scheduler : str or None
        Dask scheduler address, or ``None`` for a local run.
    lock_taken_over : dict or None
        The holder (pid, host, start) of a stale lock this call took over: a writer that
        died (SIGKILL) without releasing it.
    """

    n_rows: int
    chunk_rows: int
    n_chunks: int
    chunks_skipped: int = 0
    chunks_computed: int = 0
    rows_computed: int = 0
    elapsed: float = 0.0
    store: str | None = None
    scheduler: str | None = None
    lock_taken_over: dict[str, Any] | None = None

    @property
    def chunks_done(self) -> int:
        """Chunks finished, from the store or by this call."""
        return self.chunks_skipped + self.chunks_computed


@dataclass
class SweepResult:
    """The arrays of a finished sweep (``{output name: (n_rows, ...) array}``) and its report."""

    data: dict[str, np.ndarray]
    report: SweepReport
    sweep: Sweep | None = field(default=None, repr=False)


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_sweep`; ``report`` counts the chunks kept (in the store)."""

    def __init__(self, report: SweepReport) -> None:
        self.report = report
        kept = (
            f"{report.chunks_done} of {report.n_chunks} chunks are in {report.store}; "
            "run it again with the same configuration to resume"
            if report.store
            else "no store was given, nothing is kept"
        )
        super().__init__(f"sweep interrupted: {kept}")


# ------------------------------------------------------------------------- the store
def _short(value: Any, width: int = 48) -> str:
    text = json.dumps(value, sort_keys=True, allow_nan=False, ensure_ascii=False)
    return text if len(text) <= width else text[: width - 3] + "..."


def _flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: value}


def describe_difference(
    stored: Mapping[str, Any], wanted: Mapping[str, Any], limit: int = 4
) -> str:
    """``"key: <stored> in the store, <wanted> now; ..."`` for every leaf that differs."""
    a = _flatten(dict(stored))
    b = _flatten(dict(wanted))
    diffs = []
    # settings first; what is derived from them (descriptions, kernel data, grid values) last
    derived = ("description", "kernel_spec", "values", "n_steps")
    keys = sorted(set(a) | set(b), key=lambda k: (any(d in k for d in derived), k))
    for key in keys:
        if a.get(key, "<missing>") != b.get(key, "<missing>"):
            name = key.removeprefix("config.")
            sa = _short(a[key]) if key in a else "(absent)"
            sb = _short(b[key]) if key in b else "(absent)"
            diffs.append(f"{name}: {sa} in the store, {sb} now")
    if not diffs:
        return "same settings, different hash (store written by another version)"
    more = f"; and {len(diffs) - limit} more" if len(diffs) > limit else ""
    return "; ".join(diffs[:limit]) + more


class StoreLocked(ValueError):
    """Another live process writes this store; ``holder`` describes it (pid, host, start)."""

    def __init__(self, message: str, holder: Mapping[str, Any]) -> None:
        super().__init__(message)
        self.holder = dict(holder)


def describe_holder(holder: Mapping[str, Any]) -> str:
    """``"pid 123 on host, since 2026-01-01 12:00:00 UTC (acrobot basin ...)"``."""
    since = holder.get("started")
    when = (
        time.strftime(" since %Y-%m-%d %H:%M:%S UTC", time.gmtime(float(since)))
        if isinstance(since, (int, float))
        else ""
    )
    cmd = holder.get("command")
    what = f" ({_short(cmd, 60).strip(chr(34))})" if cmd else ""
    return f"pid {holder.get('pid', '?')} on {holder.get('host', '?')}{when}{what}"


class StoreLock:
    """One writer per store: an exclusive ``flock`` on ``.<store name>.lock`` beside it.

    The file holds the holder's pid, host, start time and command line (JSON) for the
    message a second writer gets. The kernel releases a ``flock`` when its holder dies, by
    any signal, SIGKILL included: a lock file left behind by a killed writer is therefore
    *stale* by construction (its pid is gone), detected when the next writer locks it, and
    taken over (``taken_over`` describes the dead holder). The holder removes the file when
    it releases the lock; a waiter that locked a removed file sees that the path now names
    another file (or none) and starts again.

    Parameters
    ----------
    store : path-like
        The store directory (need not exist yet).
    """

    def __init__(self, store: str | os.PathLike) -> None:
        store = Path(store).absolute()
        self.path = store.parent / f".{store.name}.lock"
        self.store = store
        self._fd: int | None = None
        self._forget: Callable[[], None] = lambda: None
        self.taken_over: dict[str, Any] | None = None

    def holder(self) -> dict[str, Any]:
        """What the lock file says (empty if absent or unreadable)."""
        try:
            text = self.path.read_text(encoding="utf-8")
            info = json.loads(text) if text.strip() else {}
            return info if isinstance(info, dict) else {}
        except (OSError, ValueError):
            return {}

    def acquire(self, timeout: float | None = 0.0, on_wait: Callable | None = None) -> None:
        """Take the lock, waiting at most ``timeout`` seconds (``None``: as long as it takes).

        Raises
        ------
        StoreLocked
            Still held by a live process after ``timeout`` (one line naming the holder).
        ValueError
            The lock file cannot be created (directory missing or not writable).
        """
        import fcntl

        deadline = None if timeout is None else time.monotonic() + max(0.0, float(timeout))
        waited = False
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as e:
                raise ValueError(
                    f"cannot lock store {str(self.store)!r}: {e.strerror or e} ({self.path})"
                ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                holder = self.holder()
                if deadline is not None and time.monotonic() >= deadline:
                    waited_for = f" after waiting {timeout:g} s" if timeout else ""
                    raise StoreLocked(
                        f"store {str(self.store)!r} is being written by "
                        f"{describe_holder(holder)}{waited_for}; wait for it to finish, or "
                        "use another store",
                        holder,
                    ) from None
                if not waited and on_wait is not None:
                    on_wait(holder)
                waited = True
                time.sleep(0.05)  # short: Ctrl-C while waiting is honoured at once
                continue
            try:
                here = os.fstat(fd)
                now = os.stat(self.path)
            except FileNotFoundError:  # released and removed between our open and flock
                os.close(fd)
                continue
            if (here.st_ino, here.st_dev) != (now.st_ino, now.st_dev):
                os.close(fd)
                continue
            previous = self.holder()
            if previous:  # a file nobody holds: its writer died without releasing it
                self.taken_over = previous
            info = {
                "pid": os.getpid(),
                "host": socket.gethostname(),
                "started": time.time(),
                "command": " ".join(sys.argv) if sys.argv and sys.argv[0] else "python",
            }
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps(info).encode(), 0)
            self._fd = fd
            self._forget = on_hard_exit(self._remove_file)  # Ctrl-C watchdog: no stale file
            return

    def _remove_file(self) -> None:
        try:
            self.path.unlink()
        except OSError:
            pass

    def release(self) -> None:
        """Remove the lock file and unlock (idempotent)."""
        if self._fd is None:
            return
        self._remove_file()
        os.close(self._fd)  # closing the descriptor releases the flock
        self._fd = None
        self._forget()

    @property
    def held(self) -> bool:
        """Whether this object holds the lock."""
        return self._fd is not None


def _grid_boxes(start: int, stop: int, shape: tuple[int, ...]) -> Iterator[tuple[tuple, int, int]]:
    """Split flat C-order rows ``start:stop`` of a grid of ``shape`` into boxes.

    Yields ``(index, a, b)``: a tuple of slices (one per grid axis) selecting a box of the
    grid whose cells are exactly the flat rows ``a:b``; at most ``2 len(shape) - 1`` boxes.
    """
    if start >= stop:
        return
    if len(shape) == 1:
        yield (slice(start, stop),), start, stop
        return
    inner = math.prod(shape[1:])
    i0, r0 = divmod(start, inner)
    i1, r1 = divmod(stop, inner)
    if i0 == i1:
        for sl, a, b in _grid_boxes(r0, r1, shape[1:]):
            yield (slice(i0, i0 + 1), *sl), i0 * inner + a, i0 * inner + b
        return
    if r0:
        for sl, a, b in _grid_boxes(r0, inner, shape[1:]):
            yield (slice(i0, i0 + 1), *sl), i0 * inner + a, i0 * inner + b
        i0 += 1
    if i1 > i0:
        full = tuple(slice(None) for _ in shape[1:])
        yield (slice(i0, i1), *full), i0 * inner, i1 * inner
    if r1:
        for sl, a, b in _grid_boxes(0, r1, shape[1:]):
            yield (slice(i1, i1 + 1), *sl), i1 * inner + a, i1 * inner + b


def _zarr_chunks(grid: tuple[int, ...], chunk_rows: int) -> tuple[int, ...]:
    """Zarr chunk shape over the grid axes: trailing axes whole while they fit in about
    ``chunk_rows`` cells, then part of the next axis, ones before."""
    out = [1] * len(grid)
    size = 1
    for ax in range(len(grid) - 1, -1, -1):
        if size * grid[ax] <= chunk_rows:
            out[ax] = grid[ax]
            size *= grid[ax]
        else:
            out[ax] = max(1, chunk_rows // size)
            break
    return tuple(out)


@contextmanager
def _quiet_zarr() -> Iterator[None]:
    """Zarr's notes that consolidated metadata and fixed-width strings are not (yet) part of
    the v3 specification: true, and nothing a user can act on."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*Consolidated metadata.*")
        warnings.filterwarnings("ignore", message=".*does not have a Zarr V3 specification.*")
        yield


class SweepStore:
    """The Zarr directory of a sweep (layout: module docstring). Use :meth:`open`."""

    def __init__(
        self, path: Path, group: Any, sweep: Sweep, chunk_rows: int, lock: StoreLock | None
    ) -> None:
        self.path = path
        self.group = group
        self.sweep = sweep
        self.chunk_rows = chunk_rows
        self.n_chunks = -(-sweep.n_rows // chunk_rows)
        self.lock = lock
        self._arrays: dict[str, Any] = {}
        meta = group[BOOKKEEPING].attrs[ATTRS_KEY]
        self.grid_shape = tuple(int(s) for s in meta["grid_shape"])

    def _array(self, name: str) -> Any:
        if name not in self._arrays:
            self._arrays[name] = self.group[f"{BOOKKEEPING}/{DONE}" if name == DONE else name]
        return self._arrays[name]

    # -------------------------------------------------------------- open / create
    @classmethod
    def open(
        cls,
        path: str | os.PathLike,
        sweep: Sweep,
        chunk_rows: int | None,
        lock_timeout: float | None = 0.0,
        on_wait: Callable | None = None,
    ) -> SweepStore:
        """Open the store of ``sweep`` at ``path``, creating it if it does not exist.

        A store that still needs writing (new, unfinished, or finished but not finalised) is
        locked (:class:`StoreLock`) until :meth:`close`; a finished one is opened read-only
        without a lock.

        Parameters
        ----------
        path : path-like
            Zarr directory (created if absent or an empty directory).
        sweep : Sweep
        chunk_rows : int or None
            Rows per chunk of a new store (default :data:`DEFAULT_CHUNK_ROWS`); ``None``
            keeps an existing store's, another number than the existing store's is an error.
        lock_timeout : float or None
            Seconds to wait for another writer of the same store (``None``: until it ends).
        on_wait : callable, optional
            Called once with the holder's description when the lock is busy.

        Raises
        ------
        StoreLocked
            Another live process writes the store (after ``lock_timeout``).
        ValueError
            ``path`` is not a directory we can create or write, is not a sweep store, or holds
            a sweep of another configuration or chunking.
        """
        import zarr

        path = Path(path)
        if path.exists() and not path.is_dir():
            raise ValueError(f"store {str(path)!r} exists and is not a directory")
        if path.is_dir() and any(path.iterdir()):
            store = cls._open_existing(zarr, path, sweep, chunk_rows, None)
            if store.finalised():
                return store  # nothing to write: readers take no lock
        parent = path.absolute().parent
        if not parent.is_dir():
            raise ValueError(f"cannot create store {str(path)!r}: no directory {str(parent)!r}")
        if not os.access(parent, os.W_OK | os.X_OK):
            what = "resume" if path.is_dir() else "create"
            raise ValueError(f"cannot {what} store {str(path)!r}: permission denied")
        lock = StoreLock(path)
        lock.acquire(lock_timeout, on_wait)
        try:
            return cls._open_locked(zarr, path, sweep, chunk_rows, lock)
        except BaseException:
            lock.release()
            raise

    @classmethod
    def _open_locked(
        cls, zarr: Any, path: Path, sweep: Sweep, chunk_rows: int | None, lock: StoreLock
    ) -> SweepStore:
        """Open or create ``path`` while holding its lock (it may have changed meanwhile)."""
        if path.is_dir() and any(path.iterdir()):
            return cls._open_existing(zarr, path, sweep, chunk_rows, lock)
        chunk_rows = _check_chunk_rows(DEFAULT_CHUNK_ROWS if chunk_rows is None else chunk_rows)
        tmp = path.absolute().parent / f".{path.name}.{uuid.uuid4().hex[:12]}.tmp"
        try:
            cls._initialise(zarr, tmp, sweep, chunk_rows)
            os.rename(tmp, path)  # atomic; replaces an empty directory
        except OSError as e:
            raise ValueError(f"cannot create store {str(path)!r}: {e.strerror or e}") from None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return cls(path, zarr.open_group(str(path), mode="r+"), sweep, chunk_rows, lock)

    @staticmethod
    def _initialise(zarr: Any, where: Path, sweep: Sweep, chunk_rows: int) -> None:
        """Write the empty store: the dataset's layout (coordinates, attributes, empty data
        arrays) by xarray, then the bookkeeping group, then consolidated metadata."""
        import dask.array as da

        template = sweep.to_dataset(None)
        grid = sweep.grid_shape(template)
        for name, var in list(template.coords.items()):  # text as variable-length strings,
            if var.dtype.kind == "U":  # a Zarr v3 data type other readers know
                template = template.assign_coords({name: var.astype(object)})
        zchunks = _zarr_chunks(grid, chunk_rows)
        encoding = {}
        for out in sweep.outputs:
            var = template[out.name]
            chunks = zchunks + out.shape
            var.data = da.full(var.shape, out.fill, dtype=out.dtype, chunks=chunks)
            encoding[out.name] = {"chunks": chunks, "fill_value": out.fill}
        with _quiet_zarr():
            template.to_zarr(
                str(where), mode="w-", compute=False, zarr_format=3, consolidated=False,
                encoding=encoding,
            )  # fmt: skip
            group = zarr.open_group(str(where), mode="r+")
            book = group.create_group(BOOKKEEPING)
            n_chunks = -(-sweep.n_rows // chunk_rows)
            book.create_array(
                DONE,
                shape=(n_chunks,),
                chunks=(1,),
                dtype="uint8",
                fill_value=0,
                compressors=None,
                dimension_names=("chunk",),
            )
            book.attrs[ATTRS_KEY] = {  # last but one: a store with these attributes is complete
                "format": STORE_FORMAT,
                "label": sweep.label,
                "config_sha256": sweep.config_hash,
                "chunk_rows": chunk_rows,
                "n_chunks": n_chunks,
                "grid_dims": list(template[sweep.outputs[0].name].dims[: len(grid)]),
                "grid_shape": list(grid),
                "finalised": False,
                **sweep.description(),
            }
            zarr.consolidate_metadata(str(where))

    @classmethod
    def _open_existing(
        cls, zarr: Any, path: Path, sweep: Sweep, chunk_rows: int | None, lock: StoreLock | None
    ) -> SweepStore:
        not_ours = f"{str(path)!r} exists and is not a sweep store (choose another path)"
        try:
            group = zarr.open_group(str(path), mode="r")
            book = group.get(BOOKKEEPING)
            meta = None if book is None else book.attrs.get(ATTRS_KEY)
            if meta is None and isinstance(group.attrs.get(ATTRS_KEY), dict):
                meta = {"format": group.attrs[ATTRS_KEY].get("format"), "config_sha256": ""}
        except Exception:  # not Zarr at all: zarr raises several kinds
            raise ValueError(not_ours) from None
        if not isinstance(meta, dict) or "config_sha256" not in meta:
            raise ValueError(not_ours)
        if meta.get("format") != STORE_FORMAT:
            raise ValueError(
                f"store {str(path)!r} has layout format {meta.get('format')!r}, "
                f"this version reads {STORE_FORMAT}: delete it to compute it again"
            )
        if meta["config_sha256"] != sweep.config_hash:
            stored = {k: meta.get(k) for k in ("config", "n_rows", "outputs")}
            raise ValueError(
                f"store {str(path)!r} holds a sweep of another configuration "
                f"({describe_difference(stored, sweep.description())}); "
                "use another store path, or delete it to start over"
            )
        stored_rows = int(meta["chunk_rows"])
        if chunk_rows is not None and _check_chunk_rows(chunk_rows) != stored_rows:
            raise ValueError(
                f"store {str(path)!r} is split into chunks of {stored_rows} rows, not "
                f"{chunk_rows}: give chunk_rows {stored_rows} or none to resume it"
            )
        store = cls(path, group, sweep, stored_rows, lock)
        if lock is not None:
            store.group = zarr.open_group(str(path), mode="r+")
            store._arrays.clear()
            store._remove_partial_files()
        return store

    def _remove_partial_files(self) -> None:
        """Delete temporary files left by a write that was killed (Zarr's ``*.partial``)."""
        for f in self.path.rglob("*.partial"):
            try:
                f.unlink()
            except OSError:
                pass

    def close(self) -> None:
        """Release the lock (if this store holds it)."""
        if self.lock is not None:
            self.lock.release()

    # -------------------------------------------------------------- read / write
    def done(self) -> np.ndarray:
        """Which chunks are finished, bool array of shape (n_chunks,)."""
        arr = self._array(DONE)
        try:
            return np.asarray(arr[:]) == 1
        except Exception:  # an unreadable marker (not written by Zarr): read one by one
            flags = np.zeros(self.n_chunks, dtype=bool)
            for i in range(self.n_chunks):
                try:
                    flags[i] = arr[i] == 1
                except Exception:
                    flags[i] = False  # recompute that chunk
            return flags

    def finalised(self) -> bool:
        """Every chunk done and the dataset's summary attributes written."""
        meta = self.group[BOOKKEEPING].attrs.get(ATTRS_KEY, {})
        return bool(meta.get("finalised")) and bool(self.done().all())

    def write_chunk(self, index: int, data: Mapping[str, np.ndarray]) -> None:
        """Write chunk ``index``'s rows of every output (grid boxes), then mark it done."""
        start, stop = chunk_bounds(self.sweep.n_rows, self.chunk_rows, index)
        boxes = list(_grid_boxes(start, stop, self.grid_shape))
        for out in self.sweep.outputs:
            arr = self._array(out.name)
            values = data[out.name]
            for box, a, b in boxes:
                shape = tuple(
                    len(range(*s.indices(n))) for s, n in zip(box, self.grid_shape, strict=True)
                )
                arr[box] = values[a - start : b - start].reshape(shape + out.shape)
        self._array(DONE)[index] = 1  # only after every region is written

    def read(self) -> dict[str, np.ndarray]:
        """Every output as flat rows, shape (n_rows, ...)."""
        return {
            o.name: np.asarray(self._array(o.name)[...]).reshape(self.sweep.n_rows, *o.shape)
            for o in self.sweep.outputs
        }

    def finalise(self, data: Mapping[str, np.ndarray]) -> None:
        """Write the finished dataset's attributes (summaries) at the root, mark the store
        finalised and consolidate the metadata again."""
        import zarr

        attrs = self.sweep.to_dataset(data).attrs
        with _quiet_zarr():
            self.group.attrs.update(_canonical(dict(attrs), "dataset attributes"))
            book = self.group[BOOKKEEPING]
            book.attrs[ATTRS_KEY] = {**book.attrs[ATTRS_KEY], "finalised": True}
            zarr.consolidate_metadata(str(self.path))


# ------------------------------------------------------------------------- running
def _checked(sweep: Sweep, data: Mapping[str, Any], rows: int, index: int) -> dict:
    out = {}
    for o in sweep.outputs:
        if o.name not in data:
            raise ValueError(f"chunk {index}: compute returned no {o.name!r}")
        a = np.asarray(data[o.name])
        if a.shape != (rows, *o.shape):
            raise ValueError(
                f"chunk {index}: {o.name} has shape {a.shape}, expected {(rows, *o.shape)}"
            )
        out[o.name] = a.astype(o.dtype, copy=False)
    return out


def _compute_chunk(compute: ComputeFn, config: dict, start: int, stop: int, workers: int | None):
    """One chunk, serialised with the other chunk computations of this process."""
    with _COMPUTE_LOCK:
        result = compute(config, start, stop, workers)
        return {k: np.asarray(v) for k, v in result.items()}


@contextmanager
def _quiet_distributed() -> Iterator[None]:
    """Silence distributed's connection warnings (the caller reports one line itself)."""
    loggers = [logging.getLogger(n) for n in ("distributed", "distributed.client", "tornado")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for lg, lv in zip(loggers, levels, strict=True):
            lg.setLevel(lv)


def _probe(address: str, timeout: float) -> None:
    """Open and close one connection to ``address`` (own event loop, own thread); raises."""
    import asyncio

    from distributed.comm import connect

    async def probe() -> None:
        comm = await connect(address, timeout=timeout)
        await comm.close()

    error: list[BaseException] = []

    def target() -> None:
        try:
            asyncio.run(probe())
        except BaseException as e:  # handed to the caller
            error.append(e)

    thread = threading.Thread(target=target, name="acrobot-dask-probe", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    if thread.is_alive():
        raise TimeoutError(f"no answer from {address} after {timeout:g} s")
    if error:
        raise error[0]


def _connect(scheduler: Any, timeout: float) -> tuple[Any, bool, str]:
    """``(client, owned, address)`` for a scheduler address or an existing Client."""
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - a dependency of the package
        raise ValueError(
            "a scheduler was given but dask.distributed is not installed "
            "(pip install 'dask[distributed]')"
        ) from None
    if isinstance(scheduler, Client):
        return scheduler, False, str(scheduler.scheduler.address)
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise ValueError(f"scheduler must be an address like tcp://HOST:8786, got {scheduler!r}")
    address = scheduler.strip()
    from distributed.comm import registry
    from distributed.comm.addressing import parse_address

    scheme, _ = parse_address(address)
    if scheme not in registry.backends:  # a Client would fail, then hang at exit
        raise ValueError(
            f"unknown scheme {scheme!r} in scheduler address {address!r} "
            f"(use {', '.join(sorted(registry.backends))}, e.g. tcp://HOST:8786)"
        )
    with _quiet_distributed():
        try:
            _probe(address, timeout)  # a Client that failed to connect hangs at exit
            client = Client(address, timeout=timeout, set_as_default=False)
        except Exception as e:  # OSError, TimeoutError, ValueError for a malformed address
            reason = " ".join(str(e).split()) or type(e).__name__
            if isinstance(e, MemoryError):  # read a frame length from something else
                reason = "it answers, but not as a Dask scheduler"
            raise ValueError(
                f"cannot connect to the Dask scheduler at {address!r} within {timeout:g} s "
                f"({reason})"
            ) from None
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT)
        except Exception:
            client.close()
            raise ValueError(
                f"the Dask scheduler at {address!r} has no worker after {WORKER_WAIT:g} s "
                f"(start one: dask worker {address})"
            ) from None
    return client, True, address


def _progress_bar(enabled: bool | None, total: int, initial: int, label: str):
    from tqdm import tqdm

    show = sys.stderr.isatty() if enabled is None else bool(enabled)
    return tqdm(
        total=total,
        initial=initial,
        unit="row",
        desc=label,
        file=sys.stderr,
        disable=not show,
        dynamic_ncols=True,
        leave=False,
    )


def run_sweep(
    sweep: Sweep,
    *,
    store: str | os.PathLike | None = None,
    chunk_rows: int | None = None,
    scheduler: Any = None,
    workers: int | None = None,
    progress: bool | None = None,
    connect_timeout: float = CONNECT_TIMEOUT,
    lock_timeout: float | None = 0.0,
) -> SweepResult:
    """Run every chunk of ``sweep`` not already in ``store``; return all rows.

    Parameters
    ----------
    sweep : Sweep
    store : path-like, optional
        Zarr directory keeping finished chunks (created if absent, resumed if it holds this
        sweep). Default: keep everything in memory only.
    chunk_rows : int, optional
        Rows per chunk. Default: an existing store's, else :data:`DEFAULT_CHUNK_ROWS`.
    scheduler : str or distributed.Client, optional
        Dask scheduler address (``tcp://HOST:8786``) or client; default: run locally.
    workers : int, optional
        Threads per chunk for a local run (default all of numba's); ignored with a scheduler.
    progress : bool, optional
        Show a tqdm bar on stderr; default only when stderr is a terminal.
    connect_timeout : float
        Seconds allowed to reach the scheduler [s].
    lock_timeout : float or None
        Seconds to wait when another process writes ``store`` (default 0: refuse at once;
        ``None``: wait until it is done). A writer that waited finds the other's chunks done
        and computes only what is left (nothing, if the other finished).

    Returns
    -------
    SweepResult
        ``data[name]`` of shape ``(n_rows, *shape)``, identical bit for bit whichever way the
        chunks were run, whether resumed or not.

    Raises
    ------
    StoreLocked
        (a ValueError) Another live process writes ``store``: one line naming it.
    ValueError
        Unusable or foreign store, bad ``chunk_rows``, unreachable scheduler, or an error of
        ``compute`` itself.
    SweepInterrupted
        Ctrl-C; finished chunks stay in the store.
    """
    if not isinstance(sweep, Sweep):
        raise ValueError(f"sweep must be a Sweep, got {type(sweep).__name__}")
    if chunk_rows is not None:
        chunk_rows = _check_chunk_rows(chunk_rows)
    if store is not None:

        def waiting(holder: Mapping[str, Any]) -> None:
            print(f"{sweep.label}: waiting for {store}: being written by "
                  f"{describe_holder(holder)}", file=sys.stderr)  # fmt: skip

        st = SweepStore.open(store, sweep, chunk_rows, lock_timeout, waiting)
        try:
            return _run_opened(sweep, st, st.chunk_rows, scheduler, workers, progress,
                               connect_timeout)  # fmt: skip
        finally:
            st.close()
    rows_per = chunk_rows if chunk_rows is not None else DEFAULT_CHUNK_ROWS
    return _run_opened(sweep, None, rows_per, scheduler, workers, progress, connect_timeout)


def _run_opened(
    sweep: Sweep,
    st: SweepStore | None,
    rows_per: int,
    scheduler: Any,
    workers: int | None,
    progress: bool | None,
    connect_timeout: float,
) -> SweepResult:
    """:func:`run_sweep` once the store (if any) is open and locked."""
    if st is not None:
        done = st.done()
    else:
        done = np.zeros(-(-sweep.n_rows // rows_per), dtype=bool)
    n_chunks = done.size
    report = SweepReport(
        n_rows=sweep.n_rows,
        chunk_rows=rows_per,
        n_chunks=n_chunks,
        chunks_skipped=int(done.sum()),
        store=None if st is None else str(st.path),
        lock_taken_over=None if st is None or st.lock is None else st.lock.taken_over,
    )
    pending = [int(i) for i in np.flatnonzero(~done)]
    memory = (
        None
        if st is not None
        else {
            o.name: np.full((sweep.n_rows, *o.shape), o.fill, dtype=o.dtype) for o in sweep.outputs
        }
    )

    def sink(index: int, data: Mapping[str, Any]) -> None:
        start, stop = chunk_bounds(sweep.n_rows, rows_per, index)
        data = _checked(sweep, data, stop - start, index)
        if st is not None:
            st.write_chunk(index, data)
        else:
            for name, a in data.items():
                memory[name][start:stop] = a
        report.chunks_computed += 1
        report.rows_computed += stop - start
        bar.update(stop - start)

    rows_done = sum(
        chunk_bounds(sweep.n_rows, rows_per, i)[1] - chunk_bounds(sweep.n_rows, rows_per, i)[0]
        for i in np.flatnonzero(done)
    )
    t0 = time.perf_counter()
    bar = _progress_bar(progress, sweep.n_rows, rows_done, sweep.label)
    try:
        if pending and scheduler is None:
            for i in pending:
                start, stop = chunk_bounds(sweep.n_rows, rows_per, i)
                sink(i, _compute_chunk(sweep.compute, sweep.config, start, stop, workers))
        elif pending:
            _run_dask(sweep, scheduler, pending, rows_per, sink, report, connect_timeout)
    except KeyboardInterrupt:
        report.elapsed = time.perf_counter() - t0
        raise SweepInterrupted(report) from None
    finally:
        bar.close()
    report.elapsed = time.perf_counter() - t0
    data = st.read() if st is not None else memory
    if st is not None and st.lock is not None:
        st.finalise(data)  # the dataset's summary attributes; readers need no lock from now
    return SweepResult(data=data, report=report, sweep=sweep)


def _run_dask(
    sweep: Sweep,
    scheduler: Any,
    pending: Sequence[int],
    rows_per: int,
    sink: Callable[[int, Mapping[str, Any]], None],
    report: SweepReport,
    timeout: float,
) -> None:
    """Submit the pending chunks to a Dask cluster; write each result as it completes."""
    from distributed import as_completed

    client, owned, address = _connect(scheduler, timeout)
    report.scheduler = address
    token = uuid.uuid4().hex[:8]
    futures: dict[Any, int] = {}
    try:
        for i in pending:
            start, stop = chunk_bounds(sweep.n_rows, rows_per, i)
            fut = client.submit(
                _compute_chunk,
                sweep.compute,
                sweep.config,
                start,
                stop,
                None,
                key=f"{sweep.label}-{sweep.config_hash[:12]}-{token}-{i}",
                retries=1,
            )
            futures[fut] = i
        for fut in as_completed(list(futures), loop=client.loop):
            data = fut.result()
            sink(futures[fut], data)
            fut.release()
    finally:
        try:
            client.cancel(list(futures))
        except Exception:  # the connection may be gone already
            pass
        if owned:
            with _quiet_distributed():
                client.close()
