r"""Choosing the design of a search: the best trials re-scored on held-out initial states.

A search (:func:`acrobot.analysis.tune.tune_design`) ranks its trials on one design set, for
example the 24² torus at rest. Near the end of a good search many trials converge from every
design state, and the ranking between them is then decided by the mean settle time alone: a
criterion that says nothing about the states the search never saw. On the paper's plant
(500 N m, CMA-ES seed 0) ten trials reach ≥ 99 % of the 24² torus; the fastest one to settle
converges from only 91.5 % of the 37² slice at (θ̇p, θ̇a) = (3, 0) rad/s, while others of the
ten converge from all of it.

:func:`select_design` is the usual remedy of model selection: it re-scores the best
``top`` trials of the search **with the exact kernel** on the design set together with
*validation sets* that the search did not use (:func:`validation_states`: the four
velocity slices of :func:`~acrobot.analysis.almost_global.verify_design` on the design
set's grid, and/or a seeded random 4-D sample drawn with another seed than the
verification's), and chooses by :attr:`~acrobot.analysis.tune.Score.key` on the union of
all those states: the most converged states, then the shortest mean settle time, then the
lowest peak torque, then the earlier trial. The search itself is unchanged (same seed, same
trials); only the choice among its best trials uses more states. The verification
(:func:`~acrobot.analysis.almost_global.verify_design`) runs on finer grids (73²) and on its
own random sample, so it stays a test on states neither step used.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..criteria import ConvergenceCriterion
from ..params import AcrobotParams
from .almost_global import SLICE_RATES, random_states, torus_states
from .tune import Score, TuneResult, evaluate

__all__ = ["SLICE_RATES", "VALIDATION_KINDS", "combine", "select_design", "validation_states"]

#: The kinds of validation set of :func:`validation_states`.
VALIDATION_KINDS: tuple[str, ...] = ("slices", "random")
#: Seed of the random validation sample (the verification's random set uses seed 0).
VALIDATION_SEED = 1


def validation_states(
    kinds: Sequence[str], n: int, rate_max: float = 3.0
) -> Mapping[str, np.ndarray]:
    """Held-out initial states to choose a design with.

    Parameters
    ----------
    kinds : sequence of {"slices", "random"}
        ``"slices"``: the ``n × n`` torus at each rate pair of :data:`SLICE_RATES`;
        ``"random"``: ``n²`` states, angles uniform on the torus and rates uniform in
        ``[−rate_max, rate_max]`` rad/s, seed :data:`VALIDATION_SEED`.
    n : int
        Points per angle (the design torus's ``n``), at least 1.
    rate_max : float
        Largest rate of the random sample [rad/s].

    Returns
    -------
    mapping of str to ndarray, shape (M, 4)
        One named set per slice or sample [rad, rad/s].
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"validation sets need n >= 1 points per angle, got {n!r}")
    out: dict[str, Any] = {}
    for kind in kinds:
        if kind == "slices":
            for rp, ra in SLICE_RATES:
                out[f"slice {n}² ({rp:g}, {ra:g}) rad/s"] = torus_states(int(n), (rp, ra))
        elif kind == "random":
            name = f"random {n * n} (|θ̇| ≤ {rate_max:g} rad/s, seed {VALIDATION_SEED})"
            out[name] = random_states(int(n) * int(n), rate_max, VALIDATION_SEED)
        else:
            raise ValueError(
                f"unknown validation set {kind!r} (choose {' or '.join(VALIDATION_KINDS)})"
            )
    return out


def select_design(
    result: TuneResult,
    params: AcrobotParams,
    x0s: np.ndarray,
    validation: Mapping[str, np.ndarray],
    *,
    top: int | None = None,
    criterion: ConvergenceCriterion | None = None,
    workers: int | None = None,
    progress: Any = None,
) -> TuneResult:
    """Choose among the best trials of a search by their exact scores on more states.

    Parameters
    ----------
    result : TuneResult
        A finished search (:func:`~acrobot.analysis.tune.tune_design`).
    params : AcrobotParams
        The plant of the search.
    x0s : ndarray, shape (N, 4)
        The search's design set [rad, rad/s].
    validation : dict of str to ndarray, shape (M, 4)
        Named held-out sets, e.g. :func:`validation_states`.
    top : int, optional
        How many of the search's best trials to re-score (default all of
        :attr:`~acrobot.analysis.tune.TuneResult.top`).
    criterion : ConvergenceCriterion, optional
        The search's criterion (default: the default criterion).
    workers : int, optional
        Threads of the batch engine.
    progress : callable, optional
        Called as ``progress(i, n, trial)`` before each candidate.

    Returns
    -------
    TuneResult
        ``result`` with the chosen trial's ``values``, scores and ``trial`` (its scores are
        the exact kernel's on the design set), ``top`` reordered with the chosen row first,
        and ``info["selection"]``: the rule, the sets and one row per candidate (its search
        rank, trial, the converged count on the design set and on each validation set, the
        union's count, mean settle [s] and peak torque [N m], and whether it was chosen).
    """
    p = result.info["problem"]
    rows = list(result.top if top is None else result.top[: max(1, int(top))])
    sets = {"design set": np.asarray(x0s, dtype=float), **dict(validation)}
    crit = ConvergenceCriterion() if criterion is None else criterion
    table = []
    for i, r in enumerate(rows):
        if progress is not None:
            progress(i, len(rows), r["trial"])
        scores = {nm: evaluate(p["family"], params, r["values"], x0, p["t_final"], p["dt"],
                               crit, p["torque_limit"], p["options"], workers,
                               graded=nm == "design set")
                  for nm, x0 in sets.items()}  # fmt: skip
        sc = combine(list(scores.values()), p["dt"])
        table.append({
            "rank": r["rank"], "trial": r["trial"],
            **{f"converged {nm}": s.converged for nm, s in scores.items()},
            "converged": sc.converged, "n": sc.n, "fraction": sc.fraction,
            "mean_settle": sc.mean_settle, "max_torque": sc.max_torque,
            "_key": (*sc.key, r["trial"]), "_row": r, "_design": scores["design set"],
        })  # fmt: skip
    best = min(table, key=lambda t: t["_key"])
    chosen, design = best["_row"], best["_design"]
    new_row = dict(chosen, converged=design.converged, n=design.n, fraction=design.fraction,
                   closeness=design.closeness, mean_settle=design.mean_settle,
                   max_torque=design.max_torque, diverged=design.diverged,
                   helicopter=design.helicopter)  # fmt: skip
    others = [r for r in result.top if r["trial"] != chosen["trial"]]
    for t in table:
        t["chosen"] = t is best
        del t["_key"], t["_row"], t["_design"]
    info = dict(result.info)
    info["selection"] = {
        "rule": "the search's best trials re-scored with the exact kernel on the design set "
        "and the validation sets; chosen by most converged over their union, then mean "
        "settle time, then peak torque, then trial number",
        "sets": {nm: len(x0) for nm, x0 in sets.items()},
        "search_best_trial": result.trial,
        "candidates": table,
    }
    return dataclasses.replace(
        result,
        values=dict(chosen["values"]),
        gains=tuple(chosen.get("gains", ())),
        fraction=design.fraction,
        converged=design.converged,
        n_states=design.n,
        mean_settle=design.mean_settle,
        max_torque=design.max_torque,
        value=design.graded_value if p["objective"] == "graded" else design.value,
        trial=chosen["trial"],
        top=[new_row, *others],
        info=info,
    )


def combine(scores: Sequence[Score], dt: float) -> Score:
    """One :class:`~acrobot.analysis.tune.Score` of several sets run with the same ``t_final``
    and step ``dt`` [s]: counts and settle steps summed, the peak torque the largest."""
    if not scores:
        raise ValueError("nothing to combine")
    steps = {s.steps for s in scores}
    if len(steps) != 1:
        raise ValueError(f"scores of runs of different lengths: {sorted(steps)} steps")
    k = sum(s.converged for s in scores)
    settle = sum(s.settle_steps for s in scores)
    return Score(
        n=sum(s.n for s in scores),
        converged=k,
        settle_steps=settle,
        steps=steps.pop(),
        mean_settle=settle * dt / k if k else float("nan"),
        max_torque=max(s.max_torque for s in scores),
        diverged=sum(s.diverged for s in scores),
        helicopter=sum(s.helicopter for s in scores),
    )
