"""Episodes per second of RealAIGym's global-policy test: compiled kernel against Python.

Usage::

    python bench/bench_realaigym.py [--quick]

One episode is their ``simulation_v3`` run (:func:`acrobot.analysis.realaigym.
global_policy`): 60 s from hanging at 2 ms steps (30 000 RK4 steps), 15 PID resets, on
``AcrobotParams.realaigym("v2")`` under the Spong swing-up (Drake's gains, limit 6 N m).
The compiled engine runs seeded episodes in parallel (numba threads, 1 and all); the
reference runs the same episodes as a Python loop around the same compiled model step.
Both are timed in the same process, after a warm-up, and the ratio is printed. Figures
depend on the machine's load (other processes share the cores).
"""

from __future__ import annotations

import argparse
import time

import numba

from acrobot.analysis.realaigym import global_policy
from acrobot.controllers.spong import SpongSwingUp
from acrobot.params import AcrobotParams


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer episodes")
    args = ap.parse_args()
    params = AcrobotParams.realaigym("v2")
    ctrl = SpongSwingUp(params, torque_limit=6.0)
    n_py, n_c = (1, 16) if args.quick else (3, 128)
    global_policy(params, ctrl, n_episodes=2, seed=0, engine="compiled")  # warm-up
    t0 = time.perf_counter()
    py = global_policy(params, ctrl, n_episodes=n_py, seed=0, engine="python")
    t_py = time.perf_counter() - t0
    rate_py = n_py / t_py
    print(f"python:   {n_py:4d} episodes in {t_py:7.2f} s = {rate_py:8.2f} episodes/s")
    for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
        numba.set_num_threads(threads)
        t0 = time.perf_counter()
        res = global_policy(params, ctrl, n_episodes=n_c, seed=0, engine="compiled")
        t_c = time.perf_counter() - t0
        assert (res.uptime[:n_py] == py.uptime).all()  # the same episodes
        rate = n_c / t_c
        print(f"compiled: {n_c:4d} episodes in {t_c:7.2f} s = {rate:8.2f} episodes/s "
              f"({threads} thread(s), {rate / rate_py:.0f}x python, "
              f"{rate * 30000 / 1e6:.2f} M steps/s)")  # fmt: skip


if __name__ == "__main__":
    main()
