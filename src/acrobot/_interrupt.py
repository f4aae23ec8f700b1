"""Ctrl-C within about a second, also while the main thread is inside compiled code.

Python runs its SIGINT handler (and so raises :class:`KeyboardInterrupt`) only between two
bytecodes of the main thread: a call into a numba kernel is not interrupted until it
returns. The package therefore works in blocks (:data:`acrobot.batch.engine.BLOCK_STEPS`
trajectory-steps per compiled call), so that the interrupt normally surfaces within a
fraction of a second and the command stops cleanly (finished chunks kept in their store,
exit code 130). :func:`prompt_interrupt` is the safety net for a call that cannot be cut
into blocks (one very long run in a kernel without time blocks): a watchdog thread learns
of the signal at once (``signal.set_wakeup_fd``); if the main thread has not started
handling it after ``grace`` seconds, or has not left the block ``grace`` seconds after the
handler ran (the exception was swallowed, e.g. inside numba's compiler during a first
compile), the watchdog runs the registered hard-exit callbacks
(:func:`on_hard_exit`: e.g. a store lock removes its file), prints the one-line message and
ends the process with the exit code (``os._exit``). What an abrupt exit leaves is what a
SIGKILL leaves, which every store of the package survives (a rerun resumes it).
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

__all__ = ["prompt_interrupt", "on_hard_exit", "exit_now", "GRACE"]

#: Seconds the main thread has to start handling Ctrl-C before the watchdog ends the process
#: (a block of compiled work takes 0.1-0.4 s, more on a heavily loaded machine).
GRACE = 1.25

_callbacks: dict[int, Callable[[], None]] = {}
_callbacks_lock = threading.Lock()


def on_hard_exit(callback: Callable[[], None]) -> Callable[[], None]:
    """Register ``callback`` to run before a watchdog exit; returns a function removing it."""
    key = id(callback)
    with _callbacks_lock:
        _callbacks[key] = callback

    def remove() -> None:
        with _callbacks_lock:
            _callbacks.pop(key, None)

    return remove


def exit_now(code: int, message: str | None = None) -> None:
    """End the process at once: run the :func:`on_hard_exit` callbacks, flush the standard
    streams, write ``message`` (one line) on stderr, ``os._exit(code)``.

    For an interrupted command line only: the interpreter's teardown of the numerical stack
    (numba, llvmlite, SciPy, xarray, ...) takes about a second, more on a loaded machine,
    which Ctrl-C should not have to wait for. Every file the package writes is closed by
    then, and every store is consistent at any moment.
    """
    with _callbacks_lock:
        callbacks = list(_callbacks.values())
    for cb in callbacks:
        try:
            cb()
        except Exception:  # nothing may keep the process from ending
            pass
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:  # closed or broken
            pass
    try:
        if message is not None:
            os.write(2, (message + "\n").encode("utf-8", "replace"))
    finally:
        os._exit(code)


@contextmanager
def prompt_interrupt(
    message: str = "acrobot: error: interrupted", code: int = 130, grace: float = GRACE
) -> Iterator[None]:
    """Within the block, Ctrl-C ends the process after ``grace`` s at the latest.

    Only in the main thread and with Python's default SIGINT handler in place (otherwise,
    e.g. under a test runner that installed its own, the block runs unchanged). The handler
    raises :class:`KeyboardInterrupt` as Python's does; the previous handler and wakeup
    descriptor are restored on leaving.
    """
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return
    reader, writer = socket.socketpair()
    writer.setblocking(False)
    handled = threading.Event()
    done = threading.Event()

    def handler(signum, frame):
        handled.set()
        raise KeyboardInterrupt

    def watch() -> None:
        while not done.is_set():
            try:
                data = reader.recv(64)
            except OSError:
                return
            if not data or done.is_set():
                return
            if signal.SIGINT not in data:
                continue
            if not handled.wait(grace) and not done.is_set():
                exit_now(code, message)
            # handled, but the block must also end: a KeyboardInterrupt raised where a
            # library catches it (numba's compiler does, during a first compile) is lost,
            # and the command would go on working
            if not done.wait(grace) and handled.is_set():
                exit_now(code, message)
            handled.clear()

    try:
        old_fd = signal.set_wakeup_fd(writer.fileno(), warn_on_full_buffer=False)
    except ValueError:  # not the main thread of the main interpreter after all
        reader.close()
        writer.close()
        yield
        return
    old_handler = signal.signal(signal.SIGINT, handler)
    thread = threading.Thread(target=watch, name="acrobot-interrupt-watchdog", daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        signal.signal(signal.SIGINT, old_handler)
        signal.set_wakeup_fd(old_fd)
        writer.close()  # the watchdog's recv returns b"": it ends
        thread.join(1.0)
        reader.close()
