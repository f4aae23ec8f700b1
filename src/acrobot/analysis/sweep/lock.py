"""One writer per store: the ``flock`` beside a sweep store and the message naming its holder
(:mod:`acrobot.analysis.sweep`, "One writer per store")."""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..._interrupt import on_hard_exit


def _short(value: Any, width: int = 48) -> str:
    text = json.dumps(value, sort_keys=True, allow_nan=False, ensure_ascii=False)
    return text if len(text) <= width else text[: width - 3] + "..."


class StoreLocked(ValueError):
    """Another live process writes this store; ``holder`` describes it (pid, host, start)."""

    def __init__(self, message: str, holder: Mapping[str, Any]) -> None:
        super().__init__(message)
        self.holder = dict(holder)


def describe_holder(holder: Mapping[str, Any]) -> str:
    """``"pid 123 on host, since 2026-01-01 12:00:00 UTC (acrobot basin ...)"``."""
    since = holder.get("started")
    when = (
        time.strftime(" since %Y-%m-%d %H:%M:%S UTC", time.gmtime(float(since)))
        if isinstance(since, (int, float))
        else ""
    )
    cmd = holder.get("command")
    what = f" ({_short(cmd, 60).strip(chr(34))})" if cmd else ""
    return f"pid {holder.get('pid', '?')} on {holder.get('host', '?')}{when}{what}"


class StoreLock:
    """One writer per store: an exclusive ``flock`` on ``.<store name>.lock`` beside it.

    The file holds the holder's pid, host, start time and command line (JSON) for the
    message a second writer gets. The kernel releases a ``flock`` when its holder dies, by
    any signal, SIGKILL included: a lock file left behind by a killed writer is therefore
    *stale* by construction (its pid is gone), detected when the next writer locks it, and
    taken over (``taken_over`` describes the dead holder). The holder removes the file when
    it releases the lock; a waiter that locked a removed file sees that the path now names
    another file (or none) and starts again.

    Parameters
    ----------
    store : path-like
        The store directory (need not exist yet).
    """

    def __init__(self, store: str | os.PathLike) -> None:
        store = Path(store).absolute()
        self.path = store.parent / f".{store.name}.lock"
        self.store = store
        self._fd: int | None = None
        self._forget: Callable[[], None] = lambda: None
        self.taken_over: dict[str, Any] | None = None

    def holder(self) -> dict[str, Any]:
        """What the lock file says (empty if absent or unreadable)."""
        try:
            text = self.path.read_text(encoding="utf-8")
            info = json.loads(text) if text.strip() else {}
            return info if isinstance(info, dict) else {}
        except (OSError, ValueError):
            return {}

    def acquire(self, timeout: float | None = 0.0, on_wait: Callable | None = None) -> None:
        """Take the lock, waiting at most ``timeout`` seconds (``None``: as long as it takes).

        Raises
        ------
        StoreLocked
            Still held by a live process after ``timeout`` (one line naming the holder).
        ValueError
            The lock file cannot be created (directory missing or not writable).
        """
        import fcntl

        deadline = None if timeout is None else time.monotonic() + max(0.0, float(timeout))
        waited = False
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as e:
                raise ValueError(
                    f"cannot lock store {str(self.store)!r}: {e.strerror or e} ({self.path})"
                ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                holder = self.holder()
                if deadline is not None and time.monotonic() >= deadline:
                    waited_for = f" after waiting {timeout:g} s" if timeout else ""
                    raise StoreLocked(
                        f"store {str(self.store)!r} is being written by "
                        f"{describe_holder(holder)}{waited_for}; wait for it to finish, or "
                        "use another store",
                        holder,
                    ) from None
                if not waited and on_wait is not None:
                    on_wait(holder)
                waited = True
                time.sleep(0.05)  # short: Ctrl-C while waiting is honoured at once
                continue
            try:
                here = os.fstat(fd)
                now = os.stat(self.path)
            except FileNotFoundError:  # released and removed between our open and flock
                os.close(fd)
                continue
            if (here.st_ino, here.st_dev) != (now.st_ino, now.st_dev):
                os.close(fd)
                continue
            previous = self.holder()
            if previous:  # a file nobody holds: its writer died without releasing it
                self.taken_over = previous
            info = {
                "pid": os.getpid(),
                "host": socket.gethostname(),
                "started": time.time(),
                "command": " ".join(sys.argv) if sys.argv and sys.argv[0] else "python",
            }
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps(info).encode(), 0)
            self._fd = fd
            self._forget = on_hard_exit(self._remove_file)  # Ctrl-C watchdog: no stale file
            return

    def _remove_file(self) -> None:
        try:
            self.path.unlink()
        except OSError:
            pass

    def release(self) -> None:
        """Remove the lock file and unlock (idempotent)."""
        if self._fd is None:
            return
        self._remove_file()
        os.close(self._fd)  # closing the descriptor releases the flock
        self._fd = None
        self._forget()

    @property
    def held(self) -> bool:
        """Whether this object holds the lock."""
        return self._fd is not None
