"""The command line started as the program, saying on stderr when it is at work.

For the Ctrl-C tests: the signal must land inside the command's run, past its imports and
the loading of compiled kernels, however loaded the machine is. A watcher thread of the
child samples the main thread's stack: once ``acrobot.cli.main`` is inside the command
(``args._run``) and no import is under way, it counts the process's CPU time, and after
:data:`WORK_CPU` seconds of it inside the run (CPU time, not wall time: the same on a quiet
and on a loaded machine) it writes ``AT WORK`` on stderr. The test waits for that line.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

#: CPU seconds the command must have spent inside its run before it counts as at work.
WORK_CPU = 0.5

#: ``python -c PROGRAM CMD ARGS...`` runs ``acrobot CMD ARGS...`` as the console script does.
PROGRAM = textwrap.dedent(f"""
    import linecache, os, signal, sys, threading, time
    # as from a terminal: a parent that ignores SIGINT (a background job's shell, nohup)
    # passes the ignoring on, and the program would never see the signal the test sends
    signal.signal(signal.SIGINT, signal.default_int_handler)
    CLI_MAIN = os.path.join("acrobot", "cli", "__init__.py")

    def in_run(frame):
        run = importing = False
        while frame is not None:
            code = frame.f_code
            importing = importing or code.co_filename.startswith("<frozen importlib")
            if code.co_name == "main" and code.co_filename.endswith(CLI_MAIN):
                run = "_run(" in linecache.getline(code.co_filename, frame.f_lineno)
            frame = frame.f_back
        return run and not importing

    def watch():
        main, start = threading.main_thread().ident, None
        while True:
            frame = sys._current_frames().get(main)
            if frame is None:
                return
            if in_run(frame):
                start = time.process_time() if start is None else start
                if time.process_time() - start >= {WORK_CPU!r}:
                    sys.stderr.write("AT WORK\\n")
                    sys.stderr.flush()
                    return
            del frame
            time.sleep(0.005)

    threading.Thread(target=watch, daemon=True).start()
    from acrobot.cli import main
    sys.argv = ["acrobot", *sys.argv[1:]]
    sys.exit(main())
""")


def start(args: list[str], prelude: str = "", **popen) -> tuple[subprocess.Popen, list[str]]:
    """Start ``acrobot <args>`` (after the Python lines ``prelude``) and return once it is at
    work: the process (stderr a text pipe) and the lines it wrote on stderr before. Fails if
    it ends first."""
    proc = subprocess.Popen(
        [sys.executable, "-c", prelude + PROGRAM, *args], stderr=subprocess.PIPE, text=True,
        **popen,
    )  # fmt: skip
    before = []
    for line in proc.stderr:
        if line.strip() == "AT WORK":
            return proc, before
        before.append(line)
    proc.wait()
    raise AssertionError(f"acrobot {args[0]} ended before it was at work: {''.join(before)}")
