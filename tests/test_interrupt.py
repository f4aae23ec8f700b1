"""Ctrl-C during a long run of every command: the program ends with exit code 130 and one
line ``acrobot COMMAND: error: interrupted`` (issue 13, defect 1 and "prompt interruption").

Each command is started as the program (``acrobot.cli.main()`` with ``sys.argv``, exactly
what the console script does) on a size that would run for minutes; SIGINT is sent once it
is at work (it says so on stderr, :mod:`tests._at_work`: past its imports, inside its run)
and what the process does from the signal to its end is measured. What the mechanism
guarantees (:mod:`acrobot._interrupt`): the main thread raises at its next bytecode, within a
block of compiled work, and else the watchdog ends the process ``GRACE`` s after the signal,
or ``GRACE`` s after a handled interrupt that did not end the block: at most ``2 GRACE``
(2.5 s) of wall time, in which the process can spend at most ``2 GRACE`` CPU seconds per
core. The bound that does not depend on the machine's load is therefore on the CPU time the
process spends after the signal (:data:`CPU_BOUND`: a missed interrupt spends the minutes of
work left); the wall time is bounded too, with a margin that holds on a loaded machine
(:data:`BOUND`: a process that gets a small share of the cores, as under ``nice`` beside
busy ones, takes many times its CPU time to end), which catches a process that waits idle.
The watchdog that covers one long compiled call that cannot be cut into blocks is tested on
such a call directly.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from acrobot._interrupt import GRACE

from . import _at_work

#: The wall-time bound [s]: far above the watchdog's two grace periods, for a loaded machine
#: (under ``nice -n 19`` beside two busy processes on 2 cores, simulate took 9.5 s to end
#: after the signal, for 0.28 CPU s), far below the minutes a missed interrupt runs on.
BOUND = 60.0
#: Cores the child can run on: its threads spend at most this many CPU seconds per second.
CORES = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
#: The CPU-time bound [s] after the signal, independent of load: ``2 GRACE`` of wall time on
#: every core, plus 1 s for the one-line message and the exit.
CPU_BOUND = 2 * GRACE * CORES + 1.0
#: Seconds after which a child that has not ended is killed (a hang, not a measurement).
HANG = 120.0


def cpu_seconds(pid: int) -> float | None:
    """CPU time [s] process ``pid`` has spent so far, its threads and waited-for children
    included (what :func:`os.wait4` reports at its end); None without ``/proc``."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = stat.rsplit(")", 1)[1].split()  # after "pid (comm)", which may hold spaces
    utime, stime, cutime, cstime = (int(v) for v in fields[11:15])  # fields 14-17 of proc(5)
    return (utime + stime + cutime + cstime) / os.sysconf("SC_CLK_TCK")


def signal_and_wait(proc: subprocess.Popen) -> tuple[float, float | None, int, int]:
    """SIGINT ``proc`` and wait for its end (killed after :data:`HANG` s); returns (wall
    seconds from the signal to the end, CPU seconds it spent meanwhile or None, exit status
    of :func:`os.wait4`, peak resident memory [bytes])."""
    cpu0 = cpu_seconds(proc.pid)
    guard = threading.Timer(HANG, proc.kill)
    guard.start()
    try:
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        _, status, usage = os.wait4(proc.pid, 0)
        elapsed = time.monotonic() - t0
    finally:
        guard.cancel()
    cpu = None if cpu0 is None else usage.ru_utime + usage.ru_stime - cpu0
    return elapsed, cpu, status, usage.ru_maxrss * 1024


def assert_prompt(what: str, elapsed: float, cpu: float | None) -> None:
    """The process ended within what the mechanism guarantees after the signal."""
    assert elapsed < BOUND, f"{what}: {elapsed:.2f} s after SIGINT"
    if cpu is not None:
        assert cpu < CPU_BOUND, f"{what}: {cpu:.2f} CPU s after SIGINT"


def interrupt(
    args: list[str], cwd: Path, until: Callable[[], bool] | None = None
) -> tuple[float, float | None, int, str, int]:
    """Run ``acrobot <args>``, SIGINT it once it is at work (and once ``until()`` holds);
    returns (wall seconds from SIGINT to the end, CPU seconds meanwhile or None, exit code,
    stderr, peak resident memory [bytes])."""
    proc, before = _at_work.start(args, cwd=cwd, stdout=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + HANG  # a bound on a hung child, not a measurement
        while until is not None and not until() and time.monotonic() < deadline:
            time.sleep(0.01)
        assert proc.poll() is None, f"ended before the signal: {proc.stderr.read()}"
        elapsed, cpu, status, peak = signal_and_wait(proc)
    finally:
        if proc.returncode is None and proc.poll() is None:
            proc.kill()
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = "".join(before) + proc.stderr.read()
    proc.stderr.close()
    return elapsed, cpu, proc.returncode, err, peak


def test_the_program_skips_interpreter_teardown_after_ctrl_c(tmp_path):
    """``acrobot`` itself (``main()`` without arguments, as the console script calls it) ends
    with ``os._exit`` after its error line (:func:`acrobot._interrupt.exit_now`): the
    interpreter's teardown of the numerical stack, a second or more on a loaded machine, is
    skipped, so no exit handler runs. (The branch was unreachable once: ``argv`` was
    reassigned from ``sys.argv`` before the check ``argv is None``.)"""
    prelude = "import atexit, sys\natexit.register(lambda: sys.stderr.write('TEARDOWN\\n'))\n"
    proc, before = _at_work.start(LONG_RUNS["simulate"], prelude=prelude, cwd=tmp_path,
                                  stdout=subprocess.DEVNULL)  # fmt: skip
    try:
        _, _, status, _ = signal_and_wait(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
    err = "".join(before) + proc.stderr.read()
    proc.stderr.close()
    assert os.waitstatus_to_exitcode(status) == 130, err
    assert err.strip().splitlines()[-1] == "acrobot simulate: error: interrupted", err
    assert "TEARDOWN" not in err, err


#: ``acrobot robustness`` of a million starts, the request of defect 1 made small enough per
#: start to be accepted (named controller and categories: its size does not grow with the
#: defaults, as 1500 starts of the 7 default controllers grew past the bound).
ROBUSTNESS_MILLION = ["robustness", "--controllers", "lqr", "--categories", "velocity_noise",
                      "--velocity-noise", "0.1", "--n-starts", "1000000",
                      "--t-final", "1"]  # fmt: skip

#: A run of minutes for every command (a few seconds of it are used).
LONG_RUNS = {
    "simulate": ["simulate", "--t-final", "3000"],  # 5000 s is above the memory bound
    "basin": ["basin", "--thp", "-180,180,60", "--tha", "-180,180,60", "--t-final", "30"],
    "tune": ["tune", "--n", "30", "--budget", "1000"],
    "kapitza": ["kapitza", "--t-final", "3000"],
    "compare": ["compare", "--set", "random", "--n", "20000"],
    # a million starts (defect 1) under the step bound (5e9): one controller, the nominal
    # case and one velocity-noise level, 1 s each, 2e6 runs x 1e3 steps = 2e9 steps
    "robustness": ROBUSTNESS_MILLION,
    "reproduce": ["reproduce", "--out", "repro", "--quiet"],
}


@pytest.mark.parametrize("command", list(LONG_RUNS))
def test_sigint_during_a_long_run_ends_it_promptly_with_exit_130(command, tmp_path):
    elapsed, cpu, code, err, _ = interrupt(LONG_RUNS[command], tmp_path)
    assert code == 130, err
    assert err.strip().splitlines()[-1] == f"acrobot {command}: error: interrupted", err
    assert "Traceback" not in err
    assert_prompt(command, elapsed, cpu)


def test_robustness_of_a_million_starts_stops_promptly_in_bounded_memory(tmp_path):
    """Defect 1: ``--n-starts 1000000`` ignored Ctrl-C for minutes; now it works in blocks.
    The process's peak covers what is made for all starts before the first block (starts,
    result columns); the draws made per block are checked next, in-process."""
    elapsed, cpu, code, err, peak = interrupt(LONG_RUNS["robustness"], tmp_path)
    assert code == 130, err
    assert_prompt("robustness", elapsed, cpu)
    assert peak < 1.5e9, f"{peak / 1e9:.2f} GB resident"


def test_robustness_of_a_million_starts_draws_its_noise_per_block(monkeypatch):
    """The request of :data:`ROBUSTNESS_MILLION` through :func:`robustness_benchmark`: each
    call of the perturbed kernel gets a block of rows and the velocity noise of those rows
    only (the whole case's would be 1e6 x 1001 x 2 doubles, 16 GB); the kernel is replaced by
    a recorder and the run ends at the first noise block."""
    from acrobot import LQR, AcrobotParams
    from acrobot.analysis.robustness import RobustnessConfig, benchmark, robustness_benchmark
    from acrobot.batch.engine import BLOCK_ROWS, BLOCK_STEPS

    class Seen(Exception):
        pass

    calls = []

    def recorder(p_rows, specs, x0s, n, dt, **kw):
        calls.append((len(x0s), n, kw.get("vnoise")))
        if kw.get("vnoise") is not None:
            raise Seen
        k = len(x0s)
        return {"k_fail": np.full(k, -1), "last_out": np.full(k, -1), "max_dev": np.zeros(k),
                "max_abs_torque": np.zeros(k), "effort": np.zeros(k)}  # fmt: skip

    monkeypatch.setattr(benchmark, "run_perturbed", recorder)
    p = AcrobotParams.paper()
    cfg = RobustnessConfig(n_starts=10**6, t_final=1.0, categories=("velocity_noise",),
                           velocity_noise=(0.1,))  # fmt: skip
    with pytest.raises(Seen):
        robustness_benchmark(p, {"lqr": LQR(p)}, cfg)
    n = calls[0][1]
    assert n == 1000
    assert all(rows <= BLOCK_ROWS and rows * (n + 1) <= BLOCK_STEPS for rows, _, _ in calls)
    nominal = calls[:-1]  # the whole nominal case, block after block, then one noise block
    assert len(nominal) > 1000 and sum(rows for rows, _, _ in nominal) == 10**6
    assert all(v is None for _, _, v in nominal)
    rows, _, vnoise = calls[-1]
    assert vnoise.shape == (rows, n + 1, 2) and vnoise.nbytes <= 16 * BLOCK_STEPS


def test_interrupted_basin_keeps_its_store_and_releases_the_lock(tmp_path):
    from acrobot.analysis.sweep import BOOKKEEPING, DONE

    store = tmp_path / "b.zarr"
    args = ["basin", "--thp", "-180,180,40", "--tha", "-180,180,40", "--t-final", "30",
            "--chunk-rows", "16", "--store", str(store)]  # fmt: skip
    done = store / BOOKKEEPING / DONE / "c"
    elapsed, cpu, code, err, _ = interrupt(args, tmp_path, until=lambda: _count(done) >= 2)
    assert code == 130, err
    assert_prompt("basin", elapsed, cpu)
    # the CLI's error line is the last: nothing after it (a write of Zarr's, under way when
    # the interrupt came, is awaited before the lock is released: no asyncio report at exit
    # of a task destroyed pending, tests/test_store.py)
    lines = err.splitlines()
    assert lines[-1] == "acrobot basin: error: interrupted", err
    if len(lines) > 1:  # stopped between two blocks (else, on a very loaded machine, by the
        # watchdog: the same state as after a SIGKILL, which the store is made for)
        kept = int(lines[-2].split(": interrupted: ")[1].split(" of 100 chunks are kept in")[0])
        assert kept in (_count(done), _count(done) - 1), err  # -1: its marker was written
        # as the interrupt came, before it was counted
    assert not (tmp_path / ".b.zarr.lock").exists()  # released, or removed by the watchdog
    assert _count(done) >= 2  # finished chunks are kept (resuming them: tests/test_basin.py)


def _count(done: Path) -> int:
    return len([f for f in os.listdir(done) if "partial" not in f]) if done.is_dir() else 0


_LONG_CALL = textwrap.dedent("""
    import sys, math, signal, threading, time
    signal.signal(signal.SIGINT, signal.default_int_handler)  # as in _at_work.PROGRAM
    import numpy as np
    from acrobot import AcrobotParams, LQR
    from acrobot._interrupt import prompt_interrupt
    from acrobot.kernels import controller_spec, simulate_row
    p = AcrobotParams.paper()
    spec = controller_spec(LQR(p))
    x0 = np.zeros(4)
    simulate_row(p.as_array(), spec, x0, 10, 1e-3, None, math.inf, 1e5)  # compiled, cached

    def in_the_call(start=time.process_time()):
        # 0.5 s of CPU after entering the block, all of it spent in the call below
        while time.process_time() - start < 0.5:
            time.sleep(0.005)
        sys.stderr.write("READY\\n")
        sys.stderr.flush()

    with prompt_interrupt("interrupted by the watchdog", 130):
        threading.Thread(target=in_the_call, daemon=True).start()
        try:
            # one compiled call of many seconds: nothing returns to Python meanwhile
            simulate_row(p.as_array(), spec, x0, 3 * 10**7, 1e-3, None, math.inf, 1e5)
        except KeyboardInterrupt:
            sys.exit(3)  # too late: the watchdog must have ended the process already
    sys.exit(4)
""")


def test_watchdog_ends_one_long_compiled_call_promptly():
    proc = subprocess.Popen([sys.executable, "-c", _LONG_CALL], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert proc.stderr.readline().strip() == "READY"
        assert proc.poll() is None
        elapsed, cpu, status, _ = signal_and_wait(proc)
    finally:
        if proc.returncode is None and proc.poll() is None:
            proc.kill()
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read()
    proc.stderr.close()
    assert proc.returncode == 130 and err.strip() == "interrupted by the watchdog", err
    assert_prompt("the long call", elapsed, cpu)
