"""Our entries in RealAIGym's tables: the controllers (:func:`make_entry`), their tuned
settings, and the tables that put our runs beside their published rows.

The runs come from :mod:`acrobot.analysis.realaigym.protocols` and the cells from
:mod:`acrobot.analysis.realaigym.scoring`.
"""

from __future__ import annotations

from typing import Any

from ...controllers.base import Controller
from ...controllers.planning import planned_swingup
from ...controllers.spong import SpongSwingUp
from ...params import AcrobotParams
from . import scoring as rg
from .protocols import GlobalPolicyResult, LeaderboardRun, leaderboard_run

__all__ = [
    "TUNED_SPONG",
    "ILQR",
    "ENTRIES",
    "make_entry",
    "leaderboard_table",
    "global_table",
]


# ----------------------------------------------------------------------- our entries
#: Gains of :class:`~acrobot.controllers.spong.SpongSwingUp` tuned for their plant, per
#: score version: Optuna TPE searches (``multivariate=True``; log-uniform ranges k_e
#: 0.01–1000, k_p 1–1000, k_d 0.001–100, threshold 0.1–1e5, R 0.01–100, uniform torque_limit
#: 0.5–6 N m; Q = diag(10, 10, 1, 1)), rounded to 4 digits. v1, v2: maximising the
#: version's score of :func:`leaderboard_run` on ``AcrobotParams.realaigym(version)``
#: (1500 and 1200 + 1600 trials); v3: maximising the mean :func:`global_policy` score of
#: 16 episodes (seed 1000; 250 trials), then of 24 episodes (seed 2000; 400 trials) on the
#: v2 plant; reported on other seeds.
TUNED_SPONG: dict[str, dict[str, Any]] = {
    "v1": {"k_e": 1.961, "k_p": 32.27, "k_d": 33.48, "threshold": 13.32, "torque_limit": 2.327,
           "R": 0.2103},
    "v2": {"k_e": 2.088, "k_p": 30.25, "k_d": 63.77, "threshold": 12.47, "torque_limit": 1.937,
           "R": 11.11},
    "v3": {"k_e": 0.4573, "k_p": 19.60, "k_d": 6.048, "threshold": 183.6, "torque_limit": 5.998,
           "R": 1.844},
}  # fmt: skip

#: Settings of the ``ilqr`` entry (:func:`acrobot.controllers.planning.planned_swingup`),
#: chosen from a small grid (t_plan 1.6–4 s, r 0.5–16, torque_limit 2–6 N m, four Q) on the v1 and
#: v2 scores; the warm start is the tuned ``spong`` run of the same version.
ILQR: dict[str, Any] = {"t_plan": 3.0, "r": 8.0, "torque_limit": 2.5}

#: Our entries: name -> short description (their table's second column).
ENTRIES: dict[str, str] = {
    "spong": "Spong energy swing-up with collocated PFL, LQR catch; gains tuned for this "
    "plant and score (Optuna)",
    "ilqr": "iLQR plan from hanging (3 s, r = 8, |τ| <= 2.5 N m, warm-started from the tuned "
    "spong run), TVLQR along it, LQR after it",
    "spong-drake": "Spong energy swing-up with collocated PFL, LQR catch; Drake's gains "
    "(k_e 5, k_p 50, k_d 5, threshold 1000), limit 6 N m",
}


def make_entry(name: str, params: AcrobotParams, version: str = "v1") -> Controller:
    """Our controller ``name`` (:data:`ENTRIES`) on the model ``params``; ``spong`` takes
    the gains tuned for ``version`` (``v3``: the global-policy test)."""

    if name == "spong-drake":
        return SpongSwingUp(params, torque_limit=6.0)
    if name == "ilqr":
        if version not in ("v1", "v2"):
            raise ValueError("the ilqr entry is a time-indexed plan from hanging: "
                             "simulation leaderboard (v1, v2) only")  # fmt: skip
        warm = leaderboard_run(params, make_entry("spong", params, version), version)
        n = int(round(ILQR["t_plan"] / warm.trajectory.t[1]))
        return planned_swingup(params, us0=warm.trajectory.u[:n, 1], **ILQR)
    if name == "spong":
        if version not in TUNED_SPONG:
            raise ValueError(f"no tuned spong gains for {version}")
        return SpongSwingUp(params, **TUNED_SPONG[version])
    raise ValueError(f"unknown entry {name!r} (choose from {', '.join(ENTRIES)})")


# ------------------------------------------------------------------ ours beside theirs
def leaderboard_table(
    version: str, runs: dict[str, LeaderboardRun]
) -> tuple[list[str], list[list[str]], str]:
    """Their simulation-leaderboard table for ``version`` with our ``runs`` (entry name ->
    run) beside their published rows (:data:`acrobot.analysis.realaigym.scoring.PUBLISHED`), sorted
    by score. Returns ``(header, rows, source of the published rows)``; cells are strings
    as their table prints them (:func:`acrobot.analysis.realaigym.scoring.table_row`)."""
    header = ["Controller", "Source", *rg.table_header(version), "Username"]
    ours = [[name, "this package", *rg.table_row(run.criteria, version), "acrobot"]
            for name, run in runs.items()]  # fmt: skip
    source, pub = rg.PUBLISHED[version]
    theirs = [[name, "published", *cells, user] for name, _e, user, cells in pub]
    return header, sorted(ours + theirs, key=lambda r: -float(r[-2])), source


def global_table(
    params: AcrobotParams, results: dict[str, GlobalPolicyResult]
) -> tuple[list[str], list[list[str]], str]:
    """The global-policy table: our ``results`` (entry name -> episodes; mean, spread,
    swing-ups of episode 0) beside their published single episodes (ICRA 2025), sorted by
    score. Returns ``(header, rows, source of the published rows)``."""
    header = ["Controller", "Source", "Episodes", "#swingups", "Uptime [s]", "RealAI Score",
              "Score std", "Score min", "Score max", "Username"]  # fmt: skip
    ours = []
    for name, res in results.items():
        n_up = rg.number_of_swingups(params, res.record)
        ours.append([name, "this package", str(res.score.size), f"{n_up} (episode 0)",
                     str(round(float(res.uptime.mean()), 3)), str(round(res.mean, 3)),
                     str(round(res.std, 3)), str(round(float(res.score.min()), 3)),
                     str(round(float(res.score.max()), 3)), "acrobot"])  # fmt: skip
    source, pub = rg.PUBLISHED["v3"]
    theirs = [[n, "published", "1", *cells[:3], "", "", "", user] for n, _e, user, cells in pub]
    return header, sorted(ours + theirs, key=lambda r: -float(r[5])), source
