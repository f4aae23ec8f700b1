r"""Receding-horizon iLQR on the protocol's own step (``mpc``): a controller that plans.

Every ``dt_plan`` [s] the controller re-solves, from the measured state, the finite-horizon
problem

.. math::

    \min_{u_0 \dots u_{H-1}} \sum_{k<H} \big(e_kᵀ Q e_k + r\,u_k^2 + w\,\phi(θ_{a,k})\big)
    \,dt_{plan} + e_Hᵀ S_d e_H + w\,\phi(θ_{a,H}),
    \qquad e_k = x_k - x^\star,\quad |u_k| \le L,

on the discrete dynamics ``x_{k+1}`` = one RK4 step of ``dt_plan`` with the torque held
(:func:`acrobot.integrate.rk4_hold_step`, eq. 1–3), and holds the first torque until the
next update:

- **iLQR** (Gauss–Newton DDP, :mod:`acrobot.controllers.mpc_ilqr`) with the step's analytic
  Jacobians (:mod:`acrobot.derivatives`); the torque box handled as the scalar box-QP of each
  backward step (Tassa, Mansard & Todorov 2014, in one dimension): the feedforward is
  clipped to the box and a clamped step has no feedback gain; Levenberg–Marquardt
  regularisation of ``Q_uu`` and a backtracking line search on the feedforward.
- **Terminal cost** ``S_d``: the discrete Riccati solution of the planning weights at
  ``dt_plan`` about upright; the plan's tail beyond the previous horizon is filled by the
  matching discrete LQR gain.
- **Goal** ``x*``: the upright copy ``(2π i, 2π j, 0, 0)`` nearest, in the winding sense, to
  where the initial guess ends (the planning cost is on unwrapped angles, so a goal one turn
  away costs a turn).
- **Elbow travel** (optional, ``elbow_bound`` > 0 [rad]): ``φ = max(0, |θa − c| −
  0.85 · b)²`` with the weight ``elbow_weight``, centre ``c = θa(0)`` (the elbow angle at the
  row's start) and half-width ``b`` = the bound, and the goal's elbow winding chosen within
  ``|j 2π − c| ≤ b``.
- **Elbow range** (optional, ``elbow_range`` = W > 0 [rad], instead of ``elbow_bound``): the
  same penalty on the window that keeps the whole run's range ``max θa − min θa`` below W:
  with ``lo``, ``hi`` the least and largest θa measured since the row's start, every future
  θa must lie in ``[hi − W, lo + W]``, i.e. ``c = (lo + hi) / 2`` and ``b = W − (hi − lo) / 2``
  (at least W / 4, so that a window already overrun stays a window). A symmetric bound about
  θa(0) lets a run sweep up to twice the bound; the range is what a cable or a joint limit
  sees, and what the project's "helicopter" flag measures (range ≥ 2π). The window shrinks
  as the range grows: a warm update whose goal's elbow copy has left it takes the copy
  within it nearest to where the plan ends.
- **Cold start** (the row's first update, and again when the warm plan stops reaching the
  catch for ``recold_interval`` [s]): first the discrete LQR about the upright copy nearest
  to the state (what converges near upright), then ``guesses`` smoothed random torque
  sequences (knots every ``knot`` [s], uniform in ``±amplitude·L``, cosine-interpolated; a
  splitmix64 stream seeded by ``seed`` and the count of cold starts, so runs are
  reproducible), each rolled out and given the goal where it ends; each is optimised for up
  to ``cold_iterations``, and the first that ends inside the catch is kept, else the
  cheapest.
- **Warm start**: the previous plan shifted by the elapsed plan steps, rolled out from the
  measured state with its own feedback gains, then ``iterations`` iLQR iterations.
- **Catch**: inside the LQR region ``x̃ᵀ S_c x̃ < ρ`` (angles wrapped; ``ρ`` verified by
  :func:`acrobot.analysis.roa.estimate_lqr_roa`, passed in) the torque is LQR's,
  ``−K_c x̃``, at every call; leaving it asks for a cold start.

Per-row state (:data:`STATE_LAYOUT`) holds the plan, its gains, the goal, the held torque and
counters; the compiled function :func:`_mpc` has the engine's stateful signature
``f(data, state, t, thp, tha, dthp, dtha) -> τa`` with ``state`` float64[::1] mutated in
place, and :class:`MPC` is the Python object (``reset()``, ``__call__(t, x)``) around it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .._jit import jit
from ..integrate import rk4_hold_step
from ..params import AcrobotParams
from .base import KernelSpec
from .compiled import Compiled
from .lqr import lqr_gain
from .mpc_ilqr import _ilqr, _quad, _rollout_ok, plan_tail_lqr
from .planning import _rollout

__all__ = ["MPC", "DATA_LAYOUT", "STATE_LAYOUT", "plan_tail_lqr"]

# ------------------------------------------------------------------ data layout
_D_P = 0  # model p (9): AcrobotParams.as_array()
_D_LIM = 9  # torque limit L [N m]
_D_DT = 10  # dt_plan [s]
_D_H = 11  # horizon H [plan steps]
_D_IT = 12  # iLQR iterations per warm update
_D_ITC = 13  # iLQR iterations per cold-start guess
_D_NG = 14  # number of cold-start guesses
_D_SEED = 15  # seed of the guesses
_D_R = 16  # torque weight r [1/(N m)²]
_D_EB = 17  # elbow bound [rad] (0: none)
_D_EW = 18  # elbow weight w
_D_RHO = 19  # catch level ρ
_D_ER = 20  # elbow range W [rad] (0: none)
_D_KNOT = 21  # knot spacing of the guesses [s]
_D_AMP = 22  # amplitude of the guesses [fraction of L]
_D_RECOLD = 23  # recold interval [s]
_D_Q = 24  # Q diagonal (4)
_D_SD = 28  # terminal S_d (16)
_D_KD = 44  # discrete LQR gain K_d (4), u = -K_d e
_D_SC = 48  # catch S_c (16)
_D_KC = 64  # catch K_c (4), u = -K_c x̃
_D_LEN = 68

#: Names of the packed data vector's slots (index -> meaning), for docs and tests.
DATA_LAYOUT = {
    _D_P: "model p (9)", _D_LIM: "L", _D_DT: "dt_plan", _D_H: "H", _D_IT: "iterations",
    _D_ITC: "cold_iterations", _D_NG: "guesses", _D_SEED: "seed", _D_R: "r",
    _D_EB: "elbow_bound", _D_EW: "elbow_weight", _D_RHO: "rho", _D_ER: "elbow_range",
    _D_KNOT: "knot", _D_AMP: "amplitude", _D_RECOLD: "recold_interval", _D_Q: "Q (4)",
    _D_SD: "S_d (16)", _D_KD: "K_d (4)", _D_SC: "S_c (16)", _D_KC: "K_c (4)",
}  # fmt: skip

# ------------------------------------------------------------------ state layout
_S_FLAG = 0  # 0 fresh row, 1 started (θa(0) kept), 2 a plan is valid
_S_T0 = 1  # time of the plan's first knot [s]
_S_U = 2  # held torque [N m]
_S_KH = 3  # knot index of the held torque (-1 none)
_S_A0 = 4  # θa at the row's start [rad]
_S_GOAL = 5  # goal (4)
_S_MODE = 9  # 0 planning, 1 catch
_S_TBAD = 10  # time since which the warm plan misses the catch (-1: it reaches it) [s]
_S_NUP = 11  # plan updates so far
_S_NCOLD = 12  # cold starts so far
_S_JN = 13  # terminal cost-to-go of the last plan, e_Hᵀ S_c e_H
_S_MU = 14  # regularisation carried between updates
_S_TLAST = 15  # time of the last call [s]: an earlier time starts a new row
_S_LO = 16  # least θa measured since the row's start [rad]
_S_HI = 17  # largest θa measured since the row's start [rad]
_S_PLAN = 18  # xs (H+1, 4), then us (H,), then K (H, 4)

#: Names of the per-row state's slots.
STATE_LAYOUT = {
    _S_FLAG: "flag", _S_T0: "t0", _S_U: "held torque", _S_KH: "held knot", _S_A0: "θa(0)",
    _S_GOAL: "goal (4)", _S_MODE: "mode", _S_TBAD: "t_bad", _S_NUP: "updates",
    _S_NCOLD: "cold starts", _S_JN: "terminal J", _S_MU: "μ", _S_TLAST: "t_last",
    _S_LO: "min θa", _S_HI: "max θa", _S_PLAN: "plan",
}  # fmt: skip

_TWO_PI = 2.0 * math.pi


def state_size(horizon: int) -> int:
    """Length of the per-row state for a horizon of ``horizon`` plan steps."""
    return _S_PLAN + 4 * (horizon + 1) + horizon + 4 * horizon


# ------------------------------------------------------------------ compiled pieces
@jit
def _wrap(a):
    return math.pi - (math.pi - a) % _TWO_PI


@jit
def _splitmix(s):
    """One step of splitmix64: ``(new state, uniform in [0, 1))``."""
    s = s + np.uint64(0x9E3779B97F4A7C15)
    z = s
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return s, float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@jit
def _elbow_window(data, state):
    """``(c, b)``: centre and half-width [rad] of the elbow's allowed window (module
    docstring, "Elbow travel" and "Elbow range"); ``b`` = 0 for none."""
    w = data[_D_ER]
    if w > 0.0:
        lo = state[_S_LO]
        hi = state[_S_HI]
        return 0.5 * (lo + hi), max(w - 0.5 * (hi - lo), 0.25 * w)
    return state[_S_A0], data[_D_EB]


@jit
def _goal_from(x_end, a0, eb, goal):
    """The upright copy nearest to ``x_end`` (4,) in the winding sense, with the elbow's copy
    kept within ``eb`` [rad] of ``a0`` when ``eb`` > 0; into ``goal`` (4,)."""
    goal[0] = _TWO_PI * round(x_end[0] / _TWO_PI)
    ja = round(x_end[1] / _TWO_PI)
    if eb > 0.0:
        lo = math.ceil((a0 - eb) / _TWO_PI)
        hi = math.floor((a0 + eb) / _TWO_PI)
        if lo > hi:  # no copy within the bound: the nearest to θa(0)
            ja = round(a0 / _TWO_PI)
        else:
            ja = min(max(ja, lo), hi)
    goal[1] = _TWO_PI * ja
    goal[2] = 0.0
    goal[3] = 0.0


@jit
def _tail(p, xs, us, gains, start, goal, kd, lim, h):
    """Fill the plan from knot ``start`` on with the discrete LQR about ``goal``:
    ``u = clip(−K_d e)`` and its gain, rolled out from ``xs[start]``."""
    n = us.shape[0]
    for k in range(start, n):
        u = 0.0
        for i in range(4):
            u -= kd[i] * (xs[k, i] - goal[i])
        u = min(max(u, -lim), lim)
        us[k] = u
        for i in range(4):
            gains[k, i] = -kd[i]
        y = rk4_hold_step(p, xs[k, 0], xs[k, 1], xs[k, 2], xs[k, 3], 0.0, u, 0.0, 0.0, h)
        for i in range(4):
            xs[k + 1, i] = y[i]


@jit
def _views(data, state):
    n = int(data[_D_H])
    o = _S_PLAN
    xs = state[o : o + 4 * (n + 1)].reshape((n + 1, 4))
    o += 4 * (n + 1)
    us = state[o : o + n]
    o += n
    gains = state[o : o + 4 * n].reshape((n, 4))
    return xs, us, gains


@jit
def _cold_start(data, state, x):
    """Plan from ``x`` (4,) from scratch (module docstring, "Cold start") into ``state``."""
    p = data[_D_P : _D_P + 9]
    lim = data[_D_LIM]
    h = data[_D_DT]
    n = int(data[_D_H])
    q = data[_D_Q : _D_Q + 4]
    sd = data[_D_SD : _D_SD + 16]
    sc = data[_D_SC : _D_SC + 16]
    r = data[_D_R]
    ew = data[_D_EW]
    rho = data[_D_RHO]
    a0, eb = _elbow_window(data, state)
    xs, us, gains = _views(data, state)
    bx = np.zeros((n + 1, 4))
    bu = np.empty(n)
    bg = np.zeros((n, 4))
    goal = np.empty(4)
    bgoal = np.zeros(4)
    zk = np.zeros(n)
    best = math.inf
    best_j = math.inf
    seed = np.uint64(int(data[_D_SEED]) * 1000003 + int(state[_S_NCOLD]))
    s = seed
    n_knot = int(n * h / data[_D_KNOT]) + 2
    knots = np.empty(n_knot)
    mu = 1e-6
    for g in range(int(data[_D_NG]) + 1):
        if g == 0:  # the discrete LQR about the upright copy nearest to x
            _goal_from(x, a0, eb, goal)
            for i in range(4):
                xs[0, i] = x[i]
            _tail(p, xs, us, gains, 0, goal, data[_D_KD : _D_KD + 4], lim, h)
            if not np.all(np.isfinite(xs)):
                continue
        else:  # a smoothed random torque sequence, the goal where it ends
            for j in range(n_knot):
                s, v = _splitmix(s)
                knots[j] = (2.0 * v - 1.0) * data[_D_AMP] * lim
            knots[0] *= 0.5
            for k in range(n):
                tk = k * h / data[_D_KNOT]
                j = int(tk)
                f = 0.5 - 0.5 * math.cos(math.pi * (tk - j))
                us[k] = knots[j] + f * (knots[j + 1] - knots[j])
                for i in range(4):
                    gains[k, i] = 0.0
            if not _rollout_ok(p, x, xs, us, zk, gains, 0.0, lim, h, xs, us):
                continue
            _goal_from(xs[n], a0, eb, goal)
        cost, mu = _ilqr(p, x, xs, us, gains, goal, q, r, sd, lim, h, a0, eb, ew,
                         int(data[_D_ITC]), 1e-6)  # fmt: skip
        jn = _reach(sc, xs[n], goal)
        if jn < rho and best_j >= rho or (cost < best and (jn < rho) == (best_j < rho)):
            best = cost
            best_j = jn
            bx[:, :] = xs
            bu[:] = us
            bg[:, :] = gains
            bgoal[:] = goal
        if best_j < rho:
            break
    if best == math.inf:  # every guess blew up: the passive rollout, goal where it ends
        for k in range(n):
            bu[k] = 0.0
        _rollout_ok(p, x, bx, bu, zk, bg, 0.0, lim, h, bx, bu)
        _goal_from(bx[n], a0, eb, bgoal)
        best_j = math.inf
    xs[:, :] = bx
    us[:] = bu
    gains[:, :] = bg
    for i in range(4):
        state[_S_GOAL + i] = bgoal[i]
    state[_S_JN] = best_j
    state[_S_MU] = mu
    state[_S_NCOLD] += 1.0
    state[_S_FLAG] = 2.0


@jit
def _reach(sc, x, goal):
    """The catch's cost-to-go ``x̃ᵀ S_c x̃`` of ``x`` relative to ``goal`` (not wrapped)."""
    return _quad(sc, x, goal)


@jit
def _warm_update(data, state, x, shift):
    """Shift the plan by ``shift`` knots, roll it out from ``x`` with its own gains, fill the
    tail with the discrete LQR, and run the warm iterations."""
    p = data[_D_P : _D_P + 9]
    lim = data[_D_LIM]
    h = data[_D_DT]
    n = int(data[_D_H])
    xs, us, gains = _views(data, state)
    a0, eb = _elbow_window(data, state)
    if data[_D_ER] > 0.0 and abs(state[_S_GOAL + 1] - a0) > eb:
        # the range's window has shrunk past the goal's elbow copy: the copy within it
        _goal_from(xs[n], a0, eb, state[_S_GOAL : _S_GOAL + 4])
    goal = state[_S_GOAL : _S_GOAL + 4].copy()
    keep = n - shift if shift < n else 0
    # shift (rows move towards the front; copy in increasing order is safe)
    for k in range(keep):
        us[k] = us[k + shift]
        for i in range(4):
            gains[k, i] = gains[k + shift, i]
            xs[k, i] = xs[k + shift, i]
    # closed-loop rollout of the kept part from the measured state
    xn = np.empty((n + 1, 4))
    un = np.empty(n)
    zk = np.zeros(n)
    for i in range(4):
        xn[0, i] = x[i]
    if keep > 0:
        _rollout(p, x, xs[: keep + 1], us[:keep], zk[:keep], gains[:keep], 0.0, h, lim,
                 xn[: keep + 1], un[:keep])  # fmt: skip
    xs[: keep + 1, :] = xn[: keep + 1]
    us[:keep] = un[:keep]
    _tail(p, xs, us, gains, keep, goal, data[_D_KD : _D_KD + 4], lim, h)
    if not np.all(np.isfinite(xs)):
        return False
    _, mu = _ilqr(p, x, xs, us, gains, goal, data[_D_Q : _D_Q + 4], data[_D_R],
                  data[_D_SD : _D_SD + 16], lim, h, a0, eb, data[_D_EW], int(data[_D_IT]),
                  state[_S_MU])  # fmt: skip
    state[_S_MU] = mu
    state[_S_JN] = _reach(data[_D_SC : _D_SC + 16], xs[n], goal)
    return True


@jit
def _mpc(data, state, t, thp, tha, dthp, dtha):
    """Elbow torque [N m] of the receding-horizon iLQR at ``(t, x)`` (module docstring).

    ``data``: the packed parameters (:data:`DATA_LAYOUT`); ``state``: the row's state
    (:data:`STATE_LAYOUT`, all zeros at a row start), updated in place. A call at an earlier
    time than the last one starts a new row (a loop that does not reset the state between
    runs still gets each run right)."""
    lim = data[_D_LIM]
    if state[_S_FLAG] != 0.0 and t < state[_S_TLAST]:  # time went back: a new row
        state[:] = 0.0
    state[_S_TLAST] = t
    if state[_S_FLAG] == 0.0:
        state[_S_A0] = tha
        state[_S_LO] = tha
        state[_S_HI] = tha
        state[_S_FLAG] = 1.0
    state[_S_LO] = min(state[_S_LO], tha)
    state[_S_HI] = max(state[_S_HI], tha)
    # the catch, at every call
    wp = _wrap(thp)
    wa = _wrap(tha)
    sc = data[_D_SC : _D_SC + 16]
    x = np.empty(4)
    x[0], x[1], x[2], x[3] = wp, wa, dthp, dtha
    zero = np.zeros(4)
    if _quad(sc, x, zero) < data[_D_RHO]:
        kc = data[_D_KC : _D_KC + 4]
        state[_S_MODE] = 1.0
        state[_S_FLAG] = 1.0  # leaving the catch plans afresh
        state[_S_KH] = -1.0
        u = -(kc[0] * wp + kc[1] * wa + kc[2] * dthp + kc[3] * dtha)
        return min(max(u, -lim), lim)
    state[_S_MODE] = 0.0
    x[0], x[1] = thp, tha
    h = data[_D_DT]
    if state[_S_FLAG] == 1.0:
        _cold_start(data, state, x)
        state[_S_T0] = t
        state[_S_KH] = -1.0
        state[_S_TBAD] = -1.0
    k = int(math.floor((t - state[_S_T0]) / h + 1e-9))
    if k == int(state[_S_KH]):
        return state[_S_U]
    xs, us, gains = _views(data, state)
    if k >= 1:  # a new knot: re-plan from the measured state
        if not _warm_update(data, state, x, k):
            _cold_start(data, state, x)
            state[_S_TBAD] = -1.0
        state[_S_NUP] += 1.0
        state[_S_T0] = t
        k = 0
        if state[_S_JN] >= data[_D_RHO]:  # the plan misses the catch
            if state[_S_TBAD] < 0.0:
                state[_S_TBAD] = t
            elif t - state[_S_TBAD] >= data[_D_RECOLD]:
                _cold_start(data, state, x)
                state[_S_TBAD] = -1.0 if state[_S_JN] < data[_D_RHO] else t
        else:
            state[_S_TBAD] = -1.0
    u = us[k]
    for i in range(4):
        u += gains[k, i] * (x[i] - xs[k, i])
    u = min(max(u, -lim), lim)
    state[_S_U] = u
    state[_S_KH] = float(k)
    return u


@dataclass(frozen=True, eq=False)
class MPC:
    """Receding-horizon iLQR, ``ctrl(t, x) -> τa`` [N m] with per-row state (module docstring).

    Parameters
    ----------
    params : AcrobotParams
        The model it plans on (its rigid-body part; the plant's friction is not known).
    torque_limit : float
        Box ``|τa| ≤ L`` [N m] of the plan and of the output.
    horizon : int
        Plan steps ``H``.
    dt_plan : float
        Plan step and update period [s].
    iterations, cold_iterations : int
        iLQR iterations per warm update, and per cold-start guess.
    guesses : int
        Cold-start guesses.
    seed : int
        Seed of the guesses.
    q : tuple of 4 float
        Planning weight diagonal ``Q`` on ``(θp, θa, θ̇p, θ̇a)`` [1/rad², s²/rad²].
    r : float
        Torque weight on ``(u / L)²`` (so ``r`` of the cost is ``r / L²``).
    elbow_bound : float
        Bound on ``|θa − θa(0)|`` [rad]; 0 for none.
    elbow_range : float
        Bound W on the run's elbow range ``max θa − min θa`` [rad] (module docstring); 0 for
        none. At most one of ``elbow_bound`` and ``elbow_range`` may be set.
    elbow_weight : float
        Weight of its penalty.
    rho : float
        Level of the catch region (verified for the catch LQR, e.g. by
        :func:`acrobot.analysis.roa.estimate_lqr_roa`).
    catch_q, catch_r : tuple of 4 float, float
        Weights of the catch LQR (:func:`acrobot.controllers.lqr.lqr_gain`).
    knot, amplitude : float
        Knot spacing [s] and amplitude [fraction of L] of the cold-start guesses.
    recold_interval : float
        A warm plan that misses the catch for this long [s] is replaced by a cold start.
    """

    params: AcrobotParams
    torque_limit: float = 150.0
    horizon: int = 200
    dt_plan: float = 0.02
    iterations: int = 2
    cold_iterations: int = 60
    guesses: int = 6
    seed: int = 0
    q: tuple[float, float, float, float] = (1.0, 1.0, 0.05, 0.05)
    r: float = 10.0
    elbow_bound: float = 0.0
    elbow_weight: float = 1e3
    elbow_range: float = 0.0
    rho: float = 0.99
    catch_q: tuple[float, float, float, float] = (10.0, 10.0, 1.0, 1.0)
    catch_r: float = 1.0
    knot: float = 0.5
    amplitude: float = 0.3
    recold_interval: float = 1.0
    _state: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        lim = float(self.torque_limit)
        if not lim > 0.0 or not math.isfinite(lim):
            raise ValueError(f"torque_limit must be positive and finite, got {self.torque_limit}")
        if int(self.horizon) < 2 or not self.dt_plan > 0.0:
            raise ValueError("horizon must be >= 2 steps and dt_plan > 0")
        if int(self.guesses) < 1:
            raise ValueError("guesses must be >= 1")
        if not self.knot > 0.0 or self.elbow_bound < 0.0 or not self.rho > 0.0:
            raise ValueError("knot and rho must be > 0, elbow_bound >= 0")
        if not self.elbow_range >= 0.0 or (self.elbow_range > 0.0 and self.elbow_bound > 0.0):
            raise ValueError(
                f"elbow_range must be >= 0 and not set together with elbow_bound, got "
                f"elbow_range={self.elbow_range}, elbow_bound={self.elbow_bound}"
            )
        q = np.asarray(self.q, dtype=float)
        r_eff = float(self.r) / lim**2
        kd, sd = plan_tail_lqr(self.params, q, r_eff, self.dt_plan)
        kc, sc = lqr_gain(self.params, np.diag(self.catch_q), self.catch_r)
        d = np.zeros(_D_LEN)
        d[_D_P : _D_P + 9] = self.params.as_array()
        slots = {
            _D_LIM: lim, _D_DT: self.dt_plan, _D_H: int(self.horizon),
            _D_IT: int(self.iterations), _D_ITC: int(self.cold_iterations),
            _D_NG: int(self.guesses), _D_SEED: int(self.seed), _D_R: r_eff,
            _D_EB: self.elbow_bound, _D_EW: self.elbow_weight, _D_RHO: self.rho,
            _D_ER: self.elbow_range, _D_KNOT: self.knot, _D_AMP: self.amplitude,
            _D_RECOLD: self.recold_interval,
        }  # fmt: skip
        for i, v in slots.items():
            d[i] = float(v)
        d[_D_Q : _D_Q + 4] = q
        d[_D_SD : _D_SD + 16] = sd.ravel()
        d[_D_KD : _D_KD + 4] = kd
        d[_D_SC : _D_SC + 16] = sc.ravel()
        d[_D_KC : _D_KC + 4] = kc
        object.__setattr__(self, "data", d)
        object.__setattr__(self, "K", kc)
        object.__setattr__(self, "S", sc)
        object.__setattr__(self, "_state", np.zeros(state_size(int(self.horizon))))

    @property
    def state0(self) -> np.ndarray:
        """The per-row state at a row start (zeros, :data:`STATE_LAYOUT`)."""
        return np.zeros(state_size(int(self.horizon)))

    def reset(self) -> None:
        """Forget the plan and ``θa(0)``: the next call starts a new row."""
        self._state[:] = 0.0

    def kernel_spec(self) -> KernelSpec:
        """The stateful compiled function :func:`_mpc` with :attr:`data` and a zero
        :attr:`state0` (:class:`~acrobot.controllers.Compiled`, period 1: the controller holds
        its torque between knots itself and runs the catch at every step), limited to
        :attr:`torque_limit`."""
        spec = Compiled(_mpc, self.data, name="mpc", state0=self.state0).kernel_spec()  # type: ignore[attr-defined]
        return dataclasses.replace(
            spec, torque_limit=min(spec.torque_limit, float(self.torque_limit))
        )

    def __call__(self, t: float, x: np.ndarray) -> float:
        """Elbow torque [N m] at time ``t`` [s] and state ``x`` (4,), updating the state."""
        x = np.asarray(x, dtype=float)
        return float(_mpc(self.data, self._state, float(t), x[0], x[1], x[2], x[3]))  # type: ignore[attr-defined]

    @property
    def stats(self) -> dict[str, float]:
        """Counters of the current row: plan updates, cold starts, the last plan's terminal
        cost-to-go, and the mode (0 planning, 1 catch)."""
        s = self._state
        return {"updates": float(s[_S_NUP]), "cold_starts": float(s[_S_NCOLD]),
                "terminal_J": float(s[_S_JN]), "mode": float(s[_S_MODE])}  # fmt: skip

    def in_lqr_region(self, x: np.ndarray) -> bool:
        """Whether the catch LQR is in charge at ``x``."""
        x = np.asarray(x, dtype=float).copy()
        x[:2] = np.pi - np.mod(np.pi - x[:2], 2 * np.pi)
        return bool(x @ self.S @ x < self.rho)  # type: ignore[attr-defined]
