"""The Optuna study behind a search: the gain coordinates, the samplers (re-seeded per trial),
one trial, the study's problem check and its result tables
(:class:`~acrobot.analysis.tune.result.TuneResult`; the study's storage is
:mod:`acrobot.analysis.tune.storage`)."""

from __future__ import annotations

import math
import sys
import time
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ...controllers import registry as _registry
from ...params import AcrobotParams
from .objective import GAIN_NAMES, Score, _range, evaluate
from .result import TuneResult
from .storage import HEARTBEAT_S, _import_optuna, mask_url, open_storage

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
#: Seconds a worker waits between looks at a study whose last trials other workers are running.
_POLL_S = 0.5
#: User attribute of a trial failed on purpose (interrupted, or beyond the budget): its
#: sampler seed is given again to the next trial (see :func:`_make_sampler`).
_REDO = "acrobot_redo"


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
            # k = the trial's number less the trials before it failed on purpose (their
            # seeds are given again): in one process, the number of complete trials; with
            # several workers on one study, a different k for every trial each one asks
            redo = study.get_trials(deepcopy=False, states=(TrialState.FAIL,))
            k = trial.number - sum(t.number < trial.number and bool(t.user_attrs.get(_REDO))
                                   for t in redo)  # fmt: skip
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


def _open_study(storage, study_name: str, seed: int, worker: int, problem: dict[str, Any],
                heartbeat: int = HEARTBEAT_S):  # fmt: skip
    optuna = _import_optuna()
    if isinstance(storage, str):
        storage = open_storage(storage, heartbeat)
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


class _Surplus(Exception):
    """A trial asked when the study's budget was already taken by other workers' trials."""


def _split(trials: int | None, n: int) -> list[int | None]:
    """``trials`` (None: no limit) shared by ``n`` processes, as equal as integers allow."""
    if trials is None:
        return [None] * n
    return [trials // n + (i < trials % n) for i in range(n)]


def _run_trial(study, problem: dict[str, Any], params: AcrobotParams, x0s, crit, workers,
               budget: int | None) -> int | None:  # fmt: skip
    """Ask one trial, evaluate it, tell its value; its number, or None if it was surplus.

    Runs through ``study.optimize`` (one trial), so that a stored study records the trial's
    heartbeat and fails the stale trials of dead workers first. A trial asked while ``budget``
    (the study's; None: no limit) trials before it are complete or running (another worker
    asked at the same moment), or a second reference trial, is failed at once, unevaluated.
    A Ctrl-C marks the trial failed.
    """
    from optuna.trial import TrialState

    done: list[int] = []

    def objective(trial) -> float:
        # the first heartbeat before anything else (Optuna's thread records it too, but
        # concurrently): a worker killed from here on leaves a trial its heartbeat can fail
        storage = study._storage
        if getattr(storage, "get_heartbeat_interval", lambda: None)() is not None:
            storage.record_heartbeat(trial._trial_id)
        live = (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)
        ahead = [t for t in study.get_trials(deepcopy=False, states=live)
                 if t.number < trial.number]  # fmt: skip
        reference = bool(trial.user_attrs.get("reference"))
        full = budget is not None and len(ahead) >= budget
        if full or (reference and any(t.user_attrs.get("reference") for t in ahead)):
            trial.set_user_attr(_REDO, "surplus")
            raise _Surplus
        try:
            zs = [
                trial.suggest_float(name, lo, hi)
                for name, (lo, hi) in zip(problem["searched"], problem["ranges_z"], strict=True)
            ]
            values = _trial_values(problem, zs, reference)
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
            trial.set_user_attr(_REDO, "interrupted")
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
        done.append(trial.number)
        return sc.graded_value if problem["objective"] == "graded" else sc.value

    optuna = _import_optuna()
    level = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.ERROR)  # no "Trial N failed" lines
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            study.optimize(objective, n_trials=1, catch=(_Surplus,))
    finally:
        optuna.logging.set_verbosity(level)
    return done[0] if done else None


def _work(study, problem, params, x0s, crit, workers, budget: int | None, on_trial=None,
          own: int | None = None) -> list[int]:  # fmt: skip
    """Run trials of ``study`` until it holds ``budget`` complete trials or this process has
    completed ``own`` trials, whichever comes first (None: no such limit; one of them is
    given); the numbers of the trials this process completed.

    With other workers on the same stored study and a ``budget``: when the trials still
    missing are all being run (or wait to be), wait for them, looking every :data:`_POLL_S`
    s; a trial whose worker died is failed by its heartbeat (:func:`open_storage`) and tried
    again by whoever is left, so the study always reaches its budget while one worker lives.
    """
    from optuna.storages import fail_stale_trials
    from optuna.trial import TrialState

    mine: list[int] = []
    while own is None or len(mine) < own:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # experimental
            fail_stale_trials(study)
        if budget is not None:
            trials = study.get_trials(deepcopy=False)
            complete = sum(t.state == TrialState.COMPLETE for t in trials)
            if complete >= budget:
                break
            pending = sum(t.state in (TrialState.RUNNING, TrialState.WAITING) for t in trials)
            waiting = any(t.state == TrialState.WAITING for t in trials)
            if complete + pending >= budget and not waiting:
                time.sleep(_POLL_S)  # the last trials are other workers': wait for their end
                continue
        number = _run_trial(study, problem, params, x0s, crit, workers, budget)
        if number is not None:
            mine.append(number)
            if on_trial is not None:
                on_trial()
    return mine


def _worker(spec: dict[str, Any], budget: int | None, own: int | None = None) -> list[int]:
    """Entry point of an extra process: run trials of the stored study up to ``budget`` (the
    study's) or ``own`` (this process's), as :func:`_work`."""
    study = _open_study(spec["storage"], spec["study_name"], spec["seed"], 0, spec["problem"],
                        spec["heartbeat"])  # fmt: skip
    return _work(study, spec["problem"], spec["params"], spec["x0s"], spec["criterion"], 1,
                 budget, own=own)  # fmt: skip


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


def _search(problem, params, x0s, crit, budget: int | None, storage, study_name, processes,
            progress,
            t_start, heartbeat: int = HEARTBEAT_S,
            trials: int | None = None) -> TuneResult:  # fmt: skip
    """Run the study of ``problem`` until it holds ``budget`` complete trials or this call has
    completed ``trials`` of its own (whichever comes first; None: no such limit); the result
    tables."""
    _import_optuna()  # a clear error without it; Optuna's logging silenced
    from optuna.trial import TrialState
    from tqdm import tqdm

    study = _open_study(storage, study_name, problem["seed"], 0, problem, heartbeat)
    _check_problem(study, problem, study_name)
    done = len(_complete(study))
    # trials still to run: the study's missing ones, this call's own, the fewer of the two
    missing = None if budget is None else max(0, budget - done)
    remaining = min([n for n in (missing, trials) if n is not None])
    if problem["reference"] is not None and remaining > 0:
        # a reference trial complete, running (another worker's) or waiting to be retried
        live = (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)
        have_ref = any(t.user_attrs.get("reference")
                       for t in study.get_trials(deepcopy=False, states=live))  # fmt: skip
        waiting = study.get_trials(deepcopy=False, states=(TrialState.WAITING,))
        if not have_ref and not waiting:
            zs = dict(zip(problem["searched"], problem["reference_z"], strict=True))
            study.enqueue_trial(zs, user_attrs={"reference": True})

    n_proc = max(1, min(processes, remaining))
    quotas = _split(trials, n_proc)
    # the bar counts the study's complete trials up to its budget, or this call's up to trials
    total, base = (budget, 0) if budget is not None else (remaining, done)
    bar = tqdm(
        total=total,
        initial=min(done - base, total),
        disable=not progress,
        desc="tune",
        unit="trial",
        file=sys.stderr,
        dynamic_ncols=True,
    )

    def tick() -> None:
        bar.n = min(len(_complete(study)) - base, total)
        bar.refresh()

    futures: list[Any] = []
    pool = None
    mine: list[int] = []
    try:
        if n_proc > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            # spawn, not fork: the parent may already run numba's thread pool
            pool = ProcessPoolExecutor(n_proc - 1, mp_context=multiprocessing.get_context("spawn"))
            for _ in range(1, n_proc):
                spec = {
                    "storage": storage,
                    "study_name": study_name,
                    "seed": problem["seed"],
                    "problem": problem,
                    "params": params,
                    "x0s": x0s,
                    "criterion": crit,
                    "heartbeat": heartbeat,
                }
                futures.append(pool.submit(_worker, spec, budget, quotas[len(futures) + 1]))
        workers = None if n_proc == 1 else 1
        mine = _work(study, problem, params, x0s, crit, workers, budget, tick, quotas[0])
        for f in futures:
            mine += f.result()
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        bar.n = min(len(_complete(study)) - base, total)
        bar.close()
    res = _result(study, problem, budget, done, storage, study_name, n_proc, t_start)
    res.info["ran"] = sorted(mine)
    res.info["trials"] = trials
    return res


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
        storage=mask_url(storage) if isinstance(storage, str) or storage is None else repr(storage),
        info={
            "problem": problem,
            "elapsed": time.perf_counter() - t_start,
            "processes": n_proc,
        },
    )
