"""The storage of a search's Optuna study: opening an RDB storage (SQLite, PostgreSQL) with a
heartbeat, and the storage URL masked wherever it is printed or stored."""

from __future__ import annotations

import re
import warnings
from typing import Any

import numpy as np

from ...extras import require

__all__ = ["HEARTBEAT_S", "mask_url", "open_storage", "scrub"]

#: Seconds SQLite waits for a lock held by another process.
_SQLITE_TIMEOUT = 60.0
#: Seconds between the heartbeats of a running trial in a stored study: a trial whose worker
#: has been silent for twice as long (killed, its host down) is marked failed by the next
#: worker that looks, and its parameters are tried again once (Optuna's heartbeat).
HEARTBEAT_S = 30


def mask_url(url: str | None) -> str | None:
    """``url`` with its password replaced by ``***`` (``postgresql://me:***@host/db``): the only
    form of a storage URL that is printed, stored or put in a message."""
    if url is None:
        return None
    try:
        from sqlalchemy.engine import make_url

        u = make_url(url)
    except Exception:  # not a URL SQLAlchemy reads: hide whatever sits between : and @
        return re.sub(r"(//[^/:@]*:)[^@/]*@", r"\1***@", url)
    return url if u.password is None else u.render_as_string(hide_password=True)


def scrub(text: str, url: str | None) -> str:
    """``text`` with ``url`` masked (:func:`mask_url`) and its password, raw or URL-decoded,
    replaced by ``***`` wherever else it appears (e.g. in a driver's error message)."""
    if url is None:
        return text
    text = text.replace(url, mask_url(url) or "")
    m = re.search(r"//[^/:@]*:([^@/]*)@", url)
    if m and m.group(1):
        from urllib.parse import unquote

        for pw in {m.group(1), unquote(m.group(1))}:
            text = text.replace(pw, "***")
    return text


def _import_optuna():
    optuna = require("optuna", "tune", "the gain search")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def open_storage(url: str, heartbeat: int = HEARTBEAT_S):
    """An Optuna RDB storage on ``url`` (``sqlite:///file.db``, ``postgresql://...``; any URL
    SQLAlchemy reads) with a heartbeat every ``heartbeat`` seconds: a running trial silent for
    ``2 * heartbeat`` s is failed by the next worker that looks, and retried once.

    Raises
    ------
    ValueError
        The storage cannot be opened; the message shows the URL masked (:func:`mask_url`).
    """
    optuna = _import_optuna()
    import inspect

    from optuna.storages import RDBStorage

    heartbeat = _positive_int(heartbeat, "heartbeat")
    url = _with_driver(url)
    if url.startswith("sqlite"):
        engine = {"connect_args": {"timeout": _SQLITE_TIMEOUT}}
    else:  # a server: drop connections it closed, do not hang on an unreachable host
        engine = {"pool_pre_ping": True}  # type: ignore[dict-item]
        if url.startswith("postgres"):
            engine["connect_args"] = {"connect_timeout": 30}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # experimental / deprecated-argument warnings
        try:
            retry = optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=1)
            hook = "heartbeat_stale_trial_callback"
        except AttributeError:  # Optuna < 4.9
            retry = optuna.storages.RetryFailedTrialCallback(max_retry=1)
            hook = "failed_trial_callback"
        if hook not in inspect.signature(RDBStorage).parameters:  # pragma: no cover
            hook = "failed_trial_callback"
        for attempt in range(3):
            try:
                return RDBStorage(url, engine_kwargs=engine, heartbeat_interval=heartbeat,
                                  grace_period=2 * heartbeat, **{hook: retry})  # fmt: skip
            except Exception as e:  # sqlalchemy errors: not a database, unreachable server, ...
                text = scrub(str(e), url).split("(Background on")[0].strip()
                # workers started together on a new database race to create its tables: the
                # loser sees "already exists" or a unique key violated, and finds them made
                race = ("already exists", "duplicate key", "UNIQUE constraint", "IntegrityError")
                if attempt < 2 and any(r in text or r in type(e).__name__ for r in race):
                    continue
                raise ValueError(f"cannot open the study storage {mask_url(url)}: {text}") from None
    raise AssertionError("unreachable")  # pragma: no cover


def _with_driver(url: str) -> str:
    """``postgresql://`` names no driver: SQLAlchemy 2.0 then loads psycopg2, 2.1 psycopg 3;
    use whichever of them is installed (the ``storage`` extra installs psycopg 3)."""
    import importlib.util

    scheme, sep, rest = url.partition("://")
    if scheme not in ("postgresql", "postgres") or not sep:
        return url
    for module, driver in (("psycopg", "psycopg"), ("psycopg2", "psycopg2")):
        if importlib.util.find_spec(module) is not None:
            return f"postgresql+{driver}://{rest}"
    return url


def _positive_int(v: Any, what: str) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
        raise ValueError(f"{what} must be a positive integer, got {v!r}")
    return int(v)
