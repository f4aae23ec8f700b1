"""Shared studies: trials per minute of one worker against two on one study, and what a
PostgreSQL server costs per trial against an SQLite file.

Usage::

    python bench/bench_storage.py [--trials 8] [--n 12] [--t-final 6] [--tiny 30]

Part 1, workers: the same search (:func:`acrobot.analysis.tune.tune_design`, ``comsip``, TPE,
an ``--n`` x ``--n`` torus of ``--t-final`` s runs, ``--trials`` complete trials) run by one
process and by two processes sharing one SQLite study (``processes=2``: the second worker is
a spawned process on the same storage, exactly as a second ``acrobot tune --storage``). The
ratio of trials per minute is what a second worker gains on this machine (at most 2 on 2
idle cores; numba's threads of the single worker already use both cores, so expect less).
Part 2, storage: ``--tiny`` trials of a 3 x 3 torus of 3 s runs (a few ms of simulation
each) in one process, in an SQLite file and in a throwaway PostgreSQL cluster
(tests/_postgres.py): the difference of the times per trial is the storage's overhead
(Optuna's reads and writes, heartbeats). The baseline of each part is measured in the same
run; figures depend on the machine's load (printed before and after).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests._postgres

from acrobot import AcrobotParams
from acrobot.analysis.tune import design_set, tune_design


def load() -> str:
    """The 1, 5 and 15 min load averages."""
    a, b, c = os.getloadavg()
    return f"load average {a:.2f} {b:.2f} {c:.2f}"


def search(url: str, n: int, t_final: float, trials: int, processes: int) -> float:
    """Seconds for ``trials`` complete trials of a fresh study at ``url``."""
    x0s = design_set("torus", (-180, 180), (-180, 180), (0, 0), (0, 0), n=n)
    t0 = time.perf_counter()
    res = tune_design("comsip", AcrobotParams.paper(), x0s, trials, 0, t_final=t_final,
                      storage=url, processes=processes, n_startup=2)  # fmt: skip
    elapsed = time.perf_counter() - t0
    assert res.n_trials == trials
    return elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=8, help="trials of part 1 (default 8)")
    ap.add_argument("--n", type=int, default=12, help="torus points per angle (default 12)")
    ap.add_argument("--t-final", type=float, default=6.0, help="run length [s] (default 6)")
    ap.add_argument("--tiny", type=int, default=30, help="trials of part 2 (default 30)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench-storage-"))
    print(load())
    search(f"sqlite:///{tmp / 'warm.db'}", 3, 3.0, 2, 1)  # compile and import once
    one = search(f"sqlite:///{tmp / 'one.db'}", args.n, args.t_final, args.trials, 1)
    two = search(f"sqlite:///{tmp / 'two.db'}", args.n, args.t_final, args.trials, 2)
    r1, r2 = 60 * args.trials / one, 60 * args.trials / two
    print(f"workers ({args.n}x{args.n} torus, {args.t_final:g} s runs, {args.trials} trials, "
          f"SQLite): one {r1:.1f} trials/min, two {r2:.1f} trials/min: x{r2 / r1:.2f} "
          "(the second worker's start included)")  # fmt: skip

    from tests._postgres import Cluster

    sq = search(f"sqlite:///{tmp / 'tiny.db'}", 3, 3.0, args.tiny, 1)
    try:
        cluster = Cluster()
    except RuntimeError as e:
        print(f"storage: no PostgreSQL here ({e}); SQLite {1e3 * sq / args.tiny:.1f} ms/trial")
        return
    try:
        pg = search(cluster.url, 3, 3.0, args.tiny, 1)
    finally:
        cluster.stop()
    print(f"storage ({args.tiny} tiny trials, one worker): SQLite {1e3 * sq / args.tiny:.1f} "
          f"ms/trial, PostgreSQL {1e3 * pg / args.tiny:.1f} ms/trial: overhead "
          f"{1e3 * (pg - sq) / args.tiny:+.1f} ms/trial (x{pg / sq:.2f})")  # fmt: skip
    print(load())


if __name__ == "__main__":
    main()
