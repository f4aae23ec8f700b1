"""``acrobot tune``: search a controller's parameters that converge from most of a design set.

``--controller FAMILY`` (any family of :data:`acrobot.controllers.registry.FAMILIES`; default
``comsip``) with ``--sampler tpe|cmaes``, ``--torque-limit``, ``--search NAMES``,
``--range NAME=LO,HI``, ``--objective``, ``--fast`` and ``--write-design FILE.json`` runs
:func:`acrobot.analysis.tune.tune_design` and writes the best design as a design file (read
by ``--design FILE`` of simulate, basin, compare and robustness, and ``--warm-start`` here).
Without any of them the command is the CoM-SIP gain search described below
(:func:`~acrobot.analysis.tune.tune_gains`).

The paper's "controller design problem" (end of sec. III): choose the initial states to design
for (``--set``, ``--thp``, ``--tha``, ``--dthp``, ``--dtha``, ``--n``), then search the gains
``(Kpθ, Kdθ, Kpr, Kdr)`` with Optuna's TPE (:func:`acrobot.analysis.tune.tune_gains`): the
largest converged fraction first, then the shortest mean settle time, then the lowest peak
torque. The paper's printed gains (900, 900, 350, -900) are trial 0, for comparison. With
``--study FILE.db`` the study lives in SQLite and the same command run again continues it:
``--budget N`` is the trials this worker runs itself (N more on a continued study),
``--study-budget N`` stops when the study holds N complete trials in all (the way to finish
an interrupted study). Defaults: the paper's plant, the ``literal``
variant, a 7 x 7 grid of θp, θa in [-30°, 30°] at rest, 20 s runs at dt = 1e-3 s.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from pathlib import Path
from typing import Any

from ..controllers.registry import FAMILIES
from ..extras import require
from ._tune_parser import _GAIN_LABELS, _GAIN_OPTIONS, DEFAULT_BUDGET, ENV_STORAGE, register
from .options import (
    criterion_from_args,
    plant_from_args,
    plant_label,
    precision_from_args,
    precision_label,
)
from .validate import Outputs, check_request

__all__ = ["register", "run", "table"]

#: Refuse searches with more RK4 steps per trial than this (about a minute per trial).
MAX_TRIAL_STEPS = 200_000_000
#: Working memory per design state [bytes]: the state, the batch outputs of a trial and the
#: design set's temporaries (measured: tests/test_validation.py).
BYTES_PER_STATE = 300
_AXES = ("thp", "tha", "dthp", "dtha")


def _family_search(args: argparse.Namespace) -> bool:
    """Whether the command line asks for a family search (:func:`tune_design`)."""
    return (
        args.family != "comsip"
        or args.sampler is not None
        or args.objective is not None
        or args.search is not None
        or args.param_range is not None
        or args.fast
        or args.validate is not None
        or args.warm_start is not None
        or args.sigma0 is not None
        or args.stop
        or args.torque_limit is not None
        or args.write_design is not None
        or args.kind == "torus"
    )


def _design_size(args: argparse.Namespace) -> tuple[int, int, dict[str, tuple[float, float]]]:
    """The number of design states, the ``n`` of :func:`~acrobot.analysis.tune.design_set`
    and the ``(lo, hi)`` of each axis; refuses per-axis counts that differ (the design grid
    has one N for every varying axis)."""
    counts = {a: getattr(args, a)[2] for a in _AXES if getattr(args, a)[2] is not None}
    varying = [a for a in _AXES if getattr(args, a)[0] < getattr(args, a)[1]]
    ns = {counts[a] for a in varying if a in counts}
    if len(ns) > 1:
        raise ValueError("tune's design grid has one N for every varying axis: give the same "
                         "N on each (or LO,HI and --n)")  # fmt: skip
    n = ns.pop() if ns else args.n
    ranges = {a: tuple(getattr(args, a)[:2]) for a in _AXES}
    if args.kind == "random":
        return args.n, args.n, ranges
    return n ** len(varying), n, ranges


def _fmt_gain(v: float) -> str:
    return f"{v:.4g}"


def _fmt_settle(v: float) -> str:
    return "-" if math.isnan(v) else f"{v:.3f}"


def table(rows: list[dict[str, Any]]) -> list[str]:
    """Lines of a text table of :attr:`~acrobot.analysis.tune.TuneResult.top` rows."""
    head = (
        f"{'rank':>4} {'trial':>5} {'Kpθ':>9} {'Kdθ':>9} {'Kpr':>9} {'Kdr':>9} "
        f"{'converged':>11} {'settle [s]':>10} {'max|τa| [N m]':>13} {'diverged':>8}"
    )
    lines = [head]
    for r in rows:
        conv = f"{r['converged']}/{r['n']}"
        mark = "  (paper's gains)" if r["reference"] else ""
        lines.append(
            f"{r['rank']:>4} {r['trial']:>5} "
            + " ".join(f"{_fmt_gain(r[k]):>9}" for k in ("Kpt", "Kdt", "Kpr", "Kdr"))
            + f" {conv:>11} {_fmt_settle(r['mean_settle']):>10} {r['max_torque']:>13.4g}"
            f" {r['diverged']:>8}{mark}"
        )
    return lines


def _summary(r: dict[str, Any]) -> str:
    gains = ", ".join(_fmt_gain(v) for v in r["gains"])
    return (
        f"Kpθ,Kdθ,Kpr,Kdr = {gains}: converged {r['converged']}/{r['n']} "
        f"({100 * r['fraction']:.1f}%), mean settle {_fmt_settle(r['mean_settle'])} s, "
        f"max |τa| {r['max_torque']:.4g} N m"
    )


def _ranges(args: argparse.Namespace) -> tuple[tuple[float, float], ...]:
    out = []
    for opt, label in zip(_GAIN_OPTIONS, _GAIN_LABELS, strict=True):
        rng = getattr(args, opt)
        lo, hi = args.gain_range if rng is None else rng
        if not lo < hi:
            which = "--gain-range" if rng is None else "--" + opt.replace("_", "-")
            raise ValueError(f"{which}: LO must be below HI, got {lo:g},{hi:g} ({label})")
        out.append((lo, hi))
    return tuple(out)


def _fmt_range(r: tuple[float, float], unit: str) -> str:
    return f"{r[0]:g}{unit}" if r[0] == r[1] else f"[{r[0]:g}, {r[1]:g}]{unit}"


def _storage(args: argparse.Namespace) -> tuple[str | None, str]:
    """The study's storage URL (None: in memory) and how to name it in output: ``--study``'s
    path, or the URL with its password masked."""
    from ..analysis.tune import mask_url

    if args.study is not None:
        if args.storage is not None:
            raise ValueError("--study FILE is short for --storage sqlite:///FILE: give one")
        return f"sqlite:///{Path(args.study).resolve()}", str(args.study)
    url = args.storage if args.storage is not None else os.environ.get(ENV_STORAGE) or None
    if url is None:
        return None, "in memory"
    where = "--storage" if args.storage is not None else f"${ENV_STORAGE}"
    try:
        from sqlalchemy.engine import make_url
    except ImportError:
        raise ValueError("acrobot tune needs optuna: pip install 'acrobot[tune]'") from None
    try:
        make_url(url)
    except Exception:
        raise ValueError(
            f"{where}: not a database URL: {mask_url(url)!r} (e.g. sqlite:///study.db, "
            "postgresql://user:password@host/db)"
        ) from None
    return url, mask_url(url) + ("" if args.storage is not None else f" (from ${ENV_STORAGE})")  # type: ignore[operator]


@contextlib.contextmanager
def _named_errors(url: str | None, label: str):
    """Errors of Optuna and SQLAlchemy as one line naming the storage by ``label``, never by
    its URL (whose password is masked wherever it might appear); a Ctrl-C on a stored study
    says how to continue it."""
    from ..analysis.tune.storage import scrub

    try:
        yield
    except KeyboardInterrupt:
        if url is not None:
            print(f"acrobot tune: study {label} keeps its complete trials: the same command "
                  "runs --budget more; --study-budget N stops when it holds N in all",
                  file=sys.stderr)  # fmt: skip
        raise
    except (ValueError, OSError) as e:
        if url is None:
            raise
        raise ValueError(scrub(str(e), url)) from None
    except Exception as e:
        if url is None or not type(e).__module__.startswith(("optuna", "sqlalchemy", "psycopg")):
            raise
        text = scrub(str(e), url).split("(Background on")[0].strip()
        raise ValueError(f"study {label}: {type(e).__name__}: {text}") from None


def _budgets(args: argparse.Namespace) -> tuple[int | None, int | None, str]:
    """The study's budget, this worker's own (None: no such limit) and a line saying so."""
    own = args.budget
    if own is None and args.study_budget is None:
        own = DEFAULT_BUDGET
    parts = []
    if own is not None:
        parts.append(f"{own} trials of this worker")
    if args.study_budget is not None:
        parts.append(f"until the study holds {args.study_budget} complete trials")
    how = ", or ".join(parts) + (", whichever comes first" if len(parts) == 2 else "")
    return args.study_budget, own, how


def _ran(res: Any) -> str:
    """``this worker: ...``: the trials this process completed, when others may share it."""
    ran = res.info.get("ran", [])
    shown = ", ".join(map(str, ran[:20])) + (", ..." if len(ran) > 20 else "")
    return f"this worker: {len(ran)} trials" + (f" ({shown})" if ran else "")


def run(args: argparse.Namespace) -> int:
    """Build the design set, run (or continue) the search, print the results. Returns 0."""
    from ..analysis.tune import PAPER_GAINS, design_set, tune_gains

    if _family_search(args):
        return _run_family(args)
    ranges = _ranges(args)
    storage, label = _storage(args)
    if args.workers > 1 and storage is None:
        raise ValueError("--processes > 1 needs --study or --storage (the processes share it)")
    n_states, n, axes = _design_size(args)
    check_request(args, states=n_states, bytes_per_state=BYTES_PER_STATE,
                  steps_per_state=args.t_final / args.dt, max_steps=MAX_TRIAL_STEPS,
                  what="design states")  # fmt: skip
    params = plant_from_args(args)
    source = plant_label(args)
    crit = criterion_from_args(args)
    x0s = design_set(args.kind, axes["thp"], axes["tha"], axes["dthp"], axes["dtha"], n=n,
                     seed=args.set_seed)  # fmt: skip
    require("optuna", "tune", "acrobot tune")

    set_desc = (
        f"{args.kind} of {x0s.shape[0]} states: θp {_fmt_range(axes['thp'], '°')}, "
        f"θa {_fmt_range(axes['tha'], '°')}, θ̇p {_fmt_range(axes['dthp'], '°/s')}, "
        f"θ̇a {_fmt_range(axes['dtha'], '°/s')}"
        + (f", seed {args.set_seed}" if args.kind == "random" else "")
    )
    print(f"acrobot tune: params {source}, comsip {args.variant}")
    print(f"design set:  {set_desc}")
    print(f"runs:        rk4, dt = {args.dt:g} s, t_final = {args.t_final:g} s; {crit.describe()}")
    study_budget, own, how = _budgets(args)
    print(
        "search:      TPE, seed "
        f"{args.seed}, {args.startup} startup trials, gains in "
        + ", ".join(
            f"{lab} [{lo:g}, {hi:g}]" for lab, (lo, hi) in zip(_GAIN_LABELS, ranges, strict=True)
        )
    )
    print(f"budget:      {how}")
    existed = args.study is not None and Path(args.study).exists()
    if storage is not None and args.study is None:
        print(f"storage:     {label}, study {args.study_name!r}")
    with _named_errors(storage, label):
        res = tune_gains(
            params,
            x0s,
            study_budget,
            seed=args.seed,
            variant=args.variant,
            ranges=ranges,
            t_final=args.t_final,
            dt=args.dt,
            criterion=crit,
            storage=storage,
            study_name=args.study_name,
            processes=args.workers,
            progress=sys.stderr.isatty(),
            reference=None if args.no_reference else PAPER_GAINS,
            n_startup=args.startup,
            heartbeat=args.heartbeat,
            trials=own,
        )
    if storage is None:
        where = "in memory"
    elif existed or (args.study is None and res.resumed_from):
        where = f"{label} (continued from {res.resumed_from} complete trials)"
    else:
        where = f"{label} (new)"
    note = ""
    if res.budget is not None and res.n_trials > res.budget:
        note = f"; it already held more than the --study-budget of {res.budget}"
    print(f"study:       {where}, {res.n_trials} complete trials{note}")
    if storage is not None:
        print(_ran(res))
    best = res.top[0]
    print(f"best:        trial {best['trial']}, {_summary(best)}")
    if res.reference is not None:
        print(f"paper:       trial {res.reference['trial']}, {_summary(res.reference)}")
    print(f"top {len(res.top)}:")
    for line in table(res.top):
        print("  " + line)
    if args.plot is not None:
        from ..viz.tune import plot_history

        with Outputs() as out:
            plot_history(res).savefig(out.path(args.plot), dpi=120)
            print(f"wrote {out.commit()[0]}")
    return 0


def _run_family(args: argparse.Namespace) -> int:
    """A family search (:func:`~acrobot.analysis.tune.tune_design`); prints the best trials and
    writes ``--write-design``. Returns 0."""
    from ..analysis.tune import design_set, evaluate, result_design, tune_design
    from ..design import Design, save

    storage, label = _storage(args)
    if args.workers > 1 and storage is None:
        raise ValueError("--processes > 1 needs --study or --storage (the processes share it)")
    if args.stop and not args.fast:
        raise ValueError("--stop runs on the SIMD kernel: it needs --fast")
    if args.gain_range != (-2000.0, 2000.0) or any(getattr(args, o) for o in _GAIN_OPTIONS):
        raise ValueError("a family search takes --range NAME=LO,HI, not --gain-range/--k*-range")
    n_states, n, axes = _design_size(args)
    if args.kind == "torus":
        n_states = n * n
    check_request(args, states=n_states, bytes_per_state=BYTES_PER_STATE,
                  steps_per_state=args.t_final / args.dt, max_steps=MAX_TRIAL_STEPS,
                  what="design states")  # fmt: skip
    if args.validate is not None:
        per_kind = {"slices": 4 * args.validate_n**2, "random": args.validate_n**2}
        n_val = sum(per_kind[k] for k in args.validate)
        check_request(args, states=n_val, bytes_per_state=BYTES_PER_STATE,
                      steps_per_state=args.t_final / args.dt, max_steps=MAX_TRIAL_STEPS,
                      what="validation states")  # fmt: skip
    params = plant_from_args(args)
    crit = criterion_from_args(args)
    x0s = design_set(args.kind, axes["thp"], axes["tha"], axes["dthp"], axes["dtha"], n=n,
                     seed=args.set_seed)  # fmt: skip
    fam = FAMILIES[args.family]
    options = {"variant": args.variant} if "variant" in fam.options else {}
    if args.variant != "literal" and not options:
        raise ValueError(f"--variant applies to comsip families only, not {args.family}")
    ranges = dict(args.param_range or [])
    warm = _warm_start(args, options)
    sampler = args.sampler or "tpe"
    print(f"acrobot tune: params {plant_label(args)}, {args.family}"
          + (f" ({args.variant})" if options else ""))  # fmt: skip
    print(f"design set:  {args.kind} of {x0s.shape[0]} states")
    print(f"runs:        rk4, dt = {args.dt:g} s, t_final = {args.t_final:g} s, |τa| <= "
          f"{args.torque_limit if args.torque_limit is not None else math.inf:g} N m, "
          f"{precision_label(precision_from_args(args))}; {crit.describe()}")  # fmt: skip
    if storage is not None:
        print(f"storage:     {label}, study {args.study_name!r}")
    study_budget, own, how = _budgets(args)
    print(f"budget:      {how}")
    with _named_errors(storage, label):
        res = tune_design(
            args.family, params, x0s, study_budget, args.seed, trials=own, sampler=sampler,
            torque_limit=args.torque_limit, options=options, search=args.search, ranges=ranges,
            reference=None if args.no_reference else (warm or True), fixed=warm,
            objective=args.objective or "graded", t_final=args.t_final, dt=args.dt,
            criterion=crit, storage=storage, study_name=args.study_name,
            processes=args.workers, progress=sys.stderr.isatty(),
            n_startup=args.startup if args.sampler != "cmaes" else None,
            precision=precision_from_args(args),
            **({} if args.sigma0 is None else {"sigma0": args.sigma0}), stop=args.stop,
            heartbeat=args.heartbeat,
        )  # fmt: skip
    searched = res.info["problem"]["searched"]
    if args.validate is not None:
        res = _select(args, res, params, x0s, crit)
    print(f"search:      {sampler}, seed {args.seed}, {res.n_trials} complete trials of "
          f"{', '.join(searched)}")  # fmt: skip
    if storage is not None:
        print(_ran(res))
    for r in res.top:
        vals = ", ".join(f"{k} = {r['values'][k]:.4g}" for k in searched)
        print(f"  {r['rank']:>3}. trial {r['trial']:>4}: {r['converged']}/{r['n']} converged, "
              f"closeness {r['closeness']:.3f}, settle {_fmt_settle(r['mean_settle'])} s; {vals}"
              + ("  (reference)" if r["reference"] else ""))  # fmt: skip
    if args.plot is not None:
        from ..viz.tune import plot_history

        with Outputs() as out:
            ref = "warm start" if warm else "family defaults"
            plot_history(res, reference_label=ref).savefig(out.path(args.plot), dpi=120)
            print(f"wrote {out.commit()[0]}")
    if args.write_design is not None:
        info = _design_set_info(args, n, axes)
        d = result_design(res, params, info)
        scores = dict(d.scores)
        if args.fast and args.validate is None:  # the file records the exact kernel's outcome
            ex = evaluate(args.family, params, d.values, x0s, args.t_final, args.dt, crit,
                          args.torque_limit, d.options)  # fmt: skip
            scores.update(search_converged=scores["converged"], converged=ex.converged,
                          fraction=ex.fraction, closeness=ex.closeness,
                          mean_settle=ex.mean_settle, max_torque=ex.max_torque)  # fmt: skip
            print(f"exact kernel: {ex.converged}/{ex.n} converged")
        if args.fast:
            scores["search_precision"] = "fast"
        d = Design(d.family, d.values, d.params, d.torque_limit, d.options, d.found_for, scores)
        with Outputs() as out:
            save(d, out.path(args.write_design))
            print(f"wrote {out.commit()[0]}")
    return 0


def _design_set_info(args: argparse.Namespace, n: int, axes: dict) -> dict[str, Any]:
    """What the design set was, with names and units, for the design file's provenance."""
    info: dict[str, Any] = {"kind": args.kind, "n": n}
    if args.kind == "torus":
        info["angles"] = f"θp, θa: {n} points each from -180° (180° excluded), {n * n} states"
        info["rates_rad_s"] = [math.radians(axes["dthp"][0]), math.radians(axes["dtha"][0])]
        return info
    for a, unit in (("thp", "deg"), ("tha", "deg"), ("dthp", "deg_s"), ("dtha", "deg_s")):
        info[f"{a}_{unit}"] = list(axes[a])
    if args.kind == "random":
        info["seed"] = args.set_seed
    return info


def _warm_start(args: argparse.Namespace, options: dict[str, str]) -> dict[str, float] | None:
    """``--warm-start FILE``: the design's values (checked before any work), or None."""
    if args.warm_start is None:
        return None
    from ..design import load

    if args.no_reference:
        raise ValueError("--warm-start makes the design trial 0: it excludes --no-reference")
    d = load(args.warm_start)  # a ValueError naming the file if it cannot be read
    if d.family != args.family:
        raise ValueError(f"--warm-start {args.warm_start} is a {d.family} design, not "
                         f"{args.family}")  # fmt: skip
    if d.options != options:
        raise ValueError(f"--warm-start {args.warm_start} was made with options {d.options}, "
                         f"this search has {options}")  # fmt: skip
    return dict(d.values)


def _select(args: argparse.Namespace, res: Any, params: Any, x0s: Any, crit: Any) -> Any:
    """``--validate``: :func:`~acrobot.analysis.selection.select_design`, with its table."""
    from ..analysis.selection import select_design, validation_states

    sets = validation_states(args.validate, args.validate_n)
    print(f"validation:  {', '.join(f'{k} ({len(v)})' for k, v in sets.items())}")

    def note(i: int, n: int, trial: int) -> None:
        print(f"  re-scoring {i + 1}/{n}: trial {trial}", file=sys.stderr, flush=True)

    out = select_design(res, params, x0s, sets, criterion=crit, progress=note)
    sel = out.info["selection"]
    print(f"chosen:      trial {out.trial} (the search's best: trial "
          f"{sel['search_best_trial']}); exact kernel, converged per set:")  # fmt: skip
    names = list(sel["sets"])
    for c in sel["candidates"]:
        per = ", ".join(f"{c['converged ' + nm]}/{sel['sets'][nm]}" for nm in names)
        print(
            f"  {'*' if c['chosen'] else ' '} trial {c['trial']:>4} (rank {c['rank']}): "
            f"{per}; all {c['converged']}/{c['n']}, settle {_fmt_settle(c['mean_settle'])} s"
        )
    return out
