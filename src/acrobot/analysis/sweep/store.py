"""The Zarr directory of a sweep: created atomically, resumed chunk by chunk, refused when it
holds another configuration (layout: :mod:`acrobot.analysis.sweep`)."""

from __future__ import annotations

import math
import os
import shutil
import uuid
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from .description import (
    ATTRS_KEY,
    BOOKKEEPING,
    DEFAULT_CHUNK_ROWS,
    DONE,
    STORE_FORMAT,
    Sweep,
    _canonical,
    _check_chunk_rows,
    chunk_bounds,
)
from .lock import StoreLock, _short


def _flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: value}


def describe_difference(
    stored: Mapping[str, Any], wanted: Mapping[str, Any], max_items: int = 4
) -> str:
    """``"key: <stored> in the store, <wanted> now; ..."`` for every leaf that differs (the
    first ``max_items``, then how many more)."""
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
    more = f"; and {len(diffs) - max_items} more" if len(diffs) > max_items else ""
    return "; ".join(diffs[:max_items]) + more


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


#: Seconds :func:`settle_zarr` waits at most for Zarr's work under way (a chunk's write to
#: a local directory takes milliseconds; the bound only keeps a hung file system from hanging
#: the close).
SETTLE_TIMEOUT = 30.0


def settle_zarr(timeout: float = SETTLE_TIMEOUT) -> bool:
    """Wait until no task is pending on Zarr's event loop (Zarr 3); True if none is left.

    Zarr 3 runs every read and write as a task on an event loop in its own I/O thread, which
    the calling thread waits for. A ``KeyboardInterrupt`` (Ctrl-C) ends that wait, not the
    task: the write goes on in the I/O thread. Without this wait the lock would be released
    while a chunk is still being written, and at the interpreter's exit asyncio reports the
    task it destroys pending ("Task was destroyed but it is pending!") after the command's
    last line. Every task left is awaited here; a second Ctrl-C ends the wait. A no-op
    without Zarr 3's loop (never started, or Zarr 2).
    """
    import asyncio
    import concurrent.futures
    import sys

    zsync = sys.modules.get("zarr.core.sync")  # imported by zarr 3 itself; never by us first
    loops = getattr(zsync, "loop", None)
    loop = loops[0] if isinstance(loops, list) and loops else None
    if not isinstance(loop, asyncio.AbstractEventLoop) or loop.is_closed():
        return True
    if not loop.is_running():
        return True  # nothing runs its tasks: none can be under way

    async def others() -> bool:
        me = asyncio.current_task()
        left = [t for t in asyncio.all_tasks() if t is not me]
        if left:
            _, pending = await asyncio.wait(left, timeout=timeout)
            return not pending
        return True

    future = asyncio.run_coroutine_threadsafe(others(), loop)
    try:
        return bool(future.result(timeout + 1.0))
    except concurrent.futures.TimeoutError:
        future.cancel()
        return False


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
            try:
                settle_zarr()  # e.g. Ctrl-C while the new store's metadata were written
            finally:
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
        # an index of several coordinates (the basin's velocity: dthp, dtha) is kept as its
        # coordinates (Zarr stores no index; the sweep's reader sets it again)
        multi = [d for d in template.dims if d in template.indexes
                 and template.indexes[d].nlevels > 1]  # fmt: skip
        if multi:
            template = template.reset_index(multi)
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
        """Wait for Zarr's writes still under way (:func:`settle_zarr`), then release the
        lock (if this store holds it)."""
        try:
            settle_zarr()
        finally:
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
