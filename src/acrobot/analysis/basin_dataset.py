"""The :class:`xarray.Dataset` of a basin sweep (:mod:`acrobot.analysis.basin`): its flat rows
laid out on the grid ``(velocity, theta_p, theta_a)``, with units, long names and the
configuration; also the layout of the sweep's Zarr store, read back by :func:`open_basin`.

Names: the coordinates are the initial state of a cell, ``theta_p``, ``theta_a`` [deg] and,
along ``velocity``, the slice's rates ``dthp``, ``dtha`` [rad/s] (the levels of a
:class:`pandas.MultiIndex` ``velocity``: ``ds.sel(dthp=1.0, dtha=0.0)`` selects a slice by
value); ``x_final`` has its own dimension ``component``, labelled :data:`COMPONENTS`
(``angle_p``, ``angle_a`` [rad, unwrapped], ``rate_p``, ``rate_a`` [rad/s]: other names than
the coordinates', whose units differ) with their units in the coordinate
``component_units``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .sweep import Sweep

__all__ = ["basin_dataset", "open_basin", "COMPONENTS", "COMPONENT_UNITS", "VELOCITY_LEVELS"]

#: Labels of the ``component`` dimension of ``x_final``: the final state's angles θp, θa
#: (unwrapped) and rates θ̇p, θ̇a, named apart from the coordinates ``theta_p``, ``theta_a``
#: (the initial angles, in degrees) and ``dthp``, ``dtha`` (the initial rates).
COMPONENTS = ("angle_p", "angle_a", "rate_p", "rate_a")
#: The units of :data:`COMPONENTS` (the coordinate ``component_units``).
COMPONENT_UNITS = ("rad", "rad", "rad/s", "rad/s")
#: The levels of the ``velocity`` index: a slice's initial rates θ̇p, θ̇a [rad/s].
VELOCITY_LEVELS = ("dthp", "dtha")

_VARIABLE_ATTRS = {
    "converged": {"long_name": "converged to upright (criterion in the dataset attrs)"},
    "settle_time": {"units": "s", "long_name": "settle time (NaN if not converged)"},
    "max_abs_torque": {"units": "N m", "long_name": "largest |elbow torque| applied"},
    "x_final": {
        "long_name": "state at t_final (the first bad state if diverged), angles unwrapped; "
        "units by component (component_units)"
    },
    "diverged": {"long_name": "state non-finite or a joint rate above RUNAWAY_RATE"},
    "t_diverged": {"units": "s", "long_name": "time of divergence (NaN if none)"},
    "helicopter": {"long_name": "unwrapped elbow angle swept more than 2 pi"},
    "theta_a_range": {"units": "rad", "long_name": "max theta_a - min theta_a (unwrapped)"},
    "t_stopped": {
        "units": "s",
        "long_name": "time the row stopped early, inside the "
        "certified region (NaN: ran to t_final or diverged); x_final is its state "
        "there",
    },
}


def basin_dataset(sweep: Sweep, data: Mapping[str, np.ndarray] | None):
    """The :class:`xarray.Dataset` of a finished basin sweep (flat rows -> grid).

    Also the layout of the sweep's Zarr store (:mod:`acrobot.analysis.sweep`): the store,
    opened with :func:`open_basin`, is this Dataset (``xarray.open_zarr(path)`` alone gives
    it with ``dthp``, ``dtha`` as plain coordinates: Zarr keeps no index).

    Parameters
    ----------
    sweep : Sweep
        From :func:`~acrobot.analysis.basin.basin_sweep`.
    data : mapping or None
        ``SweepResult.data``: every output, shape ``(n_rows, ...)``; ``None``: the layout
        only (every value the output's fill value, no summary attributes).

    Returns
    -------
    xarray.Dataset
        Dimensions ``(velocity, theta_p, theta_a)`` (+ ``component`` for ``x_final``);
        coordinates ``theta_p``, ``theta_a`` [deg] (the initial angles), ``velocity`` (a
        :class:`pandas.MultiIndex` of ``dthp``, ``dtha`` [rad/s], the initial rates:
        ``ds.sel(dthp=..., dtha=...)``), ``component`` (:data:`COMPONENTS`) and
        ``component_units`` (:data:`COMPONENT_UNITS`); attributes: the configuration as JSON
        values
        (``params``, ``controller``, ``criterion``, ``t_final``, ``dt``, ``grid``, ...),
        ``config_sha256``, ``converged_fraction`` (overall) and
        ``converged_fraction_by_velocity``, ``helicopter_fraction``, ``diverged_count``
        (these four only with ``data``).
    """
    import xarray as xr

    if data is None:
        data = {o.name: np.full((sweep.n_rows, *o.shape), o.fill, dtype=o.dtype)
                for o in sweep.outputs}  # fmt: skip
        summary = False
    else:
        summary = True

    cfg = sweep.config
    grid = cfg["grid"]
    thp = np.array(grid["theta_p_deg"]["values"])
    tha = np.array(grid["theta_a_deg"]["values"])
    vel = np.array(grid["velocities"], dtype=np.float64)
    shape = (vel.shape[0], thp.size, tha.size)
    dims = ("velocity", "theta_p", "theta_a")
    variables = {}
    for o in sweep.outputs:
        values = np.asarray(data[o.name]).reshape(shape + o.shape)
        own = ("component",) if o.name == "x_final" else o.dims  # the rows call it "state"
        variables[o.name] = (dims + own, values, dict(_VARIABLE_ATTRS[o.name]))
    coords = {
        "theta_p": ("theta_p", thp, {"units": "deg", "long_name": "initial θp (from upright)"}),
        "theta_a": ("theta_a", tha, {"units": "deg", "long_name": "initial θa (relative)"}),
        "dthp": ("velocity", vel[:, 0], {"units": "rad/s", "long_name": "initial θ̇p"}),
        "dtha": ("velocity", vel[:, 1], {"units": "rad/s", "long_name": "initial θ̇a"}),
        "component": ("component", list(COMPONENTS), {"long_name": "component of x_final"}),
        "component_units": ("component", list(COMPONENT_UNITS)),
    }
    converged = np.asarray(data["converged"], dtype=bool).reshape(shape)
    attrs = {k: v for k, v in cfg.items() if k != "kind"}
    attrs.update(title="basin of attraction", config_sha256=sweep.config_hash)
    if not summary:
        return _indexed(xr.Dataset(variables, coords=coords, attrs=attrs))
    attrs.update(
        converged_fraction=float(converged.mean()),
        converged_fraction_by_velocity=[float(f) for f in converged.mean(axis=(1, 2))],
        helicopter_fraction=float(np.mean(data["helicopter"])),
        diverged_count=int(np.sum(data["diverged"])),
    )
    return _indexed(xr.Dataset(variables, coords=coords, attrs=attrs))


def _indexed(ds):
    """``ds`` with the slices' rates as the ``velocity`` index (selectable by value)."""
    return ds.set_index(velocity=list(VELOCITY_LEVELS))


def open_basin(path, **kwargs):
    """The basin Dataset of a Zarr store (``acrobot basin --store``, ``basin_map(store=)``).

    ``xarray.open_zarr(path, **kwargs)`` with the ``velocity`` index set again from its levels
    ``dthp``, ``dtha`` (Zarr stores no index: ``open_zarr`` alone gives them as plain
    coordinates along ``velocity``; ``ds.set_index(velocity=["dthp", "dtha"])`` is the same
    without this package). A finished store read so is the Dataset ``basin_map`` returns.
    A store written before ``x_final`` had its ``component`` dimension (a ``state``
    dimension labelled like the coordinates, an integer ``velocity`` coordinate) is read in
    today's layout; its rows are the same.

    Parameters
    ----------
    path : path-like
        The store's directory.
    **kwargs
        Passed to :func:`xarray.open_zarr`.

    Returns
    -------
    xarray.Dataset
        Lazy (Dask arrays) like ``open_zarr``'s; ``.load()`` reads it.
    """
    import xarray as xr

    ds = xr.open_zarr(path, **kwargs)
    if "state" in ds.dims and "x_final" in ds:  # the layout before the component dimension
        x = ds["x_final"].drop_vars("state", errors="ignore").rename(state="component")
        x.attrs = dict(_VARIABLE_ATTRS["x_final"])
        ds = ds.drop_vars(["x_final", "state"], errors="ignore").assign(x_final=x)
        ds = ds.assign_coords(
            component=("component", list(COMPONENTS), {"long_name": "component of x_final"}),
            component_units=("component", list(COMPONENT_UNITS)),
        )
    if "velocity" in ds.coords:  # the integer slice index of that layout
        ds = ds.drop_vars("velocity")
    return _indexed(ds)
