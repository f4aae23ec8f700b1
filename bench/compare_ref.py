"""Throughput of this tree's compiled paths against another commit's, measured in the same run.

Usage::

    python bench/compare_ref.py REV [--rounds 3]

``REV`` is checked out into a temporary ``git worktree`` (removed at the end). A child process
of this script measures each tree (``PYTHONPATH`` set to the tree's ``src``, so the same
measuring code runs on both packages); the trees alternate ``--rounds`` times after one
warm-up each (which fills, or loads, each tree's numba cache, so neither pays compilation),
and the tables give the median of the rounds and the ratio this tree / ``REV`` (and the
ratio of the best rounds, the least disturbed, as a second opinion), by the
process's CPU time (all threads, so a 2-worker figure is per CPU-second; it hardly depends
on other processes: the figure to compare) and by wall time. The machine's load changes
during a run: interleaving and medians keep a trend from favouring one tree.

Measured, on the closed loop of ``bench_batch.py`` (the paper's Acrobot under ``ComSip``,
RK4 + ZOH, ``dt = 1 ms``), in M trajectory-steps/s, each the best of about two seconds:

- ``simulate_many`` on 200 rows of 0.5 s, with 1 and 2 workers (the batch kernel; short runs,
  so that the best of a round's many is an undisturbed one);
- the comparison kernel ``acrobot.batch.metrics.run_metrics`` on the same rows, 1 worker;
- the perturbed-loop kernel ``acrobot.batch.perturbed.run_perturbed``, ideal loop, 1 worker;
- the same three with ``precision="fast"`` (the SIMD kernels), 1 worker;
- ``simulate(engine="compiled")``, one 10 s trajectory;
- ``acrobot/Balance-v0``: ``BalanceEnv.step`` calls per second (10 integration steps each).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve()
ROOT = HERE.parent.parent
DT = 1e-3  # [s]


def _best(fn, budget: float = 2.0, max_reps: int = 40) -> tuple[float, float]:
    """Best wall time and best CPU time of the process [s] of ``fn()`` over runs filling about
    ``budget`` seconds. The CPU time (all threads) hardly depends on what other processes do,
    the wall time does; for a 1-worker run the CPU figure is the one to compare."""
    walls, cpus = [], []
    while True:
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
        if sum(walls) >= budget or len(walls) >= max_reps:
            return min(walls), min(cpus)


def measure() -> dict[str, list[float]]:
    """Throughputs of the package on ``sys.path`` (see the module docstring)."""
    import numba
    import numpy as np

    from acrobot import AcrobotParams, ComSip, simulate
    from acrobot.batch import controller_spec, simulate_many
    from acrobot.batch.metrics import run_metrics
    from acrobot.batch.perturbed import run_perturbed

    params = AcrobotParams.paper()
    ctrl = ComSip(params)
    rng = np.random.default_rng(0)
    rows = 200  # short runs (~30 ms): the best of ~60 filters out the other processes
    x0s = np.zeros((rows, 4))
    x0s[:, 0] = np.radians(rng.uniform(-15.0, 15.0, rows))
    x0s[:, 1] = np.radians(rng.uniform(-40.0, 40.0, rows))
    t_final = 0.5
    n = int(round(t_final / DT))
    spec = controller_spec(ctrl)
    p_rows = params.plant_array()[None, :]
    zero = np.zeros(rows, dtype=np.int64)
    out: dict[str, list[float]] = {}

    def rate(key: str, steps: float, fn) -> None:
        wall, cpu = _best(fn)
        out[key] = [steps / cpu / 1e6, steps / wall / 1e6]  # the order of the tables

    for w in (1, 2):
        if w <= numba.config.NUMBA_NUM_THREADS:
            many = lambda w=w: simulate_many(params, ctrl, x0s, t_final, DT, workers=w)  # noqa: E731
            rate(f"simulate_many N={rows}, {w} worker(s)", rows * n, many)
    args = (p_rows, zero, [spec], zero, x0s, n, DT, 1e5, 0.0, 0.0)
    rate("run_metrics, 1 worker", rows * n, lambda: run_metrics(*args, workers=1))
    pert = lambda: run_perturbed(p_rows, [spec], x0s, n, DT, workers=1)  # noqa: E731
    rate("run_perturbed (ideal loop), 1 worker", rows * n, pert)
    fast_many = lambda: simulate_many(params, ctrl, x0s, t_final, DT, workers=1,  # noqa: E731
                                      precision="fast")  # fmt: skip
    rate("simulate_many fast, 1 worker", rows * n, fast_many)
    fast_metrics = lambda: run_metrics(*args, workers=1, precision="fast")  # noqa: E731
    rate("run_metrics fast, 1 worker", rows * n, fast_metrics)
    fast_pert = lambda: run_perturbed(p_rows, [spec], x0s, n, DT, workers=1,  # noqa: E731
                                      precision="fast")  # fmt: skip
    rate("run_perturbed fast (ideal loop), 1 worker", rows * n, fast_pert)
    x0 = np.array([np.radians(10.0), np.radians(-35.0), 0.0, 0.0])
    one = lambda: simulate(params, ctrl, x0, 10.0, DT, engine="compiled")  # noqa: E731
    rate("simulate(engine='compiled'), 10 s", 10.0 / DT, one)
    import acrobot.gym as agym

    env = agym.BalanceEnv(params)
    action = np.array([1.0], dtype=np.float32)

    def episode() -> None:
        env.reset(seed=0, options={"state": np.zeros(4)})
        for _ in range(1000):
            env.step(action)

    rate("BalanceEnv.step [M calls/s]", 1000, episode)
    return out


def _child(src: Path) -> dict[str, list[float]]:
    env = {**os.environ, "PYTHONPATH": str(src)}
    res = subprocess.run(
        [sys.executable, str(HERE), "--child"], env=env, capture_output=True, text=True
    )
    if res.returncode != 0:
        raise RuntimeError(f"measuring {src} failed:\n{res.stderr}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev", nargs="?", help="commit to compare against (e.g. main, HEAD~1)")
    ap.add_argument("--rounds", type=int, default=3, help="measurements of each tree")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(measure()))
        return
    if args.rev is None:
        ap.error("REV is required")
    if args.rounds < 1:
        ap.error("--rounds must be >= 1")
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.rev],
                         capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    tmp = Path(tempfile.mkdtemp(prefix="acrobot-bench-ref-")) / "ref"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tmp), sha],
                   check=True, capture_output=True)  # fmt: skip
    trees = {"this tree": ROOT / "src", f"ref {sha}": tmp / "src"}
    runs: dict[str, list[dict[str, list[float]]]] = {k: [] for k in trees}
    try:
        print(f"load before: {os.getloadavg()[0]:.2f}; warming both numba caches ...")
        for src in trees.values():
            _child(src)
        for r in range(args.rounds):
            for name, src in trees.items():
                runs[name].append(_child(src))
            print(f"  round {r + 1}/{args.rounds} done, load {os.getloadavg()[0]:.2f}")
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tmp)],
                       check=False)  # fmt: skip
        tmp.parent.rmdir()
    new, ref = (runs[k] for k in trees)
    print(f"\nmedians of {args.rounds} interleaved rounds [M steps/s]; ratio this / ref {sha}")
    for j, what in enumerate(("CPU time (steady under load)", "wall time")):
        print(f"\nby {what}")
        print(f"  {'':<40} {'this':>7} {'ref':>7} {'ratio':>6} {'best':>6}   this runs; ref runs")
        for key in new[0]:
            a = statistics.median(m[key][j] for m in new)
            b = statistics.median(m[key][j] for m in ref)
            best = max(m[key][j] for m in new) / max(m[key][j] for m in ref)
            raw = "; ".join(" ".join(f"{m[key][j]:.3g}" for m in r) for r in (new, ref))
            print(f"  {key:<40} {a:>7.3f} {b:>7.3f} {a / b:>6.3f} {best:>6.3f}   {raw}")


if __name__ == "__main__":
    main()
