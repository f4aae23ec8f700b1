"""Throughput of the design search: trials per minute on the 24² torus design set.

Usage::

    python bench/bench_tune.py [--trials N] [--n 24] [--t-final 30] [--fast]

The search is :func:`acrobot.analysis.tune.tune_design` for ``comsip_then_lqr`` under
|τa| ≤ 500 N m, 30 s runs at dt = 1 ms, both samplers (TPE and CMA-ES), in memory. The
baseline measured in the same run is the bare batch run of one trial's controller on the same
design set (``simulate_many``, no recording, no objective, no Optuna): the ratio says what the
search machinery (recording for the graded objective, scoring, Optuna's sampling and
bookkeeping) costs on top of the simulation itself. With ``--fast`` the searches and the
baseline are also run on the SIMD kernel (``precision="fast"``, as ``acrobot tune --fast``),
and the ratio of the two kernels' trials per minute is printed. Figures depend on the
machine's load (printed before and after).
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
    ap.add_argument("--fast", action="store_true", help="also the SIMD kernel, and the ratio")
    args = ap.parse_args()
    params = AcrobotParams.paper()
    x0 = design_set("torus", n=args.n)
    steps = x0.shape[0] * round(args.t_final / 1e-3)
    print(f"design set: {x0.shape[0]} states x {args.t_final:g} s = {steps / 1e6:.1f} M steps")
    print(load())
    ctrl = make_controller("comsip_then_lqr", params)
    rate = {}
    for precision in ("exact", "fast") if args.fast else ("exact",):
        simulate_many(params, ctrl, x0[:4], 0.1, torque_limit=500.0, precision=precision)
        t0 = time.perf_counter()
        simulate_many(params, ctrl, x0, args.t_final, torque_limit=500.0, precision=precision)
        bare = time.perf_counter() - t0
        print(f"[{precision}] bare batch run of one trial: {bare:.2f} s "
              f"({steps / bare / 1e6:.2f} M steps/s)")  # fmt: skip
        for sampler in ("tpe", "cmaes"):
            t0 = time.perf_counter()
            r = tune_design("comsip_then_lqr", params, x0, args.trials, seed=0, sampler=sampler,
                            torque_limit=500.0, t_final=args.t_final,
                            precision=precision)  # fmt: skip
            el = time.perf_counter() - t0
            per = el / r.n_trials
            rate[precision, sampler] = 60.0 / per
            print(f"[{precision}] {sampler}: {r.n_trials} trials in {el:.1f} s = "
                  f"{60.0 / per:.2f} trials/min; {per / bare:.3f} x the bare batch run per "
                  "trial")  # fmt: skip
    if args.fast:
        for sampler in ("tpe", "cmaes"):
            print(f"{sampler}: fast / exact trials per minute = "
                  f"{rate['fast', sampler] / rate['exact', sampler]:.2f}")  # fmt: skip
    print(load())


if __name__ == "__main__":
    main()
