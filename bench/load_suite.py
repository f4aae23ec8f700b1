"""The test suite under load: run it N times in a row beside K CPU-bound burner processes.

Usage::

    python bench/load_suite.py [--runs N] [--burners K] [--fresh-cache] [-- PYTEST_ARGS...]

What issue 19 asks of the suite ("passes three times in a row while four CPU-bound processes
run beside it, and with ``NUMBA_CACHE_DIR`` set"): each run is ``python -m pytest
-p no:cacheprovider PYTEST_ARGS`` (default ``-q -n 2``, the README's command) in the
repository, with K processes spinning in a pure-Python loop at the same priority, started
before the first run and ended (by their process ids) after the last or at Ctrl-C.
``--fresh-cache`` points ``NUMBA_CACHE_DIR`` at a new empty directory for the whole series:
the first run compiles every kernel, the next ones load them from there. ``--stop`` ends the
series at the first failing run.

Printed: one line per run (exit code, pytest's summary line, wall time, the 1-minute load
average at its end), then whether every run passed; the exit code is 0 only then. The wall
times measure the machine as much as the suite: they are for reading, not for a bound.

Example, on two test files (a check of this script, seconds rather than the suite's
minutes)::

    python bench/load_suite.py --runs 2 --burners 2 -- -q tests/test_store.py tests/test_layers.py
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: A CPU-bound process: a pure-Python loop, no memory, no I/O.
BURN = "while True:\n    pass\n"
#: The README's test command, without ``python -m pytest``.
DEFAULT_ARGS = ["-q", "-n", "2"]


def start_burners(k: int) -> list[subprocess.Popen]:
    """Start ``k`` CPU-bound processes; returns them (end them with :func:`stop`)."""
    return [
        subprocess.Popen([sys.executable, "-c", BURN], stdin=subprocess.DEVNULL) for _ in range(k)
    ]


def stop(procs: list[subprocess.Popen]) -> None:
    """End each of ``procs`` by its own process id (SIGKILL) and reap it."""
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
        proc.wait()


def summary_line(output: str) -> str:
    """pytest's last summary line (``== 3 passed, 1 skipped in 12.3s ==``), or ``?``."""
    lines = [line.strip("= ") for line in output.splitlines() if line.strip()]
    for line in reversed(lines):
        if " in " in line and any(w in line for w in ("passed", "failed", "error", "skipped")):
            return line
    return "?"


def run_once(args: list[str], env: dict[str, str]) -> tuple[int, str, float, float]:
    """One run of pytest; (exit code, its summary line, wall time [s], load average)."""
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    elapsed = time.monotonic() - t0
    if r.returncode != 0:  # the failures, for reading
        sys.stdout.write(r.stdout[-20000:])
        sys.stderr.write(r.stderr[-5000:])
    return r.returncode, summary_line(r.stdout), elapsed, os.getloadavg()[0]


def main(argv: list[str] | None = None) -> int:
    """Run the series; 0 if every run passed, else 1.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``); those after ``--`` go to pytest.

    Returns
    -------
    int
        The exit code.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    pytest_args = DEFAULT_ARGS
    if "--" in argv:
        i = argv.index("--")
        argv, pytest_args = argv[:i], argv[i + 1 :]
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3, help="runs in a row (default 3)")
    ap.add_argument("--burners", type=int, default=4, help="CPU-bound processes (default 4)")
    ap.add_argument("--fresh-cache", action="store_true",
                    help="NUMBA_CACHE_DIR set to a new empty directory")  # fmt: skip
    ap.add_argument("--stop", action="store_true", help="stop at the first failing run")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.burners < 0:
        ap.error("--runs must be >= 1 and --burners >= 0")
    env = dict(os.environ)
    with tempfile.TemporaryDirectory(prefix="acrobot-numba-") as cache:
        if args.fresh_cache:
            env["NUMBA_CACHE_DIR"] = cache
        where = f", NUMBA_CACHE_DIR={cache}" if args.fresh_cache else ""
        print(f"{args.runs} run(s) of pytest {' '.join(pytest_args)} beside "
              f"{args.burners} burner(s) on {os.cpu_count()} cores{where}", flush=True)  # fmt: skip
        burners = start_burners(args.burners)
        results = []
        try:
            for i in range(args.runs):
                code, line, elapsed, load = run_once(pytest_args, env)
                results.append(code)
                print(f"run {i + 1}: exit {code}, {line}, {elapsed:.0f} s wall, "
                      f"load {load:.1f}", flush=True)  # fmt: skip
                if code != 0 and args.stop:
                    break
        finally:
            stop(burners)
    passed = len(results) == args.runs and all(c == 0 for c in results)
    print(f"{sum(c == 0 for c in results)} of {args.runs} run(s) passed"
          + (" in a row" if passed else ""))  # fmt: skip
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
