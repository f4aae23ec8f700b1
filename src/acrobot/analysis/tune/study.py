"""The Optuna study behind a search: the gain coordinates, the samplers (re-seeded per trial),
one trial, the study's problem check and its result tables (:class:`TuneResult`)."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ...controllers import registry as _registry
from ...params import AcrobotParams
from .objective import GAIN_NAMES, Score, _range, evaluate

if TYPE_CHECKING:  # pragma: no cover
    pass


#: Default search range of every gain, in its own unit (N m/rad, N m s/rad, N/m, N s/m).
DEFAULT_RANGE: tuple[float, float] = (-2000.0, 2000.0)
#: Gains tried are rounded to this many significant digits.
SIGNIFICANT_DIGITS = 4
#: Rows of :attr:`TuneResult.top`.
TOP = 10
#: Random (startup) trials of TPE before it models the history, the reference included.
N_STARTUP = 10
#: Scale ``K0`` of the symmetric-log gain coordinate (unit of the gain).
_K0 = 1.0
#: Version of the objective and parametrisation, stored with a study.
_SCHEME = "symlog10(1+|K|/1), 4 significant digits; value = k/N - s/(2N) - q/(4N^2 n); v1"
_SCHEME_GRADED = "family search; value = k/N + (C - s)/(3N) - q/(12 N^2 n); v2"
#: Samplers of :func:`tune_design`.
SAMPLERS: tuple[str, ...] = ("tpe", "cmaes")
#: Objectives of :func:`tune_design` (module section "Objective").
OBJECTIVES: tuple[str, ...] = ("graded", "lexicographic")
#: Initial step of CMA-ES in search coordinates (symlog/log10 units: 0.5 is a factor of
#: about 3 on a gain or a weight), so that it starts as a local search around the reference.
CMAES_SIGMA0 = 0.5
#: Seconds SQLite waits for a lock held by another process.
_SQLITE_TIMEOUT = 60.0


def to_search(gain: float) -> float:
    """Symmetric-log search coordinate ``z = sign(K) log10(1 + |K|/K0)`` of a gain."""
    return math.copysign(math.log10(1.0 + abs(gain) / _K0), gain)


def from_search(z: float) -> float:
    """Inverse of :func:`to_search`, rounded to :data:`SIGNIFICANT_DIGITS` digits."""
    k = math.copysign(_K0 * (10.0 ** abs(z) - 1.0), z)
    return float(f"{k:.{SIGNIFICANT_DIGITS}g}")


def _check_ranges(ranges) -> tuple[tuple[float, float], ...]:
    if ranges is None:
        return (DEFAULT_RANGE,) * 4
    try:
        rs = [tuple(r) for r in ranges]
    except TypeError:
        raise ValueError(f"ranges must be 4 pairs (lo, hi), got {ranges!r}") from None
    if len(rs) != 4:
        raise ValueError(f"ranges must be 4 pairs (lo, hi), one per gain, got {len(rs)}")
    out = []
    for name, r in zip(GAIN_NAMES, rs, strict=True):
        lo, hi = _range(r, f"{name} range")
        if not lo < hi:
            raise ValueError(f"{name} range: lo must be below hi, got ({lo:g}, {hi:g})")
        out.append((lo, hi))
    return tuple(out)


# ---------------------------------------------------------------------------- the search
@dataclass
class TuneResult:
    """Outcome of :func:`tune_design` (and :func:`tune_gains`).

    Attributes
    ----------
    family : str
        The controller family searched.
    values : dict of str to float
        Best parameter values found (every parameter of the family; exact order of
        :attr:`Score.key`-like keys, ties to the earlier trial).
    gains : tuple of float
        The CoM-SIP gains ``(Kpθ, Kdθ, Kpr, Kdr)`` of the best trial, for the families that
        have them, else ``()``.
    fraction : float
        Its converged fraction.
    converged, n_states : int
        Its converged count k and the number of design states N.
    mean_settle : float
        Its mean settle time over the converged states [s] (NaN if none).
    max_torque : float
        Its largest ``|τa|`` over the design set [N m].
    value : float
        Its objective value.
    trial : int
        Its trial number.
    reference : dict or None
        Row (as in :attr:`top`) of the reference trial, if any.
    top : list of dict
        The best :data:`TOP` trials, best first: ``rank, trial``, one key per searched
        parameter, ``values, converged, n, fraction, closeness, mean_settle [s],
        max_torque [N m], diverged, helicopter, value, reference``.
    history : dict of str to ndarray
        All complete trials in trial order, arrays of shape (T,): ``trial`` (int),
        ``value``, ``fraction``, ``closeness``, ``best_fraction`` and ``best_value`` (of the
        best so far), ``reference`` (bool); ``vectors``, shape (T, P) (the family's full
        parameter vectors), and for CoM-SIP families ``gains``, shape (T, 4).
    n_trials : int
        Complete trials in the study.
    budget : int
        Requested number of complete trials.
    resumed_from : int
        Complete trials the study held before this call.
    study_name : str
    storage : str or None
        Storage URL, or None for an in-memory study.
    info : dict
        ``problem`` (what the study was made for), ``elapsed`` [s], ``processes``.
    """

    family: str
    values: dict[str, float]
    gains: tuple[float, ...]
    fraction: float
    converged: int
    n_states: int
    mean_settle: float
    max_torque: float
    value: float
    trial: int
    reference: dict[str, Any] | None
    top: list[dict[str, Any]]
    history: dict[str, np.ndarray]
    n_trials: int
    budget: int
    resumed_from: int
    study_name: str
    storage: str | None
    info: dict[str, Any] = field(default_factory=dict)


def result_design(
    result: TuneResult, params: AcrobotParams, design_set_info: Mapping[str, Any]
) -> Any:
    """The best design of ``result`` as an :class:`acrobot.design.Design`: its family,
    values, options, plant and torque limit, what it was found for (``design_set_info``, the
    run, the criterion, the search) and its scores on that design set."""
    from ...design import Design

    p = result.info["problem"]
    best = result.top[0]
    return Design(
        family=result.family,
        values=result.values,
        params=params,
        torque_limit=p["torque_limit"],
        options=p["options"],
        found_for={
            "design_set": dict(design_set_info),
            "t_final": p["t_final"],
            "dt": p["dt"],
            "criterion": dict(
                zip(("angle_tol_deg", "rate_tol_rad_s", "hold_s"), p["criterion"], strict=True)
            ),  # fmt: skip
            "search": f"acrobot tune: {p['sampler']} seed {p['seed']}, objective "
            f"{p['objective']}, {result.n_trials} trials ("
            + ("chosen on validation sets" if "selection" in result.info else "best")
            + f": trial {result.trial})",
            "searched": p["searched"],
            "ranges_z": p["ranges_z"],
            **({"selection": result.info["selection"]} if "selection" in result.info else {}),
        },
        scores={
            "converged": best["converged"],
            "n": best["n"],
            "fraction": best["fraction"],
            "closeness": best["closeness"],
            "mean_settle": best["mean_settle"],
            "max_torque": best["max_torque"],
            "diverged": best["diverged"],
            "helicopter": best["helicopter"],
        },
    )


def _import_optuna():
    try:
        import optuna
    except ImportError as e:  # pragma: no cover - optuna is in the venv
        raise ImportError("the gain search needs optuna: pip install 'acrobot[tune]'") from e
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def _make_sampler(seed: int, worker: int, n_startup: int, kind: str = "tpe", x0=None, widths=None,
                  sigma0: float = CMAES_SIGMA0):  # fmt: skip
    """A sampler re-created with a fresh seed before every trial (module docstring):
    ``kind`` ``"tpe"`` (multivariate TPE) or ``"cmaes"`` (CMA-ES started at ``x0``, the
    reference's search coordinates, with σ0 (default :data:`CMAES_SIGMA0`) search units on average:
    Optuna's CMA-ES works on the ranges scaled to [0, 1], so σ0 is divided by the mean width
    ``widths`` of the ranges; its state lives in the study, so a fresh sampler continues
    it)."""
    _import_optuna()
    import warnings

    from optuna.samplers import BaseSampler, CmaEsSampler, TPESampler
    from optuna.trial import TrialState

    def fresh(k: int):
        s = int(np.random.SeedSequence([seed, worker, k]).generate_state(1)[0])
        if kind == "tpe":
            return TPESampler(seed=s, n_startup_trials=n_startup, multivariate=True)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # experimental-feature warnings
            return CmaEsSampler(
                x0=x0,
                sigma0=sigma0 / float(np.mean(widths)) if widths else None,
                seed=s,
                n_startup_trials=n_startup,
                independent_sampler=TPESampler(seed=s, n_startup_trials=n_startup),
                warn_independent_sampling=False,
            )

    class _Reseeded(BaseSampler):
        def __init__(self) -> None:
            self._inner = fresh(0)

        def before_trial(self, study, trial) -> None:
            k = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
            self._inner = fresh(k)
            self._inner.before_trial(study, trial)

        def infer_relative_search_space(self, study, trial):
            return self._inner.infer_relative_search_space(study, trial)

        def sample_relative(self, study, trial, search_space):
            return self._inner.sample_relative(study, trial, search_space)

        def sample_independent(self, study, trial, param_name, param_distribution):
            return self._inner.sample_independent(study, trial, param_name, param_distribution)

        def after_trial(self, study, trial, state, values) -> None:
            self._inner.after_trial(study, trial, state, values)

        def reseed_rng(self) -> None:
            self._inner.reseed_rng()

    return _Reseeded()


def _open_study(storage, study_name: str, seed: int, worker: int, problem: dict[str, Any]):
    optuna = _import_optuna()
    if isinstance(storage, str):
        try:
            storage = optuna.storages.RDBStorage(
                storage, engine_kwargs={"connect_args": {"timeout": _SQLITE_TIMEOUT}}
            )
        except Exception as e:  # sqlalchemy errors: not a database, unreadable file, ...
            raise ValueError(f"cannot open the study storage: {e}") from e
    x0 = None
    if problem.get("reference") is not None:
        x0 = {n: z for n, z in zip(problem["searched"], problem["reference_z"], strict=True)}
    return optuna.create_study(
        storage=storage,
        study_name=study_name,
        direction="maximize",
        sampler=_make_sampler(
            seed,
            worker,
            problem["n_startup"],
            problem["sampler"],
            x0,
            [hi - lo for lo, hi in problem["ranges_z"]],
            problem.get("sigma0", CMAES_SIGMA0),
        ),
        load_if_exists=True,
    )


def _complete(study) -> list:
    from optuna.trial import TrialState

    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))


def _trial_values(problem: dict[str, Any], zs: Sequence[float], reference: bool) -> dict:
    """The full parameter values of a trial with search coordinates ``zs``."""
    fam = _registry.family(problem["family"])
    values = dict(problem["fixed"])
    if reference:
        values.update(problem["reference"])  # exact, not through the rounding
    else:
        for name, z in zip(problem["searched"], zs, strict=True):
            values[name] = fam.parameter(name).from_search(z, SIGNIFICANT_DIGITS)
    return values


def _run_trial(study, problem: dict[str, Any], params: AcrobotParams, x0s, crit, workers):
    """Ask one trial, evaluate it, tell its value. A Ctrl-C marks the trial failed."""
    from optuna.trial import TrialState

    trial = study.ask()
    try:
        zs = [
            trial.suggest_float(name, lo, hi)
            for name, (lo, hi) in zip(problem["searched"], problem["ranges_z"], strict=True)
        ]
        values = _trial_values(problem, zs, bool(trial.user_attrs.get("reference")))
        sc = evaluate(
            problem["family"],
            params,
            values,
            x0s,
            problem["t_final"],
            problem["dt"],
            crit,
            torque_limit=problem["torque_limit"],
            options=problem["options"],
            workers=workers,
            graded=problem["objective"] == "graded",
            precision=problem.get("precision", "exact"),
            stop=problem.get("stop", False),
        )
    except BaseException:
        study.tell(trial, state=TrialState.FAIL)
        raise
    trial.set_user_attr("values", values)
    trial.set_user_attr("converged", sc.converged)
    trial.set_user_attr("n", sc.n)
    trial.set_user_attr("settle_steps", sc.settle_steps)
    trial.set_user_attr("steps", sc.steps)
    trial.set_user_attr("max_torque", sc.max_torque if math.isfinite(sc.max_torque) else None)
    trial.set_user_attr("diverged", sc.diverged)
    trial.set_user_attr("helicopter", sc.helicopter)
    trial.set_user_attr("closeness", sc.closeness)
    study.tell(trial, sc.graded_value if problem["objective"] == "graded" else sc.value)


def _worker(spec: dict[str, Any], quota: int) -> int:
    """Entry point of an extra process: run ``quota`` trials of the stored study."""
    study = _open_study(
        spec["storage"], spec["study_name"], spec["seed"], spec["worker"], spec["problem"]
    )
    for _ in range(quota):
        _run_trial(study, spec["problem"], spec["params"], spec["x0s"], spec["criterion"], 1)
    return quota


def _row(t, dt: float, problem: dict[str, Any]) -> dict[str, Any]:
    """A table row of a complete trial, with its exact sort key ``_key``."""
    a = t.user_attrs
    tau = math.inf if a.get("max_torque") is None else float(a["max_torque"])
    k = a["converged"]
    sc = Score(
        n=a["n"],
        converged=k,
        settle_steps=a["settle_steps"],
        steps=a["steps"],
        mean_settle=a["settle_steps"] * dt / k if k else math.nan,
        max_torque=tau,
        diverged=a["diverged"],
        helicopter=a["helicopter"],
        closeness=float(a.get("closeness", 0.0)),
    )
    values = {n: float(v) for n, v in a["values"].items()}
    graded = problem["objective"] == "graded"
    return {
        "trial": t.number,
        **{n: values[n] for n in problem["searched"]},
        "values": values,
        "converged": sc.converged,
        "n": sc.n,
        "fraction": sc.fraction,
        "closeness": sc.closeness,
        "mean_settle": sc.mean_settle,
        "max_torque": tau,
        "diverged": sc.diverged,
        "helicopter": sc.helicopter,
        "value": float(t.value),
        "reference": bool(a.get("reference", False)),
        "_key": (*(sc.graded_key if graded else sc.key), t.number),
    }


def _positive_int(v: Any, what: str) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
        raise ValueError(f"{what} must be a positive integer, got {v!r}")
    return int(v)


def _check_problem(study, problem: dict[str, Any], study_name: str) -> None:
    stored = study.user_attrs.get("problem")
    if stored is None:
        if study.get_trials(deepcopy=False):
            raise ValueError(f"study {study_name!r} holds trials not made by acrobot tune")
        study.set_user_attr("problem", problem)
    elif stored != problem:
        diff = next((k for k in problem if stored.get(k) != problem[k]), "scheme")
        old, new = stored.get(diff), problem.get(diff)
        if isinstance(old, dict) and isinstance(new, dict):  # name the option that differs
            diff = next((k for k in {**old, **new} if old.get(k) != new.get(k)), diff)
        raise ValueError(
            f"study {study_name!r} was made for another problem ({diff.replace('_', ' ')} "
            "differs): use another study file or study name"
        )


def _search(problem, params, x0s, crit, budget, storage, study_name, processes, progress,
            t_start) -> TuneResult:  # fmt: skip
    """Run the study of ``problem`` to ``budget`` complete trials; the result tables."""
    _import_optuna()  # a clear error without it; Optuna's logging silenced
    from optuna.trial import TrialState
    from tqdm import tqdm

    study = _open_study(storage, study_name, problem["seed"], 0, problem)
    _check_problem(study, problem, study_name)
    done = len(_complete(study))
    remaining = max(0, budget - done)
    if problem["reference"] is not None and remaining > 0:
        have_ref = any(t.user_attrs.get("reference") for t in _complete(study))
        waiting = study.get_trials(deepcopy=False, states=(TrialState.WAITING,))
        if not have_ref and not waiting:
            zs = dict(zip(problem["searched"], problem["reference_z"], strict=True))
            study.enqueue_trial(zs, user_attrs={"reference": True})

    n_proc = max(1, min(processes, remaining))
    quotas = [remaining // n_proc + (i < remaining % n_proc) for i in range(n_proc)]
    bar = tqdm(
        total=budget,
        initial=min(done, budget),
        disable=not progress,
        desc="tune",
        unit="trial",
        file=sys.stderr,
        dynamic_ncols=True,
    )
    futures = []
    pool = None
    try:
        if n_proc > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            # spawn, not fork: the parent may already run numba's thread pool
            pool = ProcessPoolExecutor(n_proc - 1, mp_context=multiprocessing.get_context("spawn"))
            for w in range(1, n_proc):
                spec = {
                    "storage": storage,
                    "study_name": study_name,
                    "seed": problem["seed"],
                    "worker": w,
                    "problem": problem,
                    "params": params,
                    "x0s": x0s,
                    "criterion": crit,
                }
                futures.append(pool.submit(_worker, spec, quotas[w]))
        workers = None if n_proc == 1 else 1
        for _ in range(quotas[0]):
            _run_trial(study, problem, params, x0s, crit, workers)
            bar.n = min(len(_complete(study)), budget)
            bar.refresh()
        for f in futures:
            f.result()
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        bar.n = min(len(_complete(study)), budget)
        bar.close()
    return _result(study, problem, budget, done, storage, study_name, n_proc, t_start)


def _result(study, problem, budget, done, storage, study_name, n_proc, t_start) -> TuneResult:
    """The :class:`TuneResult` of a finished study."""
    dt = problem["dt"]
    fam = _registry.family(problem["family"])
    rows = [_row(t, dt, problem) for t in sorted(_complete(study), key=lambda t: t.number)]
    ranked = sorted(rows, key=lambda r: r["_key"])
    for i, r in enumerate(ranked):
        r["rank"] = i + 1
    best = ranked[0]
    best_idx: list[int] = []
    for i, r in enumerate(rows):
        if not best_idx or r["_key"] < rows[best_idx[-1]]["_key"]:
            best_idx.append(i)
        else:
            best_idx.append(best_idx[-1])
    gain_names = [n for n in GAIN_NAMES if n in fam.names]
    history = {
        "trial": np.array([r["trial"] for r in rows], dtype=np.int64),
        "value": np.array([r["value"] for r in rows]),
        "fraction": np.array([r["fraction"] for r in rows]),
        "closeness": np.array([r["closeness"] for r in rows]),
        "vectors": np.array([[r["values"][n] for n in fam.names] for r in rows], dtype=float),
        "best_fraction": np.array([rows[j]["fraction"] for j in best_idx]),
        "best_value": np.array([rows[j]["value"] for j in best_idx]),
        "reference": np.array([r["reference"] for r in rows], dtype=bool),
    }
    if len(gain_names) == 4:
        history["gains"] = np.array(
            [[r["values"][n] for n in gain_names] for r in rows], dtype=float
        ).reshape(-1, 4)
        for r in rows:
            r["gains"] = tuple(r["values"][n] for n in gain_names)

    def public(r: dict[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in r.items() if not k.startswith("_")}

    ref = next((public(r) for r in ranked if r["reference"]), None)
    return TuneResult(
        family=problem["family"],
        values=dict(best["values"]),
        gains=tuple(best.get("gains", ())),
        fraction=best["fraction"],
        converged=best["converged"],
        n_states=best["n"],
        mean_settle=best["mean_settle"],
        max_torque=best["max_torque"],
        value=best["value"],
        trial=best["trial"],
        reference=ref,
        top=[public(r) for r in ranked[:TOP]],
        history=history,
        n_trials=len(rows),
        budget=budget,
        resumed_from=done,
        study_name=study_name,
        storage=storage if isinstance(storage, str) or storage is None else repr(storage),
        info={
            "problem": problem,
            "elapsed": time.perf_counter() - t_start,
            "processes": n_proc,
        },
    )
