"""The :class:`xarray.Dataset` of a basin sweep (:mod:`acrobot.analysis.basin`): its flat rows
laid out on the grid ``(velocity, theta_p, theta_a)``, with units, long names and the
configuration; also the layout of the sweep's Zarr store."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .sweep import Sweep

__all__ = ["basin_dataset", "STATE_NAMES"]

#: Labels of the ``state`` dimension of ``x_final`` (rad, rad, rad/s, rad/s).
STATE_NAMES = ("theta_p", "theta_a", "dtheta_p", "dtheta_a")

_VARIABLE_ATTRS = {
    "converged": {"long_name": "converged to upright (criterion in the dataset attrs)"},
    "settle_time": {"units": "s", "long_name": "settle time (NaN if not converged)"},
    "max_abs_torque": {"units": "N m", "long_name": "largest |elbow torque| applied"},
    "x_final": {"units": "rad, rad/s", "long_name": "state at t_final (first bad state)"},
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
    opened with ``xarray.open_zarr(path)``, is this Dataset.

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
        Dimensions ``(velocity, theta_p, theta_a)`` (+ ``state`` for ``x_final``);
        coordinates ``theta_p``, ``theta_a`` [deg], ``dthp``, ``dtha`` [rad/s] along
        ``velocity``, ``state``; attributes: the configuration as JSON values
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
        variables[o.name] = (dims + o.dims, values, dict(_VARIABLE_ATTRS[o.name]))
    coords = {
        "theta_p": ("theta_p", thp, {"units": "deg", "long_name": "initial θp (from upright)"}),
        "theta_a": ("theta_a", tha, {"units": "deg", "long_name": "initial θa (relative)"}),
        "velocity": ("velocity", np.arange(shape[0]), {"long_name": "initial-velocity slice"}),
        "dthp": ("velocity", vel[:, 0], {"units": "rad/s", "long_name": "initial θ̇p"}),
        "dtha": ("velocity", vel[:, 1], {"units": "rad/s", "long_name": "initial θ̇a"}),
        "state": ("state", list(STATE_NAMES)),
    }
    converged = np.asarray(data["converged"], dtype=bool).reshape(shape)
    attrs = {k: v for k, v in cfg.items() if k != "kind"}
    attrs.update(title="basin of attraction", config_sha256=sweep.config_hash)
    if not summary:
        return xr.Dataset(variables, coords=coords, attrs=attrs)
    attrs.update(
        converged_fraction=float(converged.mean()),
        converged_fraction_by_velocity=[float(f) for f in converged.mean(axis=(1, 2))],
        helicopter_fraction=float(np.mean(data["helicopter"])),
        diverged_count=int(np.sum(data["diverged"])),
    )
    return xr.Dataset(variables, coords=coords, attrs=attrs)
