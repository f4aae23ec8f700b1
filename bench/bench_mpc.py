"""Compute per control update of the receding-horizon iLQR controller (``MPC``).

Usage::

    python bench/bench_mpc.py [--plant paper|realaigym] [--limit L] [--rows N] [--t-final S]
                              [--horizon H] [--dt-plan S] [--iterations K] [--elbow-bound RAD]
                              [--design FILE] [--dt S] [--global-episodes E]

Closed loop on the chosen plant (RK4 at 1 ms, the Python path: ``ctrl(t, x)`` once a step),
from ``N`` seeded random states at rest on the torus; every call that re-plans (a knot of
the plan, or a cold start) is timed with ``time.perf_counter`` around the call. The report
gives the median and p99 of the warm updates and of the cold starts separately [ms], the
count of each, and the share of calls answered from the held torque or the catch (cheap).
With ``--global-episodes E`` the closed loop is instead ``E`` episodes of RealAIGym's
global-policy test (``global_policy(..., engine="python")``, seed 0: 15 resets an episode,
each followed by a cold start), the protocol the 500 Hz target is about. One core (the
controller itself is serial). Figures depend on the machine's load (printed).
A ratio is given against one RK4 step of the plant timed in the same run, so that a loaded
machine can be compared with a quiet one.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from acrobot.controllers import MPC
from acrobot.design import load
from acrobot.integrate import rk4_hold_step
from acrobot.params import AcrobotParams


class _Timed:
    """``ctrl`` with every call timed and sorted by what it did (warm update, cold start, or
    the held torque / the catch); ``reset`` and the control period forwarded."""

    def __init__(self, ctrl: MPC) -> None:
        self.ctrl, self.warm, self.cold, self.cheap = ctrl, [], [], 0
        self.every: list[float] = []
        self.control_period = 1

    def reset(self) -> None:
        self.ctrl.reset()

    def __call__(self, t: float, x: np.ndarray) -> float:
        before = self.ctrl.stats
        t0 = time.perf_counter()
        u = self.ctrl(t, x)
        el = time.perf_counter() - t0
        self.every.append(el)
        after = self.ctrl.stats
        if after["cold_starts"] > before["cold_starts"]:
            self.cold.append(el)
        elif after["updates"] > before["updates"]:
            self.warm.append(el)
        else:
            self.cheap += 1
        return u


def _report(timed: _Timed, step: float | None = None) -> None:
    """The warm updates, cold starts and re-planning calls of ``timed`` (median, p99, max
    [ms]); with ``step`` (one Python-called RK4 step [s]) each median as a multiple of it."""
    for name, v in (("warm update", timed.warm), ("cold start", timed.cold)):
        if v:
            ms = np.array(v) * 1e3
            ratio = (
                ""
                if step is None
                else f" ({np.median(ms) / (step * 1e3):.0f}× one Python-called RK4 step)"
            )
            print(f"{name}: {len(v)} calls, median {np.median(ms):.3f} ms, "
                  f"p99 {np.percentile(ms, 99):.3f} ms, max {ms.max():.3f} ms{ratio}")  # fmt: skip
    both = np.array(timed.warm + timed.cold) * 1e3
    if both.size:
        print(f"every re-planning call (warm and cold): {both.size} calls, median "
              f"{np.median(both):.3f} ms, p99 {np.percentile(both, 99):.3f} ms, "
              f"{np.mean(both > 2.0) * 100:.2f} % above 2 ms")  # fmt: skip
    calls = timed.cheap + len(timed.warm) + len(timed.cold)
    rk4 = "" if step is None else f"; one RK4 step called from Python: {step * 1e6:.2f} µs"
    print(f"held/catch calls: {timed.cheap} of {calls}{rk4}")


def _global(ctrl: MPC, params: AcrobotParams, episodes: int) -> None:
    from acrobot.analysis.realaigym import global_policy

    timed = _Timed(ctrl)
    r = global_policy(params, timed, episodes, 0, engine="python")
    print(f"global-policy test, {episodes} episodes (seed 0, Python path), score mean "
          f"{r.mean:.3f}; load {os.getloadavg()[0]:.2f}")  # fmt: skip
    _report(timed)
    ms = np.array(timed.every) * 1e3
    print(f"every control call (500 Hz): {ms.size} calls, median {np.median(ms):.4f} ms, "
          f"p99 {np.percentile(ms, 99):.4f} ms, p99.9 {np.percentile(ms, 99.9):.3f} ms, "
          f"max {ms.max():.3f} ms; {int(np.sum(ms > 2.0))} above 2 ms")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plant", choices=("paper", "realaigym"), default="paper")
    ap.add_argument("--limit", type=float, default=None, help="[N m]; paper 150, realaigym 6")
    ap.add_argument("--rows", type=int, default=4)
    ap.add_argument("--t-final", type=float, default=8.0)
    ap.add_argument("--horizon", type=int, default=200)
    ap.add_argument("--dt-plan", type=float, default=0.02)
    ap.add_argument("--iterations", type=int, default=2)
    ap.add_argument("--elbow-bound", type=float, default=0.0)
    ap.add_argument("--design", default=None,
                    help="an mpc design file: its plant, limit and values (the flags above "
                    "are then ignored)")  # fmt: skip
    ap.add_argument(
        "--global-episodes",
        type=int,
        default=0,
        help="time E episodes of RealAIGym's global-policy test instead",
    )
    ap.add_argument(
        "--dt",
        type=float,
        default=None,
        help="step [s]; default 1e-3 (paper), 2e-3 (realaigym, their 500 Hz)",
    )
    a = ap.parse_args()
    params = AcrobotParams.paper() if a.plant == "paper" else AcrobotParams.realaigym("v2")
    lim = a.limit if a.limit is not None else (150.0 if a.plant == "paper" else 6.0)
    if a.design is not None:
        d = load(a.design)
        ctrl = d.unclipped
        if not isinstance(ctrl, MPC):
            raise SystemExit(f"bench_mpc: {a.design} is not an mpc design ({d.family})")
        params, lim = d.params, float(ctrl.torque_limit)
        a.horizon, a.dt_plan, a.iterations = ctrl.horizon, ctrl.dt_plan, ctrl.iterations
        a.elbow_bound = ctrl.elbow_bound
    else:
        ctrl = MPC(params, torque_limit=lim, horizon=a.horizon, dt_plan=a.dt_plan,
                   iterations=a.iterations, elbow_bound=a.elbow_bound)  # fmt: skip
    p = params.plant_array()
    rng = np.random.default_rng(0)
    x0s = np.zeros((a.rows, 4))
    x0s[:, :2] = rng.uniform(-math.pi, math.pi, (a.rows, 2))
    ctrl(0.0, x0s[0])  # compile
    if a.global_episodes:
        _global(ctrl, params, a.global_episodes)
        return
    dt = a.dt if a.dt is not None else (1e-3 if a.plant == "paper" else 2e-3)
    n = int(round(a.t_final / dt))
    timed = _Timed(ctrl)
    step_t = []
    for x0 in x0s:
        timed.reset()
        x = x0.copy()
        for k in range(n):
            u = timed(k * dt, x)
            t0 = time.perf_counter()
            x = np.array(rk4_hold_step(p, x[0], x[1], x[2], x[3], 0.0, u, 0.0, 0.0, dt))
            step_t.append(time.perf_counter() - t0)
    step = float(np.median(step_t))
    print(f"plant {a.plant}, |τa| ≤ {lim:g} N m, H = {a.horizon} × {a.dt_plan * 1e3:g} ms, "
          f"{a.iterations} it/update, elbow bound {a.elbow_bound:g} rad; {a.rows} rows × "
          f"{a.t_final:g} s at dt {dt * 1e3:g} ms{'; ' + a.design if a.design else ''}; "
          f"load {os.getloadavg()[0]:.2f}")  # fmt: skip
    _report(timed, step)


if __name__ == "__main__":
    main()
