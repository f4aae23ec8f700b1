"""The runs of :mod:`acrobot.analysis.robustness`: every controller through every case, in
blocks of rows with the draws of a block only, on the perturbed-loop kernel of
:mod:`acrobot.batch.perturbed`, gathered into a :class:`~.result.RobustnessResult`."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...batch.engine import BLOCK_ROWS, BLOCK_STEPS
from ...batch.perturbed import run_perturbed
from ...criteria import ConvergenceCriterion
from ...integrate import steps
from ...kernels import controller_spec
from ...params import AcrobotParams
from ...records import Record
from ...simulate import RUNAWAY_RATE
from .cases import _STREAM, _Case, _cases, _model_plant, _pulse_rows, _rng, robustness_starts
from .config import RobustnessConfig, gravity_torque_scale
from .result import RobustnessResult

#: Bytes kept per run in a :class:`RobustnessResult` and its aggregation (the 14 ``runs``
#: columns, 8 bytes each or 1 for the flags, and the kernel outputs they are made from).
BYTES_PER_RUN = 160


@dataclass(frozen=True, repr=False)
class RobustnessSize(Record):
    """The size of a benchmark (:func:`robustness_size`).

    Attributes
    ----------
    cases : int
        Perturbation cases, the nominal one included.
    runs : int
        Cases x controllers x starts.
    steps : int
        Trajectory-steps.
    bytes : int
        An estimate of the memory of the result, ``runs * BYTES_PER_RUN`` (the working
        memory of the blocks is bounded apart from it).
    """

    cases: int
    runs: int
    steps: int
    bytes: int


def robustness_size(
    config: RobustnessConfig, params: AcrobotParams, n_controllers: int
) -> RobustnessSize:
    """What :func:`robustness_benchmark` would compute, before computing it."""
    n = steps(config.t_final, config.dt)
    cases = len(_cases(config, params, config.dt))
    runs = cases * int(n_controllers) * config.n_starts
    return RobustnessSize(cases=cases, runs=runs, steps=runs * n, bytes=runs * BYTES_PER_RUN)


def robustness_benchmark(
    params: AcrobotParams,
    controllers: Mapping[str, Any],
    config: RobustnessConfig | None = None,
    seed: int = 0,
    *,
    workers: int | None = None,
    labels: Mapping[str, str] | None = None,
    criterion: ConvergenceCriterion | None = None,
    progress: bool | None = None,
    precision: str = "exact",
) -> RobustnessResult:
    """Run every controller through every category and severity of ``config``.

    Parameters
    ----------
    params : AcrobotParams
        The nominal plant; first, as in every entry point.
    controllers : mapping name -> controller
        Built-in controllers (with a compiled twin: ``kernel_spec()``), each built on the
        nominal model ``params`` (they keep it under model mismatch).
    config : RobustnessConfig, optional
        Default ``RobustnessConfig()``; :meth:`RobustnessConfig.quick` for a smoke test.
    seed : int
        Seed of every random draw (>= 0).
    workers : int, optional
        numba threads (default all); the results do not depend on it.
    labels : mapping name -> str, optional
        Controller descriptions.
    criterion : ConvergenceCriterion, optional
        For the reported ``converged`` (not the score); default ``ConvergenceCriterion()``.
    progress : bool, optional
        tqdm bar (trajectory-steps) on stderr; default only when stderr is a terminal.
    precision : {"exact", "fast"}
        The perturbed-loop kernel (:func:`acrobot.batch.perturbed.run_perturbed`):
        ``"exact"`` (default) the scalar one, ``"fast"`` the SIMD one of
        :mod:`acrobot.batch.simd.perturbed` (every category; equal to rounding, so a run on
        the edge of being held may differ). ``info["precision"]`` and :meth:`describe`
        say which ran.

    Runs are computed in blocks of about :data:`acrobot.batch.engine.BLOCK_STEPS`
    trajectory-steps, the random draws of a block only (bounded working memory, Ctrl-C
    honoured between two blocks); the results do not depend on the blocks.

    Returns
    -------
    RobustnessResult

    Raises
    ------
    ValueError
        No controllers, a controller without a compiled twin, a bad seed, config or
        precision.
    """
    cfg, seed, names, specs = _check_arguments(controllers, params, config, seed, precision)
    crit = ConvergenceCriterion() if criterion is None else criterion
    n = steps(cfg.t_final, cfg.dt)
    starts = robustness_starts(seed, cfg.n_starts, cfg.start_deg)
    g_scale = gravity_torque_scale(params)
    cases = _cases(cfg, params, cfg.dt)
    skipped = [c for c in ("Ip", "Ia") if "model" in cfg.categories and getattr(params, c) == 0]
    t0 = time.perf_counter()
    out = _run_blocks(cases, params, specs, starts, cfg, seed, n, crit, workers, progress,
                      precision)  # fmt: skip
    elapsed = time.perf_counter() - t0
    lab = {k: (labels or {}).get(k, repr(controllers[k])) for k in names}
    return RobustnessResult(
        names=names,
        runs=_runs_table(out, cases, names, cfg, n, crit),
        starts=starts,
        params=params,
        config=cfg,
        seed=seed,
        labels=lab,
        info={
            "elapsed": elapsed,
            "gravity_torque_scale": g_scale,
            "skipped": skipped,
            "steps": len(out["k_fail"]) * n,
            "precision": precision,
        },  # fmt: skip
    )


def _check_arguments(controllers, params, config, seed, precision):
    """``robustness_benchmark``'s arguments checked: ``(config, seed, names, specs)``, the
    controllers' names in order and their compiled twins; ValueError on a bad one."""
    if precision not in ("exact", "fast"):
        raise ValueError(f"precision must be 'exact' or 'fast', got {precision!r}")
    cfg = RobustnessConfig() if config is None else config
    if not isinstance(cfg, RobustnessConfig):
        raise ValueError(f"config must be a RobustnessConfig, got {config!r}")
    if not isinstance(params, AcrobotParams):
        raise ValueError(
            f"params must be AcrobotParams, got {type(params).__name__} (the plant comes "
            "first: robustness_benchmark(params, controllers, config))"
        )
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if not isinstance(controllers, Mapping) or not controllers:
        raise ValueError("controllers must be a non-empty mapping name -> controller")
    names = list(controllers)
    specs = []
    for name in names:
        spec = controller_spec(controllers[name])
        if spec is None:
            raise ValueError(f"controller {name!r} has no compiled twin (kernel_spec)")
        specs.append(spec)
    return cfg, int(seed), names, specs


def _run_blocks(cases: list[_Case], params, specs, starts, cfg, seed, n, crit, workers,
                progress, precision) -> dict[str, np.ndarray]:  # fmt: skip
    """Every case's rows (controller-major: row ``c S + s``, case after case) through the
    perturbed kernel, in blocks of about ``BLOCK_STEPS`` trajectory-steps (Ctrl-C between two
    blocks, noise drawn per block: the working memory stays bounded whatever ``n_starts``);
    the kernel's outputs, one entry per run."""
    dt = cfg.dt
    t_final = n * dt
    S = cfg.n_starts
    nominal = params.plant_array()[None, :]
    limit = math.inf if cfg.torque_limit is None else float(cfg.torque_limit)
    g_scale = gravity_torque_scale(params)
    rows = len(specs) * S  # per case
    total = len(cases) * rows
    res = {
        "k_fail": np.empty(total, dtype=np.int64),
        "last_out": np.empty(total, dtype=np.int64),
        "max_dev": np.empty(total),
        "max_abs_torque": np.empty(total),
        "effort": np.empty(total),
    }
    block = max(1, min(BLOCK_ROWS, BLOCK_STEPS // (n + 1)))
    bar = _progress_bar(progress, total * n, "robustness")
    try:
        for ci, case in enumerate(cases):
            p_rows = nominal
            if case.category == "model":
                p_rows = _model_plant(params, case.case, case.level, g_scale).plant_array()[None]
            for j0 in range(0, rows, block):
                j1 = min(rows, j0 + block)
                c_b, s_b = np.divmod(np.arange(j0, j1), S)
                out = _run_case_block(case, p_rows, specs, starts[s_b], c_b, s_b, cfg, seed,
                                      n, dt, t_final, crit, limit, workers,
                                      precision)  # fmt: skip
                at = slice(ci * rows + j0, ci * rows + j1)
                for key, col in res.items():
                    col[at] = out[key]
                bar.update((j1 - j0) * n)
    finally:
        bar.close()
    return res


def _runs_table(out, cases: list[_Case], names, cfg, n, crit) -> dict[str, np.ndarray]:
    """:attr:`RobustnessResult.runs` from the kernel's outputs ``out`` of :func:`_run_blocks`:
    the run's case, controller and start, and its outcome (held, diverged, converged)."""
    S, C = cfg.n_starts, len(names)
    rows = C * S

    def per_case(values, dtype=None) -> np.ndarray:
        return np.repeat(np.array(values, dtype=dtype), rows)

    t = np.arange(n + 1) * cfg.dt
    k_fail, last_out, max_dev = out["k_fail"], out["last_out"], out["max_dev"]
    diverged = k_fail >= 0
    settle = t[np.clip(last_out + 1, 0, n)]
    converged = ~diverged & (last_out != n) & (t[-1] - settle >= crit.hold - 1e-12)
    return {
        "controller": np.tile(np.repeat(np.array(names, dtype=object), S), len(cases)),
        "category": per_case([c.category for c in cases], object),
        "case": per_case([c.case for c in cases], object),
        "index": per_case([c.index for c in cases]),
        "level": per_case([c.level for c in cases]),
        "value": per_case([c.value for c in cases]),
        "unit": per_case([c.unit for c in cases], object),
        "start": np.tile(np.arange(S), C * len(cases)),
        "held": ~diverged & (max_dev < math.radians(cfg.hold_deg)),
        "diverged": diverged,
        "converged": converged,
        "max_dev_deg": np.degrees(max_dev),
        "max_abs_torque": out["max_abs_torque"],
        "effort": out["effort"],
    }


def _run_case_block(case: _Case, p_rows, specs, x0s, c_idx, s_idx, cfg, seed, n, dt,
                    t_final, crit, limit, workers, precision) -> dict[str, np.ndarray]:  # fmt: skip
    """Rows ``x0s`` (controllers ``c_idx``, starts ``s_idx``) of one case: the perturbation's
    draws for those starts only (each start has its own random stream, so a block draws
    exactly what the whole case would), then the perturbed kernel."""
    kw: dict[str, Any] = {}
    starts, local = np.unique(s_idx, return_inverse=True)
    stream = _STREAM.get(case.category, 0)
    if case.category == "velocity_noise":
        kw["vnoise"] = np.stack([case.level * _rng(seed, stream, case.index, int(s))
                                 .standard_normal((n + 1, 2)) for s in starts])  # fmt: skip
        kw["v_idx"] = local
    elif case.category == "torque_noise":
        kw["tnoise"] = np.stack([case.level * _rng(seed, stream, case.index, int(s))
                                 .standard_normal(n + 1) for s in starts])  # fmt: skip
        kw["t_idx"] = local
    elif case.category == "lag":
        kw["lags"] = case.level
    elif case.category == "delay":
        kw["delays"] = int(round(case.level / dt))
    elif case.category == "pulses":
        kw["pulses"] = _pulse_rows(cfg, case, seed, starts, t_final)
        kw["q_idx"] = local
    return run_perturbed(p_rows, specs, x0s, n, dt, c_idx=c_idx, runaway=RUNAWAY_RATE,
                         ang_tol=crit.angle_tol, rate_tol=crit.rate_tol, torque_limit=limit,
                         workers=workers, precision=precision, **kw)  # fmt: skip


def _progress_bar(enabled: bool | None, total: int, label: str):
    """tqdm bar on stderr counting trajectory-steps; by default only on a terminal."""
    import sys

    from tqdm import tqdm

    show = sys.stderr.isatty() if enabled is None else bool(enabled)
    return tqdm(total=total, unit="step", unit_scale=True, desc=label, file=sys.stderr,
                disable=not show, dynamic_ncols=True, leave=False)  # fmt: skip
