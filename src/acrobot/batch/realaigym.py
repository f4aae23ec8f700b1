r"""Compiled episodes of RealAIGym's global-policy test (their ``GlobalPolicyTestingControllerV2``).

One episode (:func:`_episode`) is their ``leaderboard/acrobot/simulation_v3`` run, step for
step, on this package's plant (convention of :mod:`acrobot.conventions`; their
``q1 = θp + π``): from hanging at rest, RK4 steps of ``dt`` with the torques held, the clock
accumulated as theirs (``t ← t + dt`` while ``t < t_final``), and at every step, in their
order:

1. if ``t ≥ reset_times[c]`` and not resetting: start reset ``c`` (goal ``goals[c]``,
   reset timer 0, ``c ← c + 1``);
2. if resetting and the reset timer exceeds ``reset_length``: stop resetting;
3. resetting: their ``PointPIDController`` on **both** joints towards the goal angles
   (errors not wrapped; the error history, hence the integral and the derivative, runs over
   the whole episode; ``D = 0`` for the first two PID calls; its ``dt_pid`` is their default
   1 ms, not the step) clipped to ``±torque_limit``, plus gravity compensation ``g(q)`` (the
   gravity part of ``b``, :func:`acrobot.dynamics._bias` at rest); the reset timer advances
   by ``t − t_last``. Otherwise the swing-up controller's elbow torque (its own limit), no
   shoulder torque;
4. both torques clipped to ``±torque_limit`` (their plant ``mpar_nolim``: 6 N m on both).

The uptime is theirs (``get_uptime``): the sum of ``t_k − t_{k−1}`` over the recorded rows
``k = 0 … N−1`` (the state at the start of each step; ``t_{−1} = 0``) whose tip is above
``height_thr``. A non-finite or runaway state ends the episode there (flagged; the uptime
counts the rows before it).

The step is the package's :func:`acrobot.integrate.rk4_hold_step` (RK4 of eq. (1)–(3),
both torques held; the shoulder torque enters as its ``tau_p``) and a divergence is
:func:`acrobot.integrate.state_ok`, as in every other fixed-step path of the package.

The module sits in the simulate/batch layer (it imports the model, the controllers'
compiled cores through :mod:`acrobot.kernels` and the integrator only);
:mod:`acrobot.analysis.realaigym.protocols` calls it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .._jit import jit
from ..dynamics import bias_jit
from ..integrate import rk4_hold_step, state_ok
from ..kernels import clip_torque, control_torque, raise_failures

__all__ = ["gp_episodes"]


@jit
def _episode(p, kind, data, period, state, state0, goals, reset_times, gains, run, xrec, urec,
             trec):  # fmt: skip
    """One global-policy episode (module docstring). The swing-up controller's ``state``
    (updated in place) is set to ``state0`` at every reset, and the controller runs every
    ``period`` of its steps, counted from the episode's start and from the end of each
    reset (its torque held in between). ``gains = (kp, ki, kd, dt_pid)``;
    ``run = (lim_a, torque_limit, t_final, dt, reset_length, height_thr, runaway)`` (the swing-up
    controller's limit and the plant's [N m], the episode and the step [s], the reset's length
    [s], the uptime's tip height [m], the runaway rate [rad/s]); ``goals`` (R, 2) target angles
    (θp, θa) [rad]; ``reset_times`` (R + 1,) [s] ending with ``inf``. Records row ``k`` into
    ``xrec[k]`` (4,), ``urec[k]`` (2,), ``trec[k]`` while ``k < len(trec)``. Returns
    ``(uptime [s], rows, resets started, k_fail)``."""
    lim_a, torque_limit, t_final, dt = run[0], run[1], run[2], run[3]
    reset_length, height_thr, runaway = run[4], run[5], run[6]
    kp, ki, kd, dt_pid = gains[0], gains[1], gains[2], gains[3]
    lp, la = p[0], p[1]
    thp, tha, dthp, dtha = -math.pi, 0.0, 0.0, 0.0  # their x0 = (0, 0, 0, 0): hanging
    t = 0.0
    t_row = 0.0  # time of the previous recorded row (their prepend=0)
    last_t = 0.0
    resetting = False
    reset_timer = 0.0
    c = 0
    g1 = 0.0
    g2 = 0.0
    n_err = 0
    s1 = 0.0
    s2 = 0.0
    e1_prev = 0.0
    e2_prev = 0.0
    uptime = 0.0
    k = 0
    k_fail = -1
    wait = 0  # steps of the swing-up controller until its next update
    u_ctrl = 0.0
    n_rec = trec.shape[0]
    while t < t_final:
        if lp * math.cos(thp) + la * math.cos(thp + tha) > height_thr:
            uptime += t - t_row
        t_row = t
        if t >= reset_times[c] and not resetting:
            resetting = True
            g1 = goals[c, 0]
            g2 = goals[c, 1]
            reset_timer = 0.0
            c += 1
            state[:] = state0  # the controller starts afresh after the reset
            wait = 0
        if reset_timer > reset_length and resetting:
            resetting = False
        if resetting:
            e1 = g1 - thp
            e2 = g2 - tha
            n_err += 1
            s1 += e1
            s2 += e2
            d1 = 0.0
            d2 = 0.0
            if n_err > 2:
                d1 = kd * (e1 - e1_prev) / dt_pid
                d2 = kd * (e2 - e2_prev) / dt_pid
            e1_prev = e1
            e2_prev = e2
            u1 = clip_torque(kp * e1 + ki * s1 * dt_pid + d1, torque_limit)
            u2 = clip_torque(kp * e2 + ki * s2 * dt_pid + d2, torque_limit)
            gp, ga = bias_jit(p, thp, tha, 0.0, 0.0)  # gravity only: holds q at rest
            u1 += gp
            u2 += ga
            reset_timer += t - last_t
        else:
            u1 = 0.0
            if wait == 0:
                u_ctrl = clip_torque(
                    control_torque(kind, data, state, t, thp, tha, dthp, dtha), lim_a
                )
                wait = period
            wait -= 1
            u2 = u_ctrl
        last_t = t
        u1 = clip_torque(u1, torque_limit)
        u2 = clip_torque(u2, torque_limit)
        if k < n_rec:
            xrec[k, 0] = thp
            xrec[k, 1] = tha
            xrec[k, 2] = dthp
            xrec[k, 3] = dtha
            urec[k, 0] = u1
            urec[k, 1] = u2
            trec[k] = t
        thp, tha, dthp, dtha = rk4_hold_step(p, thp, tha, dthp, dtha, u1, u2, 0.0, 0.0, dt)
        t += dt
        k += 1
        if not state_ok(thp, tha, dthp, dtha, runaway):
            k_fail = k
            break
    return uptime, k, c, k_fail


@njit(parallel=True, cache=True, fastmath=False, error_model="numpy")
def _gp_batch(p, kind, data, period, states, state0, goals, reset_times, gains, run, xrec, urec,
              trec, out_f, out_i):  # fmt: skip
    """Episodes ``i`` in parallel: ``goals[i]``, ``reset_times[i]``, the controller state
    ``states[i]``; record episode 0 only (``xrec`` etc. sized 0 to record nothing).
    ``out_f[i] = uptime``, ``out_i[i] = (rows, resets, k_fail)``."""
    for i in prange(goals.shape[0]):
        m = trec.shape[0] if i == 0 else 0
        r = _episode(p, kind, data, period, states[i], state0, goals[i], reset_times[i], gains,
                     run, xrec[:m], urec[:m], trec[:m])  # fmt: skip
        out_f[i] = r[0]
        out_i[i, 0] = r[1]
        out_i[i, 1] = r[2]
        out_i[i, 2] = r[3]


def gp_episodes(
    p,
    spec,
    torque_limit,
    goals,
    reset_times,
    t_final,
    dt,
    gains,
    reset_length,
    height_thr,
    runaway,
    n_rec,
    states_out=None,
):
    """Run the episodes (rows of ``goals`` (E, R, 2) and ``reset_times`` (E, R + 1)) of the
    controller ``spec`` (:class:`acrobot.kernels.ControllerRow`); returns ``(uptime (E,),
    rows (E,), resets (E,), k_fail (E,), x (n_rec, 4), u (n_rec, 2), t (n_rec,))`` with the
    record of episode 0. ``states_out`` (E, s), optional: receives each episode's
    controller state at its end (since its last reset).

    Raises
    ------
    ControllerError
        A user's compiled controller failed (:func:`acrobot.kernels.raise_failures`).
    """
    kind, data, lim = spec.kind, spec.data, spec.torque_limit
    e = goals.shape[0]
    state0 = np.array(spec.state0, dtype=np.float64)  # a writable copy: one numba type
    states = np.zeros((e, state0.size)) + state0
    data = np.array(data, dtype=np.float64)  # the kernel writes a user function's failures
    xrec = np.full((n_rec, 4), np.nan)
    urec = np.full((n_rec, 2), np.nan)
    trec = np.full(n_rec, np.nan)
    out_f = np.empty(e)
    out_i = np.empty((e, 3), dtype=np.int64)
    run = (lim, torque_limit, t_final, dt, reset_length, height_thr, runaway)
    _gp_batch(
        np.ascontiguousarray(p, dtype=np.float64),
        int(kind),
        data,
        int(spec.period),
        states,
        state0,
        np.ascontiguousarray(goals, dtype=np.float64),
        np.ascontiguousarray(reset_times, dtype=np.float64),
        np.asarray(gains, dtype=np.float64),
        np.array(run, dtype=np.float64),
        xrec,
        urec,
        trec,
        out_f,
        out_i,
    )
    raise_failures([spec], data[None, :])
    if states_out is not None:
        states_out[...] = states
    return out_f, out_i[:, 0], out_i[:, 1], out_i[:, 2], xrec, urec, trec
