"""The Optuna study behind a search: the gain coordinates, the samplers (re-seeded per trial),
one trial, the study's problem check and its result tables (:class:`TuneResult`)."""

from __future__ import annotations

import math
import re
import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ...controllers import registry as _registry
from ...extras import require
from ...params import AcrobotParams
from ...records import Record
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
#: Seconds between the heartbeats of a running trial in a stored study: a trial whose worker
#: has been silent for twice as long (killed, its host down) is marked failed by the next
#: worker that looks, and its parameters are tried again once (Optuna's heartbeat).
HEARTBEAT_S = 30
#: Seconds a worker waits between looks at a study whose last trials other workers are running.
_POLL_S = 0.5
#: User attribute of a trial failed on purpose (interrupted, or beyond the budget): its
#: sampler seed is given again to the next trial (see :func:`_make_sampler`).
_REDO = "acrobot_redo"


def mask_url(url: str | None) -> str | None:
    """``url`` with its password replaced by ``***`` (``postgresql://me:***@host/db``): the only
    form of a storage URL that is printed, stored or put in a message."""
    if url is None:
        return None
    try:
        from sqlalchemy.engine import make_url

        u = make_url(url)
    except Exception:  # not a URL SQLAlchemy reads: hide whatever sits between : and @
        return re.sub(r"(//[^/:@]*:)[^@/]*@", r"\1***@", url)
    return url if u.password is None else u.render_as_string(hide_password=True)


def scrub(text: str, url: str | None) -> str:
    """``text`` with ``url`` masked (:func:`mask_url`) and its password, raw or URL-decoded,
    replaced by ``***`` wherever else it appears (e.g. in a driver's error message)."""
    if url is None:
        return text
    text = text.replace(url, mask_url(url) or "")
    m = re.search(r"//[^/:@]*:([^@/]*)@", url)
    if m and m.group(1):
        from urllib.parse import unquote

        for pw in {m.group(1), unquote(m.group(1))}:
            text = text.replace(pw, "***")
    return text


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
@dataclass(repr=False)
class TuneResult(Record):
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
        Storage URL with its password masked (:func:`mask_url`), or None for an in-memory
        study.
    info : dict
        ``problem`` (what the study was made for), ``elapsed`` [s], ``processes``, ``ran``
        (the numbers of the trials this call completed, in all its processes).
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

    def _summary_lines(self) -> list[str]:
        lim = self.info.get("problem", {}).get("torque_limit")
        vals = ", ".join(f"{k} = {v:.4g}" for k, v in list(self.values.items())[:6])
        more = ", …" if len(self.values) > 6 else ""
        return [
            f"{self.family}: best trial {self.trial} of {self.n_trials} (budget {self.budget}), "
            f"|τa| <= {lim if lim is not None else 'inf'} N m",
            f"converged {self.converged}/{self.n_states} ({self.fraction:.1%}), mean settle "
            f"{self.mean_settle:.3g} s, peak |τa| {self.max_torque:.4g} N m",
            f"{vals}{more}",
        ]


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
    optuna = require("optuna", "tune", "the gain search")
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


def open_storage(url: str, heartbeat: int = HEARTBEAT_S):
    """An Optuna RDB storage on ``url`` (``sqlite:///file.db``, ``postgresql://...``; any URL
    SQLAlchemy reads) with a heartbeat every ``heartbeat`` seconds: a running trial silent for
    ``2 * heartbeat`` s is failed by the next worker that looks, and retried once.

    Raises
    ------
    ValueError
        The storage cannot be opened; the message shows the URL masked (:func:`mask_url`).
    """
    optuna = _import_optuna()
    import inspect

    from optuna.storages import RDBStorage

    heartbeat = _positive_int(heartbeat, "heartbeat")
    url = _with_driver(url)
    if url.startswith("sqlite"):
        engine = {"connect_args": {"timeout": _SQLITE_TIMEOUT}}
    else:  # a server: drop connections it closed, do not hang on an unreachable host
        engine = {"pool_pre_ping": True}  # type: ignore[dict-item]
        if url.startswith("postgres"):
            engine["connect_args"] = {"connect_timeout": 30}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # experimental / deprecated-argument warnings
        try:
            retry = optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=1)
            hook = "heartbeat_stale_trial_callback"
        except AttributeError:  # Optuna < 4.9
            retry = optuna.storages.RetryFailedTrialCallback(max_retry=1)
            hook = "failed_trial_callback"
        if hook not in inspect.signature(RDBStorage).parameters:  # pragma: no cover
            hook = "failed_trial_callback"
        for attempt in range(3):
            try:
                return RDBStorage(url, engine_kwargs=engine, heartbeat_interval=heartbeat,
                                  grace_period=2 * heartbeat, **{hook: retry})  # fmt: skip
            except Exception as e:  # sqlalchemy errors: not a database, unreachable server, ...
                text = scrub(str(e), url).split("(Background on")[0].strip()
                # workers started together on a new database race to create its tables: the
                # loser sees "already exists" or a unique key violated, and finds them made
                race = ("already exists", "duplicate key", "UNIQUE constraint", "IntegrityError")
                if attempt < 2 and any(r in text or r in type(e).__name__ for r in race):
                    continue
                raise ValueError(f"cannot open the study storage {mask_url(url)}: {text}") from None
    raise AssertionError("unreachable")  # pragma: no cover


def _with_driver(url: str) -> str:
    """``postgresql://`` names no driver: SQLAlchemy 2.0 then loads psycopg2, 2.1 psycopg 3;
    use whichever of them is installed (the ``storage`` extra installs psycopg 3)."""
    import importlib.util

    scheme, sep, rest = url.partition("://")
    if scheme not in ("postgresql", "postgres") or not sep:
        return url
    for module, driver in (("psycopg", "psycopg"), ("psycopg2", "psycopg2")):
        if importlib.util.find_spec(module) is not None:
            return f"postgresql+{driver}://{rest}"
    return url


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


def _run_trial(study, problem: dict[str, Any], params: AcrobotParams, x0s, crit, workers,
               budget: int) -> int | None:  # fmt: skip
    """Ask one trial, evaluate it, tell its value; its number, or None if it was surplus.

    Runs through ``study.optimize`` (one trial), so that a stored study records the trial's
    heartbeat and fails the stale trials of dead workers first. A trial asked while ``budget``
    trials before it are complete or running (another worker asked at the same moment), or a
    second reference trial, is failed at once, unevaluated. A Ctrl-C marks the trial failed.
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
        if len(ahead) >= budget or (reference and any(t.user_attrs.get("reference")
                                                       for t in ahead)):  # fmt: skip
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


def _work(study, problem, params, x0s, crit, workers, budget: int, on_trial=None) -> list[int]:
    """Run trials of ``study`` until it holds ``budget`` complete trials; the numbers of the
    trials this process completed.

    With other workers on the same stored study: when the trials still missing are all being
    run (or wait to be), wait for them, looking every :data:`_POLL_S` s; a trial whose worker
    died is failed by its heartbeat (:func:`open_storage`) and tried again by whoever is
    left, so the study always reaches its budget while one worker lives.
    """
    from optuna.storages import fail_stale_trials
    from optuna.trial import TrialState

    mine: list[int] = []
    while True:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # experimental
            fail_stale_trials(study)
        trials = study.get_trials(deepcopy=False)
        complete = sum(t.state == TrialState.COMPLETE for t in trials)
        if complete >= budget:
            return mine
        pending = sum(t.state in (TrialState.RUNNING, TrialState.WAITING) for t in trials)
        if complete + pending >= budget and not any(t.state == TrialState.WAITING for t in trials):
            time.sleep(_POLL_S)  # the last trials are other workers': wait for their end
            continue
        number = _run_trial(study, problem, params, x0s, crit, workers, budget)
        if number is not None:
            mine.append(number)
            if on_trial is not None:
                on_trial()


def _worker(spec: dict[str, Any], budget: int) -> list[int]:
    """Entry point of an extra process: run trials of the stored study up to ``budget``."""
    study = _open_study(spec["storage"], spec["study_name"], spec["seed"], 0, spec["problem"],
                        spec["heartbeat"])  # fmt: skip
    return _work(study, spec["problem"], spec["params"], spec["x0s"], spec["criterion"], 1,
                 budget)  # fmt: skip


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
            t_start, heartbeat: int = HEARTBEAT_S) -> TuneResult:  # fmt: skip
    """Run the study of ``problem`` to ``budget`` complete trials; the result tables."""
    _import_optuna()  # a clear error without it; Optuna's logging silenced
    from optuna.trial import TrialState
    from tqdm import tqdm

    study = _open_study(storage, study_name, problem["seed"], 0, problem, heartbeat)
    _check_problem(study, problem, study_name)
    done = len(_complete(study))
    remaining = max(0, budget - done)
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
    bar = tqdm(
        total=budget,
        initial=min(done, budget),
        disable=not progress,
        desc="tune",
        unit="trial",
        file=sys.stderr,
        dynamic_ncols=True,
    )

    def tick() -> None:
        bar.n = min(len(_complete(study)), budget)
        bar.refresh()

    futures = []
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
                futures.append(pool.submit(_worker, spec, budget))
        workers = None if n_proc == 1 else 1
        mine = _work(study, problem, params, x0s, crit, workers, budget, tick)
        for f in futures:
            mine += f.result()
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        bar.n = min(len(_complete(study)), budget)
        bar.close()
    res = _result(study, problem, budget, done, storage, study_name, n_proc, t_start)
    res.info["ran"] = sorted(mine)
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
