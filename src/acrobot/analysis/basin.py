"""Basin of attraction: which initial states a controller brings to upright, on a grid.

:func:`basin_map` runs the closed loop (:func:`acrobot.batch.simulate_many`: RK4, torque held
over each step) from every point of a grid of initial angles ``θp × θa`` [deg] (an axis
``(lo, hi, n)`` with both ends included, or the whole turn by name,
:func:`acrobot.grids.torus`; the package's one grid convention, :mod:`acrobot.grids`), for
one or more initial-velocity slices ``rates`` ``(θ̇p, θ̇a)`` [rad/s], and returns an
:class:`xarray.Dataset` with dimensions ``(velocity, theta_p, theta_a)``: ``converged`` (the
:class:`~acrobot.criteria.ConvergenceCriterion`), ``settle_time``, ``max_abs_torque``,
``x_final`` (the final state, with its own dimension ``component``: ``angle_p``, ``angle_a``
[rad, unwrapped], ``rate_p``, ``rate_a`` [rad/s], units in the coordinate
``component_units``), ``diverged``, ``t_diverged``, ``helicopter`` (the elbow travelled more
than 2π) and ``theta_a_range``. Its coordinates are the initial state: ``theta_p``,
``theta_a`` [deg] and the slices' rates ``dthp``, ``dtha`` [rad/s], the levels of the
``velocity`` index (``ds.sel(dthp=1.0, dtha=0.0)`` is a slice). Its attributes hold the full
configuration as JSON values and the converged fraction.

The grid is a :class:`~acrobot.analysis.sweep.Sweep` (:func:`basin_sweep`): rows ordered
``(velocity, theta_p, theta_a)`` (θa fastest), computed in chunks, optionally kept in a
resumable Zarr store and run on a Dask cluster (see :mod:`acrobot.analysis.sweep`; every way
gives the same bits). The store is written in the layout of
:func:`~acrobot.analysis.basin_dataset.basin_dataset`: opened with
:func:`~acrobot.analysis.basin_dataset.open_basin` it is the Dataset ``basin_map`` returns
(``xarray.open_zarr(path)`` alone gives ``dthp``, ``dtha`` as plain coordinates: Zarr keeps
no index; ``.set_index(velocity=["dthp", "dtha"])`` makes them the index again).
The chunk computation :func:`basin_rows` rebuilds the plant and the
controller's compiled description (``kernel_spec``) from the configuration alone, so any
controller the batch engine compiles works: :class:`~acrobot.controllers.ComSip` (both
variants), :class:`~acrobot.controllers.LQR`, a :class:`~acrobot.controllers.Saturated` of
either, a user's :class:`~acrobot.controllers.Compiled` (stored by its ``module:function``
name, its data and the digest of its source file; imported again by the chunk task), or
``None`` (the passive plant).
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .. import __version__
from ..controllers import LQR, Compiled, ComSip, KernelSpec, Saturated
from ..controllers.base import KIND_NAMES, Controller
from ..controllers.compiled import KIND_COMPILED, ControllerError, resolve
from ..criteria import ConvergenceCriterion
from ..grids import Torus, axis_record, torus
from ..integrate import steps
from ..params import AcrobotParams
from .basin_dataset import COMPONENT_UNITS, COMPONENTS, basin_dataset, open_basin
from .sweep import DEFAULT_CHUNK_ROWS, Output, Sweep, SweepResult, run_sweep

__all__ = [
    "basin_map",
    "basin_sweep",
    "basin_dataset",
    "open_basin",
    "basin_rows",
    "controller_config",
    "engine_digest",
    "COMPONENTS",
    "COMPONENT_UNITS",
    "DEFAULT_CHUNK_ROWS",
]

#: The arrays of one basin row (a flat store: one entry per grid point). The trailing
#: dimension of a row's ``x_final`` is described as ``state`` here (the row description is
#: part of every basin store's configuration hash, and so of the report's store names:
#: kept, so that the stores written before resume); the Dataset and the store name it
#: ``component`` (:func:`~acrobot.analysis.basin_dataset.basin_dataset`).
OUTPUTS = (
    Output("converged", "bool"),
    Output("settle_time", "float64"),
    Output("max_abs_torque", "float64"),
    Output("x_final", "float64", (4,), ("state",)),
    Output("diverged", "bool"),
    Output("t_diverged", "float64"),
    Output("helicopter", "bool"),
    Output("theta_a_range", "float64"),
)

#: The default axis of both angles: the whole turn at 37 points (10° apart), 180° excluded.
DEFAULT_AXIS = torus(37)

#: The extra array of an early-stopped basin (``stop=True``).
T_STOPPED = Output("t_stopped", "float64")


def sweep_outputs(config: Mapping[str, Any]) -> tuple[Output, ...]:
    """The arrays of a basin's rows: :data:`OUTPUTS`, and ``t_stopped`` if it stops early."""
    return OUTPUTS + ((T_STOPPED,) if "stop" in config else ())


# ------------------------------------------------------------------------ configuration
#: Modules whose source decides a basin row's bits (model, controllers, engine, criterion):
#: every module defining a compiled function the kernels reach, the kind table's torques
#: and the built-in families' compiled functions (the MPC's planner) included
#: (``tests/test_engine_digest.py`` derives them from the code).
_ENGINE_MODULES = (
    "acrobot._jit",
    "acrobot.params",
    "acrobot.dynamics",
    "acrobot.com",
    "acrobot.controllers.base",
    "acrobot.controllers._quad",
    "acrobot.controllers.com_sip",
    "acrobot.controllers.lqr",
    "acrobot.controllers.spong",
    "acrobot.controllers.pfl",
    "acrobot.controllers.switching",
    "acrobot.controllers.energy",
    "acrobot.controllers.compiled",
    "acrobot.controllers.mpc",
    "acrobot.controllers.mpc_ilqr",
    "acrobot.controllers.planning",
    "acrobot.derivatives",
    "acrobot.criteria",
    "acrobot.integrate",
    "acrobot.kernels",
    "acrobot.simulate",
    "acrobot.batch.engine",
)
#: Modules that decide a row's bits besides :data:`_ENGINE_MODULES` with
#: ``precision="fast"`` (the SIMD kernels, their trigonometry and the perturbed kernel's
#: pulses).
_FAST_MODULES = ("acrobot.batch._fastmath", "acrobot.batch.simd", "acrobot.batch.pulses")


@functools.cache
def engine_digest(precision: str = "exact") -> str:
    """SHA-256 of the sources that decide a basin row's result (:data:`_ENGINE_MODULES`,
    and with ``precision="fast"`` also :data:`_FAST_MODULES`).

    Part of a basin's configuration: a store computed by other equations is refused, and a
    Dask worker whose sources differ from the driver's refuses the task. Any edit of those
    files (a comment too) changes it; a package (``acrobot.kernels``, ``acrobot.batch.simd``)
    counts with every module in it. Computed once per process (for the code it loaded).
    """
    import hashlib
    import importlib
    from pathlib import Path

    if precision not in ("exact", "fast"):
        raise ValueError(f"precision must be 'exact' or 'fast', got {precision!r}")
    h = hashlib.sha256()
    for name in _ENGINE_MODULES + (_FAST_MODULES if precision == "fast" else ()):
        mod = importlib.import_module(name)
        path = Path(str(mod.__file__))
        files = sorted(path.parent.glob("*.py")) if hasattr(mod, "__path__") else [path]
        for path in files:
            h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


def _limit(value: float) -> float | None:
    return None if math.isinf(value) else float(value)


def controller_config(controller: Controller | None) -> Mapping[str, Any]:
    """JSON description of a controller the batch engine compiles.

    Returns
    -------
    mapping
        ``name``, ``description`` (one line), the controller's own fields (``gains``,
        ``variant``, ... for ComSip; ``K``, ``Q``, ``R`` for LQR; ``limit`` and ``inner`` for
        Saturated), and ``kernel_spec`` = ``{"kind", "kind_name", "data", "limit"}`` (limit
        ``None`` for none), which is what :func:`basin_rows` runs.

    Raises
    ------
    ValueError
        The controller has no ``kernel_spec`` of a kind the engine knows.
    """
    from ..batch import controller_spec

    spec = controller_spec(controller)
    if spec is None:
        raise ValueError(
            f"basin maps need a controller the batch engine compiles, got "
            f"{type(controller).__name__}: any registered family (acrobot.controllers."
            "make_controller: comsip, lqr, spong, ...), Saturated of one, None, or your own "
            "numba function as Compiled(fn, data) (acrobot.controllers.compiled); a plain "
            "Python callable runs through compare_grid(...) or simulate_many(...), which "
            "accept it (slower, no store)"
        )
    kind, data, limit = spec.kind, spec.data, spec.torque_limit
    desc = _describe(controller)
    user = getattr(spec, "controller", None)  # a user's function: rebuilt from its name
    desc["kernel_spec"] = {
        "kind": int(kind),
        "kind_name": "passive" if controller is None else KIND_NAMES.get(int(kind), str(kind)),
        "data": [float(v) for v in (data if user is None else user.data)],
        "limit": _limit(limit),  # the stored key (the stores' hashes hold): KernelSpec.torque_limit
    }
    if user is not None:
        desc["kernel_spec"].update(
            function=user.reference, name=user.name, source_sha256=user.source_digest()
        )
    if spec.state0.size:  # a stateful controller (absent for the stateless: old configs hold)
        desc["kernel_spec"]["state0"] = [float(v) for v in spec.state0]
    if spec.period != 1:
        desc["kernel_spec"]["period"] = int(spec.period)
    return desc


def _user_controller(spec: Mapping[str, Any]) -> Compiled:
    """The :class:`Compiled` of a stored ``kernel_spec`` (imported by its reference), refused
    if its source file differs from the one the sweep was configured with."""
    user = Compiled(resolve(spec["function"]), spec["data"], name=spec["name"],
                    state0=spec.get("state0", ()), period=spec.get("period", 1))  # fmt: skip
    if user.source_digest() != spec["source_sha256"]:
        raise ControllerError(
            f"controller {spec['name']!r}: the source of {spec['function']} differs from the "
            "one the sweep was configured with (source_sha256)"
        )
    return user


def _describe(controller: Any) -> dict[str, Any]:
    if controller is None:
        return {"name": "passive", "description": "passive plant (no torque)"}
    if isinstance(controller, ComSip):
        g = ", ".join(f"{v:g}" for v in controller.gains)
        return {
            "name": "comsip",
            "description": f"comsip ({controller.variant}, gains Kpθ,Kdθ,Kpr,Kdr = {g})",
            "gains": list(controller.gains),
            "variant": controller.variant,
            "theta_des": controller.theta_des,
            "r_des": controller.r_des,
            "params": controller.params.to_dict(),
        }
    if isinstance(controller, LQR):
        k = ", ".join(f"{v:.4g}" for v in controller.K)
        q = controller.Q
        r = controller.R
        return {
            "name": "lqr",
            "description": f"lqr (K = {k})",
            "K": [float(v) for v in controller.K],
            "Q": None if q is None else np.asarray(q, dtype=float).tolist(),
            "R": None if r is None else np.asarray(r, dtype=float).tolist(),
            "params": controller.params.to_dict(),
        }
    if isinstance(controller, Compiled):
        return {
            "name": controller.name,
            "description": f"{controller.name} (user function {controller.reference})",
            "function": controller.reference,
            "data": [float(v) for v in controller.data],
        }
    if isinstance(controller, Saturated):
        inner = _describe(controller.inner)
        return {
            "name": "saturated",
            "description": f"{inner['description']}, |τa| <= {controller.torque_limit:g} N m",
            # the stored configuration keeps its key `limit` (the stores' hashes hold)
            "limit": _limit(controller.torque_limit),
            "inner": inner,
        }
    from ..controllers.registry import describe_controller

    return {"name": type(controller).__name__, "description": describe_controller(controller)}


def _rates(value: Any) -> list[list[float]]:
    try:
        v = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"rates must be (dthp, dtha) pairs [rad/s], got {value!r}") from None
    if v.ndim == 1 and v.size == 2:
        v = v[None, :]
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 1:
        raise ValueError(
            f"rates must be a non-empty list of (dthp, dtha) pairs [rad/s], got {value!r}"
        )
    if not np.all(np.isfinite(v)):
        raise ValueError("rates must be finite")
    return v.tolist()


def basin_sweep(
    params: AcrobotParams,
    controller: Controller | None,
    *,
    thp_deg: Torus | tuple[float, float, int] = DEFAULT_AXIS,
    tha_deg: Torus | tuple[float, float, int] = DEFAULT_AXIS,
    rates: Sequence[Sequence[float]] = ((0.0, 0.0),),
    t_final: float = 30.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    precision: str = "exact",
    stop: bool = False,
) -> Sweep:
    """The :class:`~acrobot.analysis.sweep.Sweep` of a basin map (arguments: :func:`basin_map`).

    ``stop=True`` (with ``precision="fast"``): rows that enter the certified region of the
    controller's catch LQR stop there (:func:`acrobot.analysis.roa.box_stop_certificate`,
    checked once here under the controller's own torque limit): the same outcomes and
    settle times, fewer steps; the configuration holds the certificate (its level, gain and
    ``S``) and the rows an extra ``t_stopped``.

    The configuration (and so the store's hash) holds ``"precision": "fast"`` for the SIMD
    kernel, and no such key for the exact one (the stores written before the key existed
    stay valid), so that a store of one kernel is never resumed or served as the other.

    Raises
    ------
    ValueError
        Empty or reversed grid, bad rates, non-positive ``t_final`` or ``dt``, a
        controller the engine does not compile, an unknown ``precision``.
    """
    if precision not in ("exact", "fast"):
        raise ValueError(f"precision must be 'exact' or 'fast', got {precision!r}")
    if not isinstance(params, AcrobotParams):
        raise ValueError(f"params must be AcrobotParams, got {type(params).__name__}")
    crit = ConvergenceCriterion() if criterion is None else criterion
    if not isinstance(crit, ConvergenceCriterion):
        raise ValueError(f"criterion must be a ConvergenceCriterion, got {criterion!r}")
    t_final, dt = float(t_final), float(dt)
    if not (math.isfinite(t_final) and t_final > 0 and math.isfinite(dt) and dt > 0):
        raise ValueError(f"t_final and dt must be positive, got {t_final}, {dt}")
    n_steps = steps(t_final, dt)
    if n_steps < 1:
        raise ValueError(f"t_final = {t_final} is shorter than one step dt = {dt}")
    axes = {"theta_p_deg": axis_record(thp_deg, "thp_deg"),
            "theta_a_deg": axis_record(tha_deg, "tha_deg")}  # fmt: skip
    vel = _rates(rates)
    config = {
        "kind": "basin_map",
        "params": params.to_dict(),
        "controller": controller_config(controller),
        "criterion": {
            "angle_tol_deg": crit.angle_tol_deg,
            "rate_tol": crit.rate_tol,
            "hold": crit.hold,
            "description": crit.describe(),
        },
        "t_final": t_final,
        "dt": dt,
        "n_steps": n_steps,
        "grid": {**axes, "velocities": vel, "order": ["velocity", "theta_p", "theta_a"]},
        "acrobot_version": __version__,
        "engine_sha256": engine_digest(precision),
    }
    if precision != "exact":  # the SIMD kernel: its own stores (docstring)
        config["precision"] = precision
    if stop:
        config["stop"] = _stop_config(params, controller, config, crit, precision)
    n_rows = len(vel) * axes["theta_p_deg"]["n"] * axes["theta_a_deg"]["n"]
    return Sweep(config=config, n_rows=n_rows, outputs=sweep_outputs(config), compute=basin_rows,
                 label="basin", dataset=basin_dataset)  # fmt: skip


def _stop_config(params, controller, config, crit, precision) -> dict[str, Any]:
    """The early-stop certificate of a basin as configuration values (``stop=True``)."""
    from .roa import box_stop_certificate

    if precision != "fast":
        raise ValueError("early stopping runs on the SIMD kernel: it needs precision='fast'")
    limit = config["controller"]["kernel_spec"]["limit"]
    cert = box_stop_certificate(params, controller, limit, config["dt"], crit)
    if cert is None:
        raise ValueError("early stopping needs a controller with an LQR catch (lqr, "
                         "comsip_then_lqr, spong, energy_lqr) whose level checks out")  # fmt: skip
    k = cert.catch.kernel_spec().data  # type: ignore[attr-defined]  # a built-in catch
    return {"rho": cert.rho, "K": [float(v) for v in k], "S": cert.S.ravel().tolist(),
            "torque_limit": limit}  # fmt: skip


# ------------------------------------------------------------------------ the chunk task
class _KernelController:
    """A controller known only by its compiled description (what the engine runs)."""

    def __init__(self, kind: int, data: Sequence[float], limit: float | None,
                 state0: Sequence[float] = (), period: int = 1) -> None:  # fmt: skip
        self._spec = KernelSpec(
            kind=int(kind),
            data=np.array(data, dtype=np.float64),
            torque_limit=math.inf if limit is None else float(limit),
            state0=np.array(state0, dtype=np.float64),
            period=int(period),
        )

    def kernel_spec(self) -> KernelSpec:
        return self._spec

    def __call__(self, t: float, x: np.ndarray) -> float:  # pragma: no cover - never called
        raise TypeError("a kernel-only controller runs in the batch engine only")


def basin_rows(
    config: Mapping[str, Any], start: int, stop: int, workers: int | None = None
) -> Mapping[str, np.ndarray]:
    """Rows ``start:stop`` of the basin described by ``config`` (the Dask/chunk task).

    A pure function of its arguments: the plant, the controller's kernel data, the grid
    values and the criterion are all read from ``config``, so every process computes the same
    bits. Raises ``ValueError`` if this process's engine sources differ from the config's.

    Returns
    -------
    mapping
        Arrays of :data:`OUTPUTS` by name, each of length ``stop - start``.
    """
    from ..batch import simulate_many

    precision = config.get("precision", "exact")
    if config.get("engine_sha256") != engine_digest(precision):
        raise ValueError(
            "this process runs other acrobot model/engine sources than the sweep was "
            "configured with (engine_sha256 differs): install the same version everywhere"
        )
    grid = config["grid"]
    thp = np.radians(np.array(grid["theta_p_deg"]["values"], dtype=np.float64))
    tha = np.radians(np.array(grid["theta_a_deg"]["values"], dtype=np.float64))
    vel = np.array(grid["velocities"], dtype=np.float64)
    rows = np.arange(start, stop)
    iv, ip, ia = np.unravel_index(rows, (vel.shape[0], thp.size, tha.size))
    x0s = np.column_stack([thp[ip], tha[ia], vel[iv, 0], vel[iv, 1]])
    spec = config["controller"]["kernel_spec"]
    ctrl: Controller | None
    if spec["kind"] == KIND_COMPILED:
        user = _user_controller(spec)
        ctrl = user if spec["limit"] is None else Saturated(user, spec["limit"])
    else:
        ctrl = None if spec["kind"] == 0 else _KernelController(
            spec["kind"], spec["data"], spec["limit"], spec.get("state0", ()),
            spec.get("period", 1))  # fmt: skip
    crit = config["criterion"]
    res = simulate_many(
        AcrobotParams(**config["params"]),
        ctrl,
        x0s,
        config["t_final"],
        dt=config["dt"],
        criterion=ConvergenceCriterion(crit["angle_tol_deg"], crit["rate_tol"], crit["hold"]),
        workers=workers,
        precision=precision,
        stop=_certificate(config),
    )
    out = {o.name: getattr(res, o.name) for o in OUTPUTS}
    if "stop" in config:
        out["t_stopped"] = res.info["t_stopped"]
    return out


def _certificate(config: Mapping[str, Any]):
    """The :class:`~acrobot.batch.StopCertificate` of ``config["stop"]``, or None."""
    st = config.get("stop")
    if st is None:
        return None
    from ..batch import StopCertificate

    catch = _KernelController(2, st["K"], None)
    return StopCertificate(AcrobotParams(**config["params"]), catch,
                           np.array(st["S"], dtype=np.float64).reshape(4, 4), st["rho"],
                           st["torque_limit"])  # fmt: skip


def basin_map(
    params: AcrobotParams,
    controller: Controller | None,
    *,
    thp_deg: Torus | tuple[float, float, int] = DEFAULT_AXIS,
    tha_deg: Torus | tuple[float, float, int] = DEFAULT_AXIS,
    rates: Sequence[Sequence[float]] = ((0.0, 0.0),),
    t_final: float = 30.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    store: str | os.PathLike | None = None,
    chunk_rows: int | None = None,
    scheduler: Any = None,
    progress: bool | None = None,
    workers: int | None = None,
    lock_timeout: float | None = 0.0,
    precision: str = "exact",
    stop: bool = False,
):
    """Basin of attraction of ``controller`` on a grid of initial angles.

    Parameters
    ----------
    params : AcrobotParams
        The plant.
    controller : Controller or None
        Any controller with a ``kernel_spec()`` the batch engine compiles: a registered
        family, a ``Saturated`` of one, ``Compiled(fn, data)``; a plain Python callable is
        refused (run it through ``compare_grid`` or ``simulate_many``).
    thp_deg, tha_deg : (lo, hi, n) or Torus
        Initial θp and θa [deg]: ``n`` points over ``[lo, hi]``, both ends included (the
        package's grid convention, :mod:`acrobot.grids`), or a :class:`~acrobot.grids.Torus`;
        default :data:`DEFAULT_AXIS` = ``torus(37)``, the whole turn at 37 points
        ``−180° + 360° k/37`` (the duplicate end 180° excluded).
    rates : sequence of (dthp, dtha)
        Initial-velocity slices (θ̇p, θ̇a) [rad/s]; default one slice at rest.
    t_final, dt : float
        Duration and RK4 step [s].
    criterion : ConvergenceCriterion, optional
        Default ``ConvergenceCriterion()``.
    store : path-like, optional
        Zarr directory keeping finished chunks; a rerun with the same arguments resumes it.
    chunk_rows : int, optional
        Grid points per chunk (default :data:`DEFAULT_CHUNK_ROWS`, or the store's).
    scheduler : str or distributed.Client, optional
        Dask scheduler address (``tcp://HOST:8786``); default: run here on numba's threads.
    progress : bool, optional
        tqdm bar on stderr; default only when stderr is a terminal.
    workers : int, optional
        numba threads of a local run (default all).
    lock_timeout : float or None
        Seconds to wait while another process writes ``store`` (0: refuse at once; ``None``:
        until it is done); see :func:`~acrobot.analysis.sweep.run_sweep`.
    precision : {"exact", "fast"}
        The batch kernel (:func:`acrobot.batch.simulate_many`): ``"exact"`` (default) or
        ``"fast"``, the SIMD one (equal to rounding; a chaotic row's outcome may differ).
        Part of the configuration: the dataset's ``precision`` attribute (absent: exact).
    stop : bool
        Early stopping inside the certified region of the controller's catch LQR (with
        ``precision="fast"``; :func:`basin_sweep`): a ``t_stopped`` variable, and ``x_final``
        is a stopped row's state where it stopped.

    Returns
    -------
    xarray.Dataset
        See :func:`~acrobot.analysis.basin_dataset.basin_dataset`: the coordinates are the
        initial state (``theta_p``, ``theta_a`` [deg]; ``dthp``, ``dtha`` [rad/s], the levels
        of the ``velocity`` index: ``ds.sel(dthp=..., dtha=...)``), ``x_final`` the final
        one along ``component`` (``angle_p``, ``angle_a`` [rad], ``rate_p``, ``rate_a``
        [rad/s]). The same, bit for bit, however it was run; a ``store`` read back with
        :func:`~acrobot.analysis.basin_dataset.open_basin` is this Dataset.

    Raises
    ------
    ValueError
        Bad grid or arguments, a store of another configuration, an unreachable scheduler.
    acrobot.analysis.sweep.SweepInterrupted
        Ctrl-C (finished chunks stay in the store).
    """
    sweep = basin_sweep(params, controller, thp_deg=thp_deg, tha_deg=tha_deg, rates=rates,
                        t_final=t_final, dt=dt, criterion=criterion, precision=precision,
                        stop=stop)  # fmt: skip
    result = run_basin(sweep, store=store, chunk_rows=chunk_rows, scheduler=scheduler,
                       progress=progress, workers=workers, lock_timeout=lock_timeout)  # fmt: skip
    return basin_dataset(sweep, result.data)


def run_basin(
    sweep: Sweep,
    *,
    store: str | os.PathLike | None = None,
    chunk_rows: int | None = None,
    scheduler: Any = None,
    progress: bool | None = None,
    workers: int | None = None,
    lock_timeout: float | None = 0.0,
) -> SweepResult:
    """:func:`~acrobot.analysis.sweep.run_sweep` of a basin sweep, ``workers`` checked first."""
    if workers is not None:
        import numba

        top = numba.config.NUMBA_NUM_THREADS
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)):
            raise ValueError(f"workers must be an integer, got {workers!r}")
        if not 1 <= workers <= top:
            raise ValueError(f"workers must be between 1 and {top}, got {workers}")
        if scheduler is not None:
            raise ValueError("workers applies to local runs; Dask workers use their own threads")
    return run_sweep(
        sweep,
        store=store,
        chunk_rows=chunk_rows,
        scheduler=scheduler,
        workers=workers,
        progress=progress,
        lock_timeout=lock_timeout,
    )
