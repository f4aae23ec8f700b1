r"""RealAIGym's swing-up criteria and Real AI Scores, as pure functions on a trajectory.

RealAIGym (``dfki-ric-underactuated-lab/double_pendulum``, module
``double_pendulum.analysis.leaderboard``; tables in ``real_ai_gym_leaderboard``) scores a
swing-up of its acrobot (:meth:`acrobot.params.AcrobotParams.realaigym`) from one recorded
trajectory: samples ``k = 0 … N−1`` of time ``t_k``, state ``x_k`` and the commanded torques
``u_k = (u_shoulder, u_elbow)``, exactly as their ``sim_swingup.csv`` files store them.
Every criterion below is theirs, with their sample pairing (``u_k`` with the step
``x_k → x_{k+1}``; the last torque sample unused), which this module reproduces to the bit
so that their published tables can be recomputed from their published data:

- **swing-up time**: the tip is *up* when its height above the base exceeds
  ``height · (lp + la)`` (``height = 0.9``: 0.45 m). Scanning back from sample ``N − 2``
  (their loop skips the last sample) to sample 1, the time is ``t_i`` of the earliest ``i``
  of the unbroken run of up samples that reaches ``N − 2``; ``t_{N−1}`` if sample ``N − 2``
  is not up. ``inf`` if the record ends before ``0.99 t_final``;
- **success**: ``swing-up time < t_{N−1}`` (1 or 0);
- **energy**: ``Σ_{k<N−1} Σ_j |u_{j,k} (q_{j,k+1} − q_{j,k})|`` [J];
- **max torque**: ``max |u|`` over both joints and all samples [N m];
- **integrated torque**: ``Σ_{k<N−1} (|u_{1,k}| + |u_{2,k}|) Δt_k`` [N m s];
- **torque cost**: ``Σ_{k<N−1} u_kᵀ R u_k Δt_k``, ``R = I`` [N² m² s];
- **torque smoothness**: ``std(Δu_1) + std(Δu_2)`` (population std of the sample-to-sample
  changes) [N m];
- **velocity cost**: ``Σ_{k<N−1} q̇_kᵀ Q q̇_k Δt_k``, ``Q = I`` [rad² / s];
- **uptime**: ``Σ_k Δt_k [up_k]`` with ``Δt_0 = t_0`` (their ``np.diff(T, prepend=0)``) [s];
- **number of swing-ups**: rising edges of *up* more than 1 s after the last counted one.

Scores (:data:`SCORES`, weights ``w`` and normalisations ``n`` of their
``leaderboard/acrobot/simulation_v*/calculate_leaderboard_score.py``):

- ``v1``: ``S = success · (1 − Σ_i w_i c_i / n_i)`` over the seven criteria;
- ``v2``: ``S = success · (1 − (1/m) Σ_i tanh(π w_i c_i / n_i))`` with ``m`` the number of
  non-zero weights (5: max and integrated torque dropped). The ``π`` is in their code; the
  leaderboard's Markdown page prints the formula without it (the code is what made the
  table, ``tests/test_realaigym.py``);
- ``v3`` (global policy): ``S = uptime / t_final``.

Angles here are this package's (``θp = q1 − π``, not wrapped, so that differences of
samples are theirs); :func:`read_csv` converts at the edge.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...integrate import steps
from ...params import AcrobotParams
from ...records import Record
from .trajectory import (  # the trajectory type their criteria score, re-exported here
    Trajectory,
    as_trajectory,
    read_csv,
    read_csv_text,
    to_csv_text,
)

if TYPE_CHECKING:  # pragma: no cover
    from ...simulate import Trajectory as Run

__all__ = [
    "HEIGHT",
    "T_FINAL",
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
]

#: Height of the threshold line as a fraction of ``lp + la`` (their ``height=0.9``).
HEIGHT = 0.9
#: Record length the scores assume [s] (their ``t_final``).
T_FINAL = 10.0

#: Criterion names in their order, with their column titles.
CRITERIA: dict[str, str] = {
    "swingup_time": "Swingup Time [s]",
    "energy": "Energy [J]",
    "max_tau": "Max. Torque [Nm]",
    "integ_tau": "Integrated Torque [Nms]",
    "tau_cost": "Torque Cost[N²m²]",
    "tau_smoothness": "Torque Smoothness [Nm]",
    "velocity_cost": "Velocity Cost [m²/s²]",  # their title; the quantity is in rad²/s
}
#: What their column titles' units are, where the title is not (printed below the tables).
UNIT_NOTES: dict[str, str] = {
    "velocity_cost": "Velocity Cost is Σ q̇ᵀq̇ Δt in rad²/s (their column title says m²/s²)",
}
#: Decimals their tables print (``str(round(c, d))``).
_DIGITS = {k: 2 for k in CRITERIA} | {"tau_smoothness": 3}


@dataclass(frozen=True, slots=True)
class ScoreSpec:
    """Weights and normalisations of one Real AI Score version (their
    ``calculate_leaderboard_score.py``); ``formula`` is ``"linear"``, ``"tanh"`` or
    ``"uptime"``."""

    formula: str
    weights: Mapping[str, float]
    normalize: Mapping[str, float]


SCORES: dict[str, ScoreSpec] = {
    # leaderboard/acrobot/simulation_v1/calculate_leaderboard_score.py
    "v1": ScoreSpec(
        "linear",
        {"swingup_time": 0.2, "max_tau": 0.1, "energy": 0.1, "integ_tau": 0.1,
         "tau_cost": 0.1, "tau_smoothness": 0.2, "velocity_cost": 0.2},
        {"swingup_time": 10.0, "max_tau": 6.0, "energy": 100.0, "integ_tau": 60.0,
         "tau_cost": 360.0, "tau_smoothness": 12.0, "velocity_cost": 1000.0},
    ),
    # leaderboard/acrobot/simulation_v2/calculate_leaderboard_score.py
    "v2": ScoreSpec(
        "tanh",
        {"swingup_time": 1.0, "max_tau": 0.0, "energy": 1.0, "integ_tau": 0.0,
         "tau_cost": 1.0, "tau_smoothness": 1.0, "velocity_cost": 1.0},
        {"swingup_time": 20.0, "max_tau": 1.0, "energy": 60.0, "integ_tau": 1.0,
         "tau_cost": 20.0, "tau_smoothness": 0.1, "velocity_cost": 400.0},
    ),
    # leaderboard/acrobot/simulation_v3/calculate_leaderboard_score.py (t_final = 60 s)
    "v3": ScoreSpec("uptime", {"uptime": 1.0}, {"uptime": 60.0}),
}  # fmt: skip


def tip_height(params: AcrobotParams, x: np.ndarray) -> np.ndarray:
    """Height of the tip above the base [m], ``lp cos θp + la cos(θp + θa)``; x (N, 4)."""
    x = np.atleast_2d(x)
    return params.lp * np.cos(x[:, 0]) + params.la * np.cos(x[:, 0] + x[:, 1])


def is_up(params: AcrobotParams, x: np.ndarray, height: float = HEIGHT) -> np.ndarray:
    """Whether the tip is strictly above ``height · (lp + la)``, shape (N,)."""
    return tip_height(params, x) > height * (params.lp + params.la)


def swingup_time(
    params: AcrobotParams, traj: Trajectory | Run, height: float = HEIGHT, t_final: float = T_FINAL
) -> float:
    """Their swing-up time with ``has_to_stay=True`` [s] (see the module docstring)."""
    traj = as_trajectory(traj)
    t = traj.t
    if t[-1] < 0.99 * t_final:
        return math.inf
    up = is_up(params, traj.x, height)
    n = len(up)
    if not up[n - 2]:
        return float(t[n - 1])
    downs = np.flatnonzero(~up[1 : n - 1])  # their loop runs i = n-2 … 1
    return float(t[downs[-1] + 2] if downs.size else t[1])


def energy(traj: Trajectory | Run) -> float:
    """``Σ_j Σ_{k<N−1} |u_{j,k} Δq_{j,k}|`` [J]."""
    traj = as_trajectory(traj)
    dq = np.diff(traj.x[:, :2], axis=0)
    return float(
        np.sum(np.abs(dq[:, 0] * traj.u[:-1, 0])) + np.sum(np.abs(dq[:, 1] * traj.u[:-1, 1]))
    )


def max_tau(traj: Trajectory | Run) -> float:
    """``max |u|`` over both joints [N m]."""
    traj = as_trajectory(traj)
    return float(np.max(np.abs(traj.u)))


def integrated_torque(traj: Trajectory | Run) -> float:
    """``Σ_j Σ_{k<N−1} |u_{j,k}| Δt_k`` [N m s]."""
    traj = as_trajectory(traj)
    dt = np.diff(traj.t)
    return float(np.sum(np.abs(traj.u[:-1, 0]) * dt) + np.sum(np.abs(traj.u[:-1, 1]) * dt))


def torque_cost(traj: Trajectory | Run) -> float:
    """``Σ_{k<N−1} u_kᵀ u_k Δt_k`` [N² m² s] (their ``R = I``)."""
    traj = as_trajectory(traj)
    u = traj.u[:-1]
    return float(np.einsum("ij,i,jk,ik", u, np.diff(traj.t), np.eye(2), u))


def torque_smoothness(traj: Trajectory | Run) -> float:
    """``std(Δu_1) + std(Δu_2)`` [N m]."""
    traj = as_trajectory(traj)
    return float(np.std(np.diff(traj.u[:, 0])) + np.std(np.diff(traj.u[:, 1])))


def velocity_cost(traj: Trajectory | Run) -> float:
    """``Σ_{k<N−1} q̇_kᵀ q̇_k Δt_k`` [rad²/s] (their ``Q = I``)."""
    traj = as_trajectory(traj)
    v = traj.x[:-1, 2:]
    return float(np.einsum("ij,i,jk,ik", v, np.diff(traj.t), np.eye(2), v))


def uptime(params: AcrobotParams, traj: Trajectory | Run, height: float = HEIGHT) -> float:
    """Time with the tip up [s], ``Σ Δt_k [up_k]`` with ``Δt_0 = t_0``."""
    traj = as_trajectory(traj)
    dt = np.diff(traj.t, prepend=0.0)
    return float(np.sum(dt[is_up(params, traj.x, height)]))


def number_of_swingups(
    params: AcrobotParams, traj: Trajectory | Run, height: float = HEIGHT, deadtime: float = 1.0
) -> int:
    """Rising edges of *up* more than ``deadtime`` [s] after the last counted one."""
    traj = as_trajectory(traj)
    up = is_up(params, traj.x, height)
    rising = np.flatnonzero(up & ~np.concatenate([[False], up[:-1]]))
    last, n = -deadtime, 0
    for i in rising:
        if traj.t[i] - last > deadtime:
            n, last = n + 1, traj.t[i]
    return n


@dataclass(frozen=True, slots=True, repr=False)
class Criteria(Record):
    """Every criterion of one trajectory (units as in the module docstring)."""

    success: int
    swingup_time: float
    energy: float
    max_tau: float
    integ_tau: float
    tau_cost: float
    tau_smoothness: float
    velocity_cost: float
    uptime: float
    number_of_swingups: int

    def to_dict(self) -> dict[str, float]:
        """The fields as a plain dict."""
        return asdict(self)


def criteria(
    params: AcrobotParams, traj: Trajectory | Run, height: float = HEIGHT, t_final: float = T_FINAL
) -> Criteria:
    """All criteria of ``traj`` on the plant ``params`` (only its lengths matter)."""
    traj = as_trajectory(traj)
    ts = swingup_time(params, traj, height, t_final)
    return Criteria(
        success=int(ts < traj.t[-1]),
        swingup_time=ts,
        energy=energy(traj),
        max_tau=max_tau(traj),
        integ_tau=integrated_torque(traj),
        tau_cost=torque_cost(traj),
        tau_smoothness=torque_smoothness(traj),
        velocity_cost=velocity_cost(traj),
        uptime=uptime(params, traj, height),
        number_of_swingups=number_of_swingups(params, traj, height),
    )


def real_ai_score(c: Criteria, version: str = "v1") -> float:
    """The Real AI Score of version ``version`` (:data:`SCORES`), in their arithmetic order."""
    try:
        spec = SCORES[version]
    except KeyError:
        raise ValueError(
            f"unknown score version {version!r} (choose from {', '.join(SCORES)})"
        ) from None
    w, n = spec.weights, spec.normalize
    if spec.formula == "uptime":
        return w["uptime"] * c.uptime / n["uptime"]
    vals = {k: getattr(c, k) for k in CRITERIA}
    if spec.formula == "linear":
        penalty = 0.0
        for k in CRITERIA:
            if w[k] != 0.0:
                penalty += w[k] * vals[k] / n[k]
        return c.success * (1.0 - penalty)
    m = sum(1 for v in w.values() if v != 0.0)
    s = 0.0
    for k in ("swingup_time", "max_tau", "energy", "integ_tau", "tau_cost",
              "tau_smoothness", "velocity_cost"):  # fmt: skip
        s += float(np.tanh(np.pi * w[k] * vals[k] / n[k]))
    return c.success * (1.0 - 1.0 / m * s)


def table_header(version: str = "v1") -> list[str]:
    """Their table's criterion columns for ``version``: success, the weighted criteria,
    score."""
    w = SCORES[version].weights
    if SCORES[version].formula == "uptime":
        return ["#swingups", "Uptime [s]", "RealAI Score"]
    order = ("swingup_time", "energy", "max_tau", "integ_tau", "tau_cost", "tau_smoothness",
             "velocity_cost")  # fmt: skip
    return ["Swingup Success"] + [CRITERIA[k] for k in order if w[k] != 0.0] + ["RealAI Score"]


def table_row(c: Criteria, version: str = "v1", n_runs: int = 1) -> list[str]:
    """The cells their table prints for one entry (``str(round(value, digits))``), in the
    order of :func:`table_header`."""
    spec = SCORES[version]
    score = real_ai_score(c, version)
    if spec.formula == "uptime":
        return [str(c.number_of_swingups), str(round(c.uptime, 3)), str(round(score, 3))]
    order = ("swingup_time", "energy", "max_tau", "integ_tau", "tau_cost", "tau_smoothness",
             "velocity_cost")  # fmt: skip
    cells = [f"{c.success}/{n_runs}"]
    cells += [str(round(getattr(c, k), _DIGITS[k])) for k in order if spec.weights[k] != 0.0]
    return cells + [str(round(score, 3))]


def read_leaderboard(text: str) -> list[dict[str, str]]:
    """Rows of one of their leaderboard CSVs (``Controller``'s Markdown link reduced to its
    text, and an ``entry`` key with the data folder name, e.g. ``ilqr_tvlqr``)."""
    out = []
    for row in csv.DictReader(io.StringIO(text)):
        name = row.get("Controller", "")
        entry = ""
        if name.startswith("[") and "](" in name:
            link = name[name.index("](") + 2 : -1]
            entry = link.rstrip("/").split("/")[-2] if "/" in link else ""
            name = name[1 : name.index("](")]
        out.append(dict(row, Controller=name, entry=entry))
    return out


# ------------------------------------------------------------------------- replay
@dataclass(frozen=True, repr=False)
class Replay(Record):
    """Our plant driven by a recorded torque sequence, beside the record.

    Attributes
    ----------
    t : ndarray, shape (n + 1,)
        Sample times [s], ``k dt`` from 0.
    x_record, x_ours : ndarray, shape (n + 1, 4)
        Their recorded states and ours (this package's convention).
    error : ndarray, shape (n + 1, 4)
        ``x_ours − x_record``, angles wrapped to (−π, π].
    pairing : str
        ``"start"``: the torque of row ``k`` was applied over ``[t_k, t_{k+1}]``;
        ``"end"``: over ``[t_{k−1}, t_k]`` (files that start at ``t = dt``).
    """

    t: np.ndarray
    x_record: np.ndarray
    x_ours: np.ndarray
    error: np.ndarray
    pairing: str

    def max_error(self, until: float) -> float:
        """Largest ``|error|`` over all four components up to time ``until`` [s]."""
        return float(np.max(np.abs(self.error[self.t <= until + 1e-12])))


def replay(
    params: AcrobotParams,
    traj: Trajectory | Run,
    t_final: float,
    x0: Sequence[float] = (-math.pi, 0.0, 0.0, 0.0),
) -> Replay:
    """Drive ``params`` with the recorded elbow torques of ``traj`` (RK4, torque held over
    each step, step = the record's) from the recorded initial state and compare.

    Their simulator records ``(t_k, x_k, u_k)`` with ``u_k`` applied from ``x_k``, but the
    leaderboard v1 files lost the first row (they start at ``t = dt``, with the torque of
    the step that *ends* there); for those the start is ``x0`` (their protocol's hanging
    rest, here ``θp = −π``) and the pairing ``"end"``.
    """
    traj = as_trajectory(traj)
    from ...conventions import wrap_angle
    from ...simulate import simulate

    dt = float(traj.t[1] - traj.t[0])
    if traj.t[0] > 0.5 * dt:
        pairing = "end"
        t = np.concatenate([[0.0], traj.t])
        xr = np.vstack([np.asarray(x0, float), traj.x])
        ua = np.concatenate([traj.u[:1, 1], traj.u[:, 1]])
        shift = 1
    else:
        pairing, t, xr, ua, shift = "start", traj.t, traj.x, traj.u[:, 1], 0
    n = min(steps(t_final, dt), len(t) - 1)

    def recorded(tk: float, _x: np.ndarray) -> float:
        return float(ua[min(int(round(tk / dt)) + shift, len(ua) - 1)])

    ours = simulate(params, recorded, xr[0], n * dt, dt, method="rk4").x
    err = ours - xr[: n + 1]
    err[:, :2] = wrap_angle(err[:, :2])
    return Replay(t=t[: n + 1], x_record=xr[: n + 1], x_ours=ours, error=err, pairing=pairing)


# ------------------------------------------------------------------- published tables
#: Their published tables, per score version: ``(source, rows)`` with rows ``(controller,
#: data folder, username, cells in the order of table_header(version))``, copied from
#: ``dfki-ric-underactuated-lab/real_ai_gym_leaderboard`` (``tests/test_realaigym.py``
#: checks them against the CSV files of ``tests/data/realaigym/``).
PUBLISHED: dict[str, tuple[str, tuple[tuple[str, str, str, tuple[str, ...]], ...]]] = {
    "v1": (
        "real_ai_gym_leaderboard@f398b99:archived_leaderboards/"
        "acrobot_simulation_performance_leaderboard_v1.csv",
        (
            ("iLQR MPC stabilization", "ilqr_ilqrmpc_lqr", "fwiebe",
             ("1/1", "4.15", "10.8", "4.47", "2.61", "2.34", "0.076", "99.12", "0.806")),
            ("TVLQR", "ilqr_tvlqr", "fwiebe",
             ("1/1", "3.98", "10.92", "5.0", "2.27", "2.47", "0.077", "100.34", "0.8")),
            ("SAC LQR", "sac_lqr", "chiniklas",
             ("1/1", "1.55", "24.86", "4.98", "3.72", "10.32", "0.558", "158.35", "0.811")),
            ("iLQR Riccati Gains", "ilqr_riccati_lqr", "fwiebe",
             ("1/1", "4.15", "10.69", "3.01", "2.35", "2.2", "0.013", "99.16", "0.831")),
            ("mcpilco", "mcpilco", "turcato-niccolo",
             ("1/1", "1.1", "9.81", "2.82", "1.27", "2.27", "0.057", "242.44", "0.869")),
            ("Energy PFL", "pflcol_lqr", "fwiebe",
             ("1/1", "4.12", "29.01", "5.0", "7.12", "18.79", "0.251", "280.81", "0.728")),
            ("iLQR MPC", "ilqrfree", "fwiebe",
             ("1/1", "1.47", "29.62", "6.0", "3.47", "12.16", "0.046", "175.52", "0.796")),
        ),
    ),
    "v2": (
        "real_ai_gym_leaderboard@f398b99:leaderboards/"
        "acrobot_simulation_performance_leaderboard_v2.csv",
        (
            ("mcpilco", "mcpilco", "turcato-niccolo",
             ("1/1", "1.45", "19.43", "3.22", "0.097", "253.59", "0.316")),
            ("History SAC", "history_sac", "tfaust",
             ("1/1", "1.0", "8.08", "1.8", "0.01", "88.5", "0.655")),
            ("TVLQR", "ilqr_tvlqr", "fwiebe",
             ("1/1", "4.05", "10.43", "1.87", "0.016", "105.83", "0.504")),
            ("AR-EAPO", "ar_eapo", "rnilva",
             ("1/1", "1.39", "8.32", "1.52", "0.008", "117.96", "0.633")),
            ("iLQR Riccati Gains", "ilqr_riccati_lqr", "fwiebe",
             ("1/1", "4.04", "10.55", "1.98", "0.067", "106.49", "0.396")),
            ("evolsac", "evolsac", "AlbertoSinigaglia",
             ("1/1", "0.96", "9.26", "2.71", "0.03", "96.56", "0.524")),
            ("iLQR MPC stabilization", "ilqr_ilqrmpc_lqr", "fwiebe",
             ("1/1", "4.86", "11.54", "2.68", "0.096", "110.4", "0.345")),
        ),
    ),
    "v3": (
        "real_ai_gym_leaderboard@15976d6:leaderboards/icra2025/"
        "ICRA_2025_acrobot_simulation_results.csv",
        (
            ("mcpilco", "mcpilco", "turcato-niccolo", ("34", "18.408", "0.307")),
            ("VIMPPI", "vimppi", "adk", ("16", "38.882", "0.648")),
            ("AcadosMpc", "acados_mpc", "maranderine", ("21", "37.798", "0.63")),
            ("AR-EAPO", "ar_eapo", "rnilva", ("21", "39.484", "0.658")),
            ("prx_analytical", "prx_acrobot_analytical", "garygra", ("14", "7.002", "0.117")),
        ),
    ),
}  # fmt: skip
