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
no warning (consolidated metadata) and without this package (an index of several
coordinates, the basin's ``velocity`` of ``dthp``, ``dtha``, is stored as those coordinates:
:func:`~acrobot.analysis.basin_dataset.open_basin` sets it again)::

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

from .cluster import CONNECT_TIMEOUT, WORKER_WAIT
from .description import (
    ATTRS_KEY,
    BOOKKEEPING,
    DEFAULT_CHUNK_ROWS,
    DONE,
    STORE_FORMAT,
    Output,
    Sweep,
    chunk_bounds,
    config_hash,
    flat_dataset,
)
from .lock import StoreLock, StoreLocked, describe_holder
from .run import SweepInterrupted, SweepReport, SweepResult, run_sweep
from .store import SweepStore, describe_difference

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
    "describe_difference",
]
