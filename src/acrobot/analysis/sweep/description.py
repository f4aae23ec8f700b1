"""What a sweep is: its rows, outputs and configuration (hashed), its chunks, and the names
of the store layout (:mod:`acrobot.analysis.sweep`)."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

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

ComputeFn = Callable[[Mapping[str, Any], int, int, "int | None"], Mapping[str, np.ndarray]]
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
