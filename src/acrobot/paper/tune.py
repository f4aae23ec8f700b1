"""Section "Gains tuned for the whole range": the paper's "controller design problem".

End of sec. III: "The Acrobot controller design problem is then reduced to determining the
range of initial Acrobot joint conditions we want to design for and selecting the set of
gains". :func:`section_tune` runs :func:`~acrobot.analysis.tune.tune_gains` over the whole
range of initial states, per variant; its gains are the "tuned" gain sets of the basin
sections.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.basin import engine_digest
from ..controllers.com_sip import PAPER_GAINS
from ..criteria import ConvergenceCriterion
from ..params import AcrobotParams
from . import markdown as md
from .config import VARIANT_NAMES, ReproConfig
from .section import Section, SectionSpec
from .stores import tune_storage

__all__ = ["section_tune", "SPEC"]

_HEADERS = [
    "variant",
    "best gains (Kpθ, Kdθ, Kpr, Kdr)",
    "converged",
    "mean settle [s]",
    "peak torque [N m]",
    "printed gains: converged",
    "printed: peak torque [N m]",
    "trials converging anywhere",
]


def _design(cfg: ReproConfig) -> np.ndarray:
    from ..analysis.tune import design_set

    rate = math.degrees(3.0)  # ±3 rad/s, in the deg/s of design_set
    return design_set(
        "random",
        (-180.0, 180.0),
        (-180.0, 180.0),
        (-rate, rate),
        (-rate, rate),
        n=cfg.tune_states,
        seed=cfg.tune_seed,
    )


def section_tune(cfg: ReproConfig, params: AcrobotParams, stores: Path | None = None) -> Section:
    """The gains :func:`~acrobot.analysis.tune.tune_gains` finds over the whole range.

    Design set: ``cfg.tune_states`` random states, θp, θa over [-180°, 180°], rates within
    ±3 rad/s (seed ``cfg.tune_seed``); ``cfg.tune_budget`` trials of ``cfg.tune_t`` s, the
    project's default criterion, the printed gains as the reference trial. One study per
    variant, kept (resumable) in ``stores/tune-<variant>-<hash>.db`` when ``stores`` is given.
    """
    from ..analysis.tune import tune_gains
    from ..viz.tune import plot_histories

    x0s = _design(cfg)
    results = {}
    for variant in VARIANT_NAMES:
        key = [variant, x0s.tolist(), cfg.tune_t, cfg.dt, cfg.tune_seed, params.to_dict()]
        results[variant] = tune_gains(
            params,
            x0s,
            cfg.tune_budget,
            seed=cfg.tune_seed,
            variant=variant,
            t_final=cfg.tune_t,
            dt=cfg.dt,
            storage=tune_storage(stores, variant, [*key, engine_digest()]),
            study_name=f"reproduce-{variant}",
        )
    rows = []
    data: dict[str, Any] = {"gains": {}, "design": x0s, "results": {}}
    for variant, r in results.items():
        ref = r.reference or {}
        positive = int(np.sum(r.history["fraction"] > 0))
        rows.append(
            [
                variant,
                md.gains(r.gains),
                f"{r.converged}/{r.n_states}",
                md.g(r.mean_settle),
                md.g(r.max_torque, 4),
                f"{ref.get('converged', 0)}/{r.n_states}",
                md.g(ref.get("max_torque", math.nan), 4),
                f"{positive}/{r.n_trials}",
            ]
        )
        data["gains"][variant] = tuple(r.gains)
        data["results"][variant] = {
            "gains": tuple(r.gains),
            "converged": r.converged,
            "n": r.n_states,
            "positive_trials": positive,
            "n_trials": r.n_trials,
            "max_torque": r.max_torque,
            "ref_converged": ref.get("converged", 0),
        }
    crit = ConvergenceCriterion()
    body = [
        f"`tune_gains` (Optuna TPE, seed {cfg.tune_seed}, {cfg.tune_budget} trials per variant, "
        f"the printed gains {md.gains(PAPER_GAINS)} enqueued as trial 0, every gain searched "
        "over ±2000 in both signs) on a design set of "
        f"{x0s.shape[0]} random initial states (θp, θa uniform over [−180°, 180°], θ̇p, θ̇a "
        f"uniform over ±3 rad/s, seed {cfg.tune_seed}), each run {cfg.tune_t:g} s at dt = "
        f"{cfg.dt:g} s, judged by the project's criterion ({crit.describe()}). Its objective "
        "ranks gain sets by the number of converged states, then mean settle time, then peak "
        "torque: when no trial converges anywhere, the 'best' gains are merely those of the "
        "lowest peak torque. That flatness is a property of this search, not of the plant: "
        "the graded objective of `tune_design` (which also ranks how close the unconverged "
        "runs come to upright) and an LQR catch find designs that do reach upright from "
        "almost the whole torus (section 'What brings the paper's Acrobot to upright')."
        + "".join(
            f" **{v}: {r['positive_trials']} of {r['n_trials']} trials converged from any "
            "design state"
            + (
                ", so its 'tuned' gains only minimise the peak torque.**"
                if r["positive_trials"] == 0
                else ".**"
            )
            for v, r in data["results"].items()
        ),
        "",
        md.table(_HEADERS, rows),
        "",
        md.figure("tune_history.png", "Gain search: converged fraction per trial."),
    ]
    figures = {"tune_history.png": plot_histories(results)}
    return Section("tune", "Gains tuned for the whole range", "\n".join(body), figures, data)


SPEC = SectionSpec("tune", lambda ctx: section_tune(ctx.cfg, ctx.params, ctx.stores))
