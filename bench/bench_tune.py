"""Throughput of the design search: trials per minute on the 24² torus design set.

Usage::

    python bench/bench_tune.py [--trials N] [--n 24] [--t-final 30]

The search is :func:`acrobot.analysis.tune.tune_design` for ``comsip_then_lqr`` under
|τa| ≤ 500 N m, 30 s runs at dt = 1 ms, both samplers (TPE and CMA-ES), in memory. The
baseline measured in the same run is the bare batch run of one trial's controller on the same
design set (``simulate_many``, no recording, no objective, no Optuna): the ratio says what the
search machinery (recording for the graded objective, scoring, Optuna's sampling and
bookkeeping) costs on top of the simulation itself. Figures depend on the machine's load
(printed before and after).
"""

from __future__ import annotations

import argparse
import os
import time

from acrobot import AcrobotParams
from acrobot.analysis.tune import design_set, tune_design
from acrobot.batch import simulate_many
from acrobot.controllers import make_controller


def load() -> str:
    """The 1, 5 and 15 min load averages."""
    a, b, c = os.getloadavg()
    return f"load average {a:.2f} {b:.2f} {c:.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=4, help="trials per sampler (default 4)")
    ap.add_argument("--n", type=int, default=24, help="torus points per angle (default 24)")
    ap.add_argument("--t-final", type=float, default=30.0, help="run length [s] (default 30)")
    args = ap.parse_args()
    params = AcrobotParams.paper()
    x0 = design_set("torus", n=args.n)
    steps = x0.shape[0] * round(args.t_final / 1e-3)
    print(f"design set: {x0.shape[0]} states x {args.t_final:g} s = {steps / 1e6:.1f} M steps")
    print(load())
    ctrl = make_controller("comsip_then_lqr", params)
    simulate_many(params, ctrl, x0[:4], 0.1, torque_limit=500.0)  # compile / load the cache
    t0 = time.perf_counter()
    simulate_many(params, ctrl, x0, args.t_final, torque_limit=500.0)
    bare = time.perf_counter() - t0
    print(f"bare batch run of one trial: {bare:.2f} s ({steps / bare / 1e6:.2f} M steps/s)")
    for sampler in ("tpe", "cmaes"):
        t0 = time.perf_counter()
        r = tune_design("comsip_then_lqr", params, x0, args.trials, seed=0, sampler=sampler,
                        torque_limit=500.0, t_final=args.t_final)  # fmt: skip
        el = time.perf_counter() - t0
        per = el / r.n_trials
        print(f"{sampler}: {r.n_trials} trials in {el:.1f} s = {60.0 / per:.2f} trials/min; "
              f"{per / bare:.3f} x the bare batch run per trial")  # fmt: skip
    print(load())


if __name__ == "__main__":
    main()
