"""RealAIGym (``dfki-ric-underactuated-lab/double_pendulum``) on this package's plant.

- :mod:`~acrobot.analysis.realaigym.scoring`: their swing-up criteria and Real AI Scores
  as pure functions on a recorded trajectory, their CSV layout, the replay of a record and
  their published tables;
- :mod:`~acrobot.analysis.realaigym.protocols`: their simulation leaderboard
  (:func:`leaderboard_run`) and global-policy test (:func:`global_policy`);
- :mod:`~acrobot.analysis.realaigym.entries`: our entries (:func:`make_entry`) and the
  tables of ours beside theirs.

Every public name of the three modules is importable from here.
"""

from __future__ import annotations

from .entries import (
    ENTRIES,
    ILQR,
    TUNED_SPONG,
    global_table,
    leaderboard_table,
    make_entry,
)
from .protocols import (
    X0_HANGING,
    GlobalPolicyConfig,
    GlobalPolicyResult,
    LeaderboardRun,
    draw_resets,
    global_policy,
    leaderboard_run,
)
from .scoring import (
    CRITERIA,
    HEIGHT,
    PUBLISHED,
    SCORES,
    T_FINAL,
    UNIT_NOTES,
    Criteria,
    Replay,
    ScoreSpec,
    Trajectory,
    as_trajectory,
    criteria,
    energy,
    integrated_torque,
    is_up,
    max_tau,
    number_of_swingups,
    read_csv,
    read_csv_text,
    read_leaderboard,
    real_ai_score,
    replay,
    swingup_time,
    table_header,
    table_row,
    tip_height,
    to_csv_text,
    torque_cost,
    torque_smoothness,
    uptime,
    velocity_cost,
)

__all__ = [
    "CRITERIA",
    "UNIT_NOTES",
    "SCORES",
    "ScoreSpec",
    "Trajectory",
    "as_trajectory",
    "Criteria",
    "read_csv",
    "read_csv_text",
    "to_csv_text",
    "tip_height",
    "is_up",
    "swingup_time",
    "energy",
    "max_tau",
    "integrated_torque",
    "torque_cost",
    "torque_smoothness",
    "velocity_cost",
    "uptime",
    "number_of_swingups",
    "criteria",
    "real_ai_score",
    "table_row",
    "table_header",
    "read_leaderboard",
    "PUBLISHED",
    "Replay",
    "replay",
    "HEIGHT",
    "T_FINAL",
    "LeaderboardRun",
    "leaderboard_run",
    "GlobalPolicyConfig",
    "GlobalPolicyResult",
    "draw_resets",
    "global_policy",
    "X0_HANGING",
    "TUNED_SPONG",
    "ILQR",
    "ENTRIES",
    "make_entry",
    "leaderboard_table",
    "global_table",
]
