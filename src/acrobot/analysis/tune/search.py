"""The searches: :func:`tune_design` (any family, TPE or CMA-ES, the graded objective) and
:func:`tune_gains` (the CoM-SIP gain search of the reproduction)."""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ...controllers import VARIANTS
from ...controllers import registry as _registry
from ...criteria import ConvergenceCriterion
from ...integrate import steps
from ...params import AcrobotParams
from .objective import GAIN_NAMES, PAPER_GAINS, _range
from .result import TuneResult
from .storage import HEARTBEAT_S, _positive_int
from .study import (
    _SCHEME,
    _SCHEME_GRADED,
    CMAES_SIGMA0,
    N_STARTUP,
    OBJECTIVES,
    SAMPLERS,
    _check_ranges,
    _search,
)

if TYPE_CHECKING:  # pragma: no cover
    import optuna


def tune_design(
    family: str,
    params: AcrobotParams,
    x0s: np.ndarray,
    budget: int | None,
    seed: int = 0,
    *,
    trials: int | None = None,
    sampler: str = "tpe",
    torque_limit: float | None = None,
    options: Mapping[str, str] | None = None,
    search: Sequence[str] | None = None,
    ranges: Mapping[str, Sequence[float]] | None = None,
    fixed: Mapping[str, float] | None = None,
    reference: Mapping[str, float] | None | bool = True,
    objective: str = "graded",
    t_final: float = 20.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    storage: str | optuna.storages.BaseStorage | None = None,
    study_name: str = "acrobot-tune",
    processes: int = 1,
    progress: bool = False,
    n_startup: int | None = None,
    precision: str = "exact",
    sigma0: float = CMAES_SIGMA0,
    stop: bool = False,
    heartbeat: int = HEARTBEAT_S,
) -> TuneResult:
    """Search a controller family's parameters that converge from most of a design set.

    Parameters
    ----------
    family : str
        A key of :data:`acrobot.controllers.registry.FAMILIES`.
    params : AcrobotParams
        Plant, and the model inside the controller.
    x0s : ndarray, shape (N, 4)
        Design states [rad, rad/s], e.g. from :func:`design_set`.
    budget : int or None
        The study's budget: stop when the study holds ``budget`` complete trials, counting
        every worker's and those it held before (a resumed study runs only the missing ones;
        several workers on one stored study share it: each one runs trials until the study
        holds ``budget``, none is run twice and the study ends with exactly ``budget``).
        Complete means Optuna's ``COMPLETE`` state: a search never prunes, and failed trials
        (interrupted, surplus, a killed worker's) do not count. None: no limit on the study
        (give ``trials``).
    seed : int
        Seed of the search (see "Reproducibility").
    trials : int, optional
        This call's own budget: stop when this call has completed ``trials`` trials itself,
        in all its ``processes`` (trials of other workers, or complete before the call, do
        not count): two calls with ``trials=3`` on one stored study leave 6 more complete
        trials. With ``budget`` too, the search stops at whichever is reached first.
    sampler : {"tpe", "cmaes"}
        Optuna's multivariate TPE, or its CMA-ES (started at the reference).
    torque_limit : float, optional
        Saturation in the loop [N m], a design constraint: every run is clipped to it, and
        a family's own clip (:attr:`~acrobot.controllers.family.Family.torque_parameter`:
        ``spong``'s ``limit``, ``mpc``'s plan box) is set to it (none without it; ``mpc``
        needs one). That parameter is neither searched nor fixed below it: the search runs
        under the caller's limit and no other.
    options : dict, optional
        The family's options (e.g. ``{"variant": "consistent"}``), fixed for the search.
    search : sequence of str, optional
        Parameters varied; default those with ``searched=True``.
    ranges : dict of str to (lo, hi), optional
        Ranges replacing the parameters' default bounds on this plant.
    fixed : dict of str to float, optional
        Values of the parameters not searched (the rest at their defaults). A searched
        parameter listed here is the reference's value for it.
    reference : True, dict, or None
        The study's first trial: ``True`` for the family's defaults (with ``fixed``), a dict
        of values, None for none. Each searched value must lie in its range.
    objective : {"graded", "lexicographic"}
        ``"graded"`` (module "Objective": the converged fraction, then the closeness of the
        others, settle time and peak torque); ``"lexicographic"`` (fraction, settle, torque
        only: flat when nothing converges).
    t_final, dt : float
        Duration and RK4 step of every run [s]; ``t_final`` must exceed the criterion's hold.
    criterion : ConvergenceCriterion, optional
    storage : str or optuna storage, optional
        Where the study lives: an Optuna RDB URL, ``"sqlite:///study.db"`` on one machine or
        ``"postgresql://user:password@host/db"`` shared by workers on several (resumable);
        default in memory. A URL is opened by :func:`~.study.open_storage` (heartbeat,
        retry of a dead worker's trial) and only ever shown masked.
    study_name : str
    processes : int
        Processes evaluating trials at once (the extra ones through ``storage``, which must
        then be a URL); more than 1 is not bit-reproducible.
    progress : bool
        Show a tqdm progress bar on stderr.
    n_startup : int, optional
        Random trials before the sampler models the history (the reference counts as one);
        default :data:`N_STARTUP` for TPE and 1 for CMA-ES (which starts at the reference
        and needs no random trials).
    precision : {"exact", "fast"}
        Batch kernel of the trials (:func:`evaluate`).
    sigma0 : float
        CMA-ES's initial step in search units (default :data:`CMAES_SIGMA0`, a factor of
        about 3); a smaller one refines a warm start locally (0.15: about 1.4x).
    stop : bool
        Early stopping of the rows that enter the certified region of the trial's catch LQR
        (:func:`~acrobot.analysis.tune.evaluate`; needs ``precision="fast"``): the same
        outcomes and settle times, fewer steps.
    heartbeat : int
        Seconds between the heartbeats of a running trial in a stored study (default
        :data:`~.study.HEARTBEAT_S`): a trial silent for twice as long is failed and retried.

    Returns
    -------
    TuneResult

    Raises
    ------
    ValueError
        Bad arguments, a storage that cannot be opened, or a stored study made for a
        different problem.
    """
    t_start = time.perf_counter()
    budget, trials = _budgets(budget, trials)
    processes = _positive_int(processes, "processes")
    if processes > 1 and not isinstance(storage, str):
        raise ValueError(
            "several processes share their trials through a storage URL "
            "(e.g. sqlite:///study.db): give one"
        )
    problem, x0s, crit = _problem(
        family, params, x0s, seed, sampler=sampler, torque_limit=torque_limit, options=options,
        search=search, ranges=ranges, fixed=fixed, reference=reference, objective=objective,
        t_final=t_final, dt=dt, criterion=criterion, n_startup=n_startup, precision=precision,
        sigma0=sigma0, stop=stop,
    )  # fmt: skip
    return _search(problem, params, x0s, crit, budget, storage, study_name, processes, progress,
                   t_start, heartbeat, trials)  # fmt: skip


def _budgets(budget: Any, trials: Any) -> tuple[int | None, int | None]:
    """The checked ``budget`` (the study's) and ``trials`` (the call's own): positive integers
    or None, not both None."""
    if budget is None and trials is None:
        raise ValueError("give a budget (the study's complete trials) or trials (this call's)")
    return (None if budget is None else _positive_int(budget, "budget"),
            None if trials is None else _positive_int(trials, "trials"))  # fmt: skip


def _problem(family, params, x0s, seed, *, sampler, torque_limit, options, search, ranges, fixed,
             reference, objective, t_final, dt, criterion, n_startup, precision, sigma0,
             stop) -> tuple[dict[str, Any], np.ndarray, ConvergenceCriterion]:  # fmt: skip
    """The checked arguments of :func:`tune_design` as the study's ``problem`` (what a stored
    study must have been made for), the design states and the criterion."""
    fam = _registry.family(family)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if sampler not in SAMPLERS:
        raise ValueError(f"unknown sampler {sampler!r} (choose {' or '.join(SAMPLERS)})")
    if n_startup is None:
        n_startup = N_STARTUP if sampler == "tpe" else 1
    n_startup = _positive_int(n_startup, "n_startup")
    if objective not in OBJECTIVES:
        raise ValueError(f"unknown objective {objective!r} (choose {' or '.join(OBJECTIVES)})")
    if not isinstance(params, AcrobotParams):
        raise ValueError(f"params must be AcrobotParams, got {params!r}")
    opts = fam.check_options(dict(options or {}))
    x0s = np.array(x0s, dtype=np.float64)
    if x0s.ndim != 2 or x0s.shape[1] != 4 or x0s.shape[0] < 1 or not np.isfinite(x0s).all():
        raise ValueError(f"x0s must be finite numbers of shape (N, 4), got shape {x0s.shape}")
    crit = ConvergenceCriterion() if criterion is None else criterion
    if not isinstance(crit, ConvergenceCriterion):
        raise ValueError(f"criterion must be a ConvergenceCriterion, got {criterion!r}")
    t_final, dt = float(t_final), float(dt)
    if not (math.isfinite(dt) and dt > 0 and math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final and dt must be positive, got {t_final}, {dt}")
    if steps(t_final, dt) * dt < crit.hold + dt:
        raise ValueError(
            f"t_final = {t_final:g} s leaves no time to converge: it must exceed the "
            f"criterion's hold of {crit.hold:g} s"
        )
    if torque_limit is not None:
        torque_limit = float(torque_limit)
        if not torque_limit > 0:
            raise ValueError(f"torque limit must be positive, got {torque_limit}")
        if math.isinf(torque_limit):
            torque_limit = None
    names = tuple(p.name for p in fam.parameters if p.searched) if search is None else tuple(search)
    tp = fam.torque_parameter
    if tp is not None and tp in names:
        raise ValueError(
            f"{family}: {tp} is the run's torque limit, not a design parameter: give "
            "torque_limit (it is set to it), and do not search it"
        )
    if tp is not None and fixed and tp in fixed:
        own = float(fixed[tp])
        if own < (math.inf if torque_limit is None else torque_limit):
            raise ValueError(
                f"{family}: fixed {tp} = {own:g} N m is below torque_limit = "
                f"{torque_limit} N m: the search runs under the one torque limit given as "
                "torque_limit (drop the fixed value, or lower torque_limit)"
            )
    if not names:
        raise ValueError(f"{family}: nothing to search")
    for n in names:
        fam.parameter(n)
    if len(set(names)) != len(names):
        raise ValueError(f"{family}: a parameter is named twice in the search")
    ranges = dict(ranges or {})
    for n in ranges:
        if n not in names:
            raise ValueError(f"range given for {n!r}, which is not searched")
    base = fam.values(dict(fixed or {}), params)
    if tp is not None:
        if torque_limit is None and math.isfinite(fam.parameter(tp).default_on(params)):
            raise ValueError(
                f"{family} clips its torque to its {tp} (default "
                f"{fam.parameter(tp).default_on(params):g} N m): give the search's "
                "torque_limit, which it follows (a search runs under no limit you did not give)"
            )
        base[tp] = math.inf if torque_limit is None else torque_limit
    rng_z = []
    for n in names:
        p = fam.parameter(n)
        lo, hi = _range(ranges[n], f"{n} range") if n in ranges else p.bounds(params)
        if not lo < hi:
            raise ValueError(f"{n} range: lo must be below hi, got ({lo:g}, {hi:g})")
        rng_z.append((p.to_search(lo), p.to_search(hi)))
    ref: dict[str, float] | None
    if reference is True:
        ref = {n: base[n] for n in names}
    elif reference is None or reference is False:
        ref = None
    else:
        ref = {n: float(fam.values(dict(reference), params)[n]) for n in names}
    ref_z = None
    if ref is not None:
        ref_z = [fam.parameter(n).to_search(ref[n]) for n in names]
        out = [n for n, z, (lo, hi) in zip(names, ref_z, rng_z, strict=True) if not lo <= z <= hi]
        if out:
            raise ValueError(
                f"the reference values lie outside the search ranges of {', '.join(out)}: "
                "widen them or drop the reference"
            )
    problem = {
        "scheme": _SCHEME if objective == "lexicographic" else _SCHEME_GRADED,
        "family": family,
        "options": opts,
        "searched": list(names),
        "ranges_z": [list(r) for r in rng_z],
        "fixed": {n: v for n, v in base.items() if n not in names},
        "reference": ref,
        "reference_z": ref_z,
        "objective": objective,
        "sampler": sampler,
        "torque_limit": torque_limit,
        "params": [float(v) for v in params.plant_array()],
        "design_set": hashlib.sha256(np.ascontiguousarray(x0s, dtype="<f8").tobytes()).hexdigest(),
        "n_states": int(x0s.shape[0]),
        "t_final": t_final,
        "dt": dt,
        "criterion": [crit.angle_tol_deg, crit.rate_tol, crit.hold],
        "seed": int(seed),
        "n_startup": n_startup,
    }
    if precision not in ("exact", "fast"):
        raise ValueError(f"precision must be 'exact' or 'fast', got {precision!r}")
    if precision != "exact":  # stored only when not the default: older studies still match
        problem["precision"] = precision
    sigma0 = float(sigma0)
    if not (math.isfinite(sigma0) and sigma0 > 0):
        raise ValueError(f"sigma0 must be positive, got {sigma0}")
    if sigma0 != CMAES_SIGMA0:
        if sampler != "cmaes":
            raise ValueError("sigma0 is CMA-ES's initial step: it needs sampler='cmaes'")
        problem["sigma0"] = sigma0
    if stop:  # stored only when set: older studies still match
        if precision != "fast":
            raise ValueError("early stopping runs on the SIMD kernel: it needs precision='fast'")
        problem["stop"] = True
    return problem, x0s, crit


def tune_gains(
    params: AcrobotParams,
    x0s: np.ndarray,
    budget: int | None,
    seed: int = 0,
    variant: str = "literal",
    ranges: Sequence[Sequence[float]] | None = None,
    t_final: float = 20.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    storage: str | optuna.storages.BaseStorage | None = None,
    study_name: str = "acrobot-tune",
    processes: int = 1,
    progress: bool = False,
    reference: Sequence[float] | None = PAPER_GAINS,
    n_startup: int = N_STARTUP,
    heartbeat: int = HEARTBEAT_S,
    trials: int | None = None,
) -> TuneResult:
    """The CoM-SIP gains of the plain ``comsip`` family by TPE with the lexicographic
    objective: :func:`tune_design` as it was before families (same trials, same study
    contents), kept for the reproduction and its tests.

    Parameters are those of :func:`tune_design`, with ``ranges`` four pairs (one per gain,
    default :data:`DEFAULT_RANGE`), ``variant`` the ComSip variant and ``reference`` four
    gains (default :data:`PAPER_GAINS`) or None; ``budget`` (the study's) and ``trials``
    (this call's own) as there.
    """
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r} (choose {' or '.join(sorted(VARIANTS))})")
    rs = _check_ranges(ranges)
    ref = None
    if reference is not None:
        g = tuple(float(v) for v in reference)
        if len(g) != 4 or not all(math.isfinite(v) for v in g):
            raise ValueError(f"reference must be 4 finite gains, got {reference!r}")
        ref = dict(zip(GAIN_NAMES, g, strict=True))
    return tune_design(
        "comsip",
        params,
        x0s,
        budget,
        seed,
        trials=trials,
        sampler="tpe",
        options={"variant": variant},
        search=GAIN_NAMES,
        ranges=dict(zip(GAIN_NAMES, rs, strict=True)),
        reference=ref,
        objective="lexicographic",
        t_final=t_final,
        dt=dt,
        criterion=criterion,
        storage=storage,
        study_name=study_name,
        processes=processes,
        progress=progress,
        n_startup=n_startup,
        heartbeat=heartbeat,
    )
