r"""RealAIGym's protocols on this package's plant: the simulation leaderboard and the
global-policy test.

**Simulation leaderboard** (:func:`leaderboard_run`; their ``leaderboard/acrobot/
simulation_v1``/``v2``): from hanging at rest, ``t_final = 10`` s, RK4 with the torque held
over steps of ``dt = 2`` ms, the elbow torque clipped to ±6 N m, no shoulder torque; the
trajectory is kept in their recording layout (rows ``k = 0 … N−1``: the state at the start of
step ``k`` and the torque applied over it; the final state is dropped, as their
``save_trajectory`` truncates to the torque record) and scored by
:mod:`acrobot.analysis.realaigym.scoring`.

**Global-policy test** (:func:`global_policy`; their ``simulation_v3`` with
``GlobalPolicyTestingControllerV2(n_disturbances=15, t_max=60, reset_length=0.2,
mpar=mpar_nolim)``): one 60 s run from hanging; at 15 random times the swing-up controller
is switched off and a PID with gravity compensation on **both** joints (their plant in that
test has a 6 N m shoulder limit too) drives the pendulum for 0.2 s towards a random
configuration, after which the controller must swing up again; the score is the uptime
divided by 60 s. The episode mechanics are those of :mod:`acrobot.batch.realaigym`.

Reset distribution (theirs): goal angles ``q1, q2`` uniform on ``[−π, π)`` (their ``q``: 0
hanging; here ``θp = q1 − π``), zero goal rates; reset times ``linspace(T/16, T − T/16, 15)``
plus independent uniform jitter on ``[−1, 1)`` s, ``T = 60`` s. They draw from NumPy's global
generator (the ICRA 2025 table: ``np.random.seed(777)``); here every episode ``i`` draws from
``default_rng(SeedSequence(seed, spawn_key=(i,)))`` in their order and shapes (a
``(151, 4)`` uniform block, then 15 jitters), or, with ``legacy=True``, from
``RandomState(seed + i)`` exactly as their code would right after ``np.random.seed(seed + i)``
(whether their run had consumed draws before constructing the test controller is not
recorded, so this is the same distribution, not provably their episode).

Choices (their code leaves them open or they do not apply): the reset-triggering joint
limits are infinite as in their v3 script (so no limit-violation resets); their filters,
noise and delays are off as in the leaderboard; a diverging episode (non-finite or runaway
state) ends there with the uptime it had.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ...batch.realaigym import gp_episodes
from ...controllers.base import Controller, control_period, reset_controller
from ...dynamics import bias_jit
from ...integrate import rk4_hold_step, state_ok, steps
from ...kernels import controller_spec
from ...params import AcrobotParams
from ...records import Record
from ...simulate import RUNAWAY_RATE, simulate
from . import scoring as rg

__all__ = [
    "X0_HANGING",
    "LeaderboardRun",
    "leaderboard_run",
    "GlobalPolicyConfig",
    "GlobalPolicyResult",
    "draw_resets",
    "global_policy",
]

#: Their hanging start, in this package's convention.
X0_HANGING = np.array([-math.pi, 0.0, 0.0, 0.0])


@dataclass(frozen=True, repr=False)
class LeaderboardRun(Record):
    """One simulation-leaderboard run: the trajectory (their layout), criteria and score."""

    version: str
    trajectory: rg.Trajectory
    criteria: rg.Criteria
    score: float


def leaderboard_run(
    params: AcrobotParams,
    controller: Controller,
    version: str = "v1",
    t_final: float = 10.0,
    dt: float = 0.002,
    torque_limit: float = 6.0,
) -> LeaderboardRun:
    """Run their simulation-leaderboard protocol (module docstring) and score it."""
    if version not in ("v1", "v2"):
        raise ValueError(f"simulation leaderboard version must be v1 or v2, got {version!r}")
    res = simulate(params, controller, X0_HANGING, t_final, dt, torque_limit=torque_limit,
                   engine="auto")  # fmt: skip
    n = len(res.t) - 1
    u = np.column_stack([np.zeros(n), res.u[:n]])
    traj = rg.Trajectory(t=res.t[:n].copy(), x=res.x[:n].copy(), u=u)
    c = rg.criteria(params, traj, t_final=t_final)
    return LeaderboardRun(version, traj, c, rg.real_ai_score(c, version))


# ----------------------------------------------------------------------- global policy
@dataclass(frozen=True)
class GlobalPolicyConfig:
    """Their v3 settings (``calculate_leaderboard_score.py`` and the defaults of
    ``GlobalPolicyTestingControllerV2`` and ``PointPIDController``).

    Attributes
    ----------
    n_disturbances : int
        Resets per episode.
    t_final, dt : float
        Episode length and control step [s].
    reset_length : float
        Duration of one reset (the PID drive to a random goal) [s].
    kp, ki, kd : float
        Gains of their reset PID (proportional, integral, derivative; SI: N m per rad, per
        rad s, per rad/s).
    dt_pid : float
        The PID's own step [s] (their code integrates with it, not with ``dt``).
    torque_limit : float
        The run's torque limit on both joints [N m] (their ``mpar_nolim``: 6 N m).
    height : float
        Tip-height threshold of "up", a fraction of ``lp + la`` (their ``height=0.9``).
    """

    n_disturbances: int = 15
    t_final: float = 60.0
    dt: float = 0.002
    reset_length: float = 0.2
    kp: float = 10.0
    ki: float = 0.1
    kd: float = 1.0
    dt_pid: float = 0.001
    torque_limit: float = 6.0
    height: float = rg.HEIGHT


@dataclass(frozen=True, repr=False)
class GlobalPolicyResult(Record):
    """Episodes of the global-policy test.

    Attributes
    ----------
    uptime : ndarray, shape (E,)
        Time with the tip up [s] per episode.
    score : ndarray, shape (E,)
        ``uptime / t_final`` (their v3 Real AI Score).
    resets : ndarray, shape (E,)
        Resets started.
    diverged : ndarray of bool, shape (E,)
    record : Trajectory
        Episode 0 in their layout (both torques).
    seconds : float
        Wall time of the episodes [s].
    """

    uptime: np.ndarray
    score: np.ndarray
    resets: np.ndarray
    diverged: np.ndarray
    record: rg.Trajectory
    seconds: float

    def _summary_lines(self) -> list[str]:
        sc = self.score
        return [
            f"{sc.size} episodes: score mean {np.mean(sc):.4f} ± {np.std(sc):.4f} (min "
            f"{np.min(sc):.4f}, max {np.max(sc):.4f})",
            f"uptime mean {np.mean(self.uptime):.3g} s, resets {int(np.sum(self.resets))}, "
            f"diverged {int(np.sum(self.diverged))}",
        ]

    @property
    def mean(self) -> float:
        """Mean score over the episodes."""
        return float(np.mean(self.score))

    @property
    def std(self) -> float:
        """Sample standard deviation of the score over the episodes."""
        return float(np.std(self.score, ddof=1)) if self.score.size > 1 else 0.0


def draw_resets(
    cfg: GlobalPolicyConfig, seed: int, n_episodes: int, legacy: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Goal angles (E, R, 2) [rad] in this package's convention and reset times (E, R + 1)
    [s] (last ``inf``), ``R = n_disturbances``, drawn as the module docstring says."""
    r = cfg.n_disturbances
    goals = np.empty((n_episodes, r, 2))
    times = np.empty((n_episodes, r + 1))
    avg = cfg.t_final / float(r + 1)
    base = np.linspace(avg, cfg.t_final - avg, r)
    for i in range(n_episodes):
        if legacy:
            rs = np.random.RandomState(seed + i)
            states = rs.uniform(0.0, 2 * np.pi, (10 * r + 1, 4)) - np.pi
            jitter = rs.rand(r)
        else:
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))
            states = rng.uniform(0.0, 2 * np.pi, (10 * r + 1, 4)) - np.pi
            jitter = rng.random(r)
        goals[i, :, 0] = states[:r, 0] - np.pi  # their q1 -> θp
        goals[i, :, 1] = states[:r, 1]
        times[i, :r] = base + 2.0 * (jitter - 0.5)
        times[i, r] = np.inf
    return goals, times


def global_policy(
    params: AcrobotParams,
    controller: Controller | None,
    n_episodes: int = 100,
    seed: int = 0,
    cfg: GlobalPolicyConfig | None = None,
    engine: str = "auto",
    legacy: bool = False,
) -> GlobalPolicyResult:
    """Run ``n_episodes`` seeded episodes of their global-policy test (module docstring).

    ``engine``: ``"compiled"`` (needs a controller with ``kernel_spec()``), ``"python"`` (the
    reference loop, any callable), ``"auto"`` (compiled when possible). Both give the same
    episodes (``tests/test_realaigym_protocols.py``).
    """
    cfg = cfg or GlobalPolicyConfig()
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    if engine not in ("auto", "compiled", "python"):
        raise ValueError(f"unknown engine {engine!r} (choose from auto, compiled, python)")
    spec = controller_spec(controller)
    if engine == "compiled" and spec is None:
        raise ValueError("engine='compiled' needs a built-in controller (kernel_spec())")
    goals, times = draw_resets(cfg, seed, n_episodes, legacy)
    p = params.plant_array()
    thr = cfg.height * (params.lp + params.la)
    gains = (cfg.kp, cfg.ki, cfg.kd, cfg.dt_pid)
    n_rec = steps(cfg.t_final, cfg.dt) + 1
    t0 = time.perf_counter()
    if spec is not None and engine != "python":
        up, rows, resets, k_fail, xr, ur, tr = gp_episodes(
            p, spec, cfg.torque_limit, goals, times, cfg.t_final, cfg.dt, gains,
            cfg.reset_length, thr, RUNAWAY_RATE, n_rec,
        )  # fmt: skip
    else:
        lim = cfg.torque_limit
        outs = [
            _episode_python(
                p, controller, lim, goals[i], times[i], cfg, thr, n_rec if i == 0 else 0
            )
            for i in range(n_episodes)
        ]
        up = np.array([o[0] for o in outs])
        rows = np.array([o[1] for o in outs])
        resets = np.array([o[2] for o in outs])
        k_fail = np.array([o[3] for o in outs])
        xr, ur, tr = outs[0][4:]
    seconds = time.perf_counter() - t0
    m = int(rows[0])
    record = rg.Trajectory(t=tr[:m].copy(), x=xr[:m].copy(), u=ur[:m].copy())
    return GlobalPolicyResult(
        uptime=up, score=up / cfg.t_final, resets=resets, diverged=k_fail >= 0,
        record=record, seconds=seconds,
    )  # fmt: skip


def _episode_python(p, controller, torque_limit, goals, reset_times, cfg, thr, n_rec):
    """The reference loop of one episode: the compiled kernel's steps written in Python
    with the controller called as a Python callable (``None``: passive), reset at the start
    and at every reset, run every ``control_period`` of its steps."""
    period = control_period(controller)
    reset_controller(controller)
    wait, ua = 0, 0.0
    lp, la = p[0], p[1]
    x = X0_HANGING.copy()
    t = t_row = last_t = 0.0
    resetting, reset_timer, c = False, 0.0, 0
    g = np.zeros(2)
    errs: list[np.ndarray] = []
    s = np.zeros(2)
    uptime, k, k_fail = 0.0, 0, -1
    xr, ur, tr = np.full((n_rec, 4), np.nan), np.full((n_rec, 2), np.nan), np.full(n_rec, np.nan)
    while t < cfg.t_final:
        if lp * math.cos(x[0]) + la * math.cos(x[0] + x[1]) > thr:
            uptime += t - t_row
        t_row = t
        if t >= reset_times[c] and not resetting:
            resetting, g, reset_timer, c = True, goals[c], 0.0, c + 1
            reset_controller(controller)
            wait = 0
        if reset_timer > cfg.reset_length and resetting:
            resetting = False
        if resetting:
            e = g - x[:2]
            errs.append(e)
            s = s + e
            d = cfg.kd * (errs[-1] - errs[-2]) / cfg.dt_pid if len(errs) > 2 else np.zeros(2)
            u = np.clip(cfg.kp * e + cfg.ki * s * cfg.dt_pid + d, -torque_limit, torque_limit)
            u = u + np.array(bias_jit(p, x[0], x[1], 0.0, 0.0))
            reset_timer += t - last_t
        else:
            if wait == 0:
                ua = 0.0 if controller is None else float(controller(t, x))
                wait = period
            wait -= 1
            u = np.array([0.0, ua])
        last_t = t
        u = np.clip(u, -torque_limit, torque_limit)
        if k < n_rec:
            xr[k], ur[k], tr[k] = x, u, t
        x = np.array(rk4_hold_step(p, x[0], x[1], x[2], x[3], u[0], u[1], 0.0, 0.0, cfg.dt))
        t += cfg.dt
        k += 1
        if not state_ok(x[0], x[1], x[2], x[3], RUNAWAY_RATE):
            k_fail = k
            break
    return uptime, k, c, k_fail, xr, ur, tr
