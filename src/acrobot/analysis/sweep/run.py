""":func:`run_sweep`: every chunk not yet in the store, locally or as tasks on a Dask cluster,
and what the call reports."""

from __future__ import annotations

import os
import sys
import threading
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...records import Record
from .cluster import CONNECT_TIMEOUT, _connect, _quiet_distributed
from .description import DEFAULT_CHUNK_ROWS, ComputeFn, Sweep, _check_chunk_rows, chunk_bounds
from .lock import describe_holder
from .store import SweepStore

#: Chunk computations of one process run one at a time (each uses all numba threads; this
#: also keeps a Dask worker with several threads from calling the kernels concurrently).
_COMPUTE_LOCK = threading.Lock()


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


@dataclass(repr=False)
class SweepResult(Record):
    """The arrays of a finished sweep (``{output name: (n_rows, ...) array}``) and its report."""

    data: dict[str, np.ndarray]
    report: SweepReport
    sweep: Sweep | None = field(default=None, repr=False)

    def _summary_lines(self) -> list[str]:
        r = self.report
        where = f", store {r.store}" if r.store else ""
        outs = ", ".join(f"{k} {'×'.join(map(str, np.shape(v)))}" for k, v in self.data.items())
        return [
            f"{r.n_rows} rows in {r.n_chunks} chunks ({r.chunks_computed} computed, "
            f"{r.chunks_skipped} from the store{where}), {r.elapsed:.3g} s",
            f"outputs: {outs[:90] or 'none'}",
        ]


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


def _compute_chunk(
    compute: ComputeFn, config: Mapping[str, Any], start: int, stop: int, workers: int | None
):
    """One chunk, serialised with the other chunk computations of this process."""
    with _COMPUTE_LOCK:
        result = compute(config, start, stop, workers)
        return {k: np.asarray(v) for k, v in result.items()}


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
            assert memory is not None  # in memory when there is no store
            for name, a in data.items():
                memory[name][start:stop] = a
        report.chunks_computed += 1
        report.rows_computed += stop - start
        bar.update(stop - start)

    rows_done = sum(
        chunk_bounds(sweep.n_rows, rows_per, i)[1] - chunk_bounds(sweep.n_rows, rows_per, i)[0]
        for i in map(int, np.flatnonzero(done))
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
    assert data is not None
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
