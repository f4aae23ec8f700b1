"""Reaching a Dask cluster for a sweep (:mod:`acrobot.analysis.sweep`, "Running on a Dask
cluster"): an address or a client, checked before any work, with one line for what fails."""

from __future__ import annotations

import logging
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

#: Seconds allowed to reach a Dask scheduler [s].
CONNECT_TIMEOUT = 5.0
#: Seconds to wait for a first Dask worker once the scheduler answers [s].
WORKER_WAIT = 10.0


@contextmanager
def _quiet_distributed() -> Iterator[None]:
    """Silence distributed's connection warnings (the caller reports one line itself)."""
    loggers = [logging.getLogger(n) for n in ("distributed", "distributed.client", "tornado")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for lg, lv in zip(loggers, levels, strict=True):
            lg.setLevel(lv)


def _probe(address: str, timeout: float) -> None:
    """Open and close one connection to ``address`` (own event loop, own thread); raises."""
    import asyncio

    from distributed.comm import connect

    async def probe() -> None:
        comm = await connect(address, timeout=timeout)
        await comm.close()

    error: list[BaseException] = []

    def target() -> None:
        try:
            asyncio.run(probe())
        except BaseException as e:  # handed to the caller
            error.append(e)

    thread = threading.Thread(target=target, name="acrobot-dask-probe", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    if thread.is_alive():
        raise TimeoutError(f"no answer from {address} after {timeout:g} s")
    if error:
        raise error[0]


def _connect(scheduler: Any, timeout: float) -> tuple[Any, bool, str]:
    """``(client, owned, address)`` for a scheduler address or an existing Client."""
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - a dependency of the package
        raise ValueError(
            "a scheduler was given but dask.distributed is not installed "
            "(pip install 'dask[distributed]')"
        ) from None
    if isinstance(scheduler, Client):
        return scheduler, False, str(scheduler.scheduler.address)
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise ValueError(f"scheduler must be an address like tcp://HOST:8786, got {scheduler!r}")
    address = scheduler.strip()
    from distributed.comm import registry
    from distributed.comm.addressing import parse_address

    scheme, _ = parse_address(address)
    if scheme not in registry.backends:  # a Client would fail, then hang at exit
        raise ValueError(
            f"unknown scheme {scheme!r} in scheduler address {address!r} "
            f"(use {', '.join(sorted(registry.backends))}, e.g. tcp://HOST:8786)"
        )
    with _quiet_distributed():
        try:
            _probe(address, timeout)  # a Client that failed to connect hangs at exit
            client = Client(address, timeout=timeout, set_as_default=False)
        except Exception as e:  # OSError, TimeoutError, ValueError for a malformed address
            reason = " ".join(str(e).split()) or type(e).__name__
            if isinstance(e, MemoryError):  # read a frame length from something else
                reason = "it answers, but not as a Dask scheduler"
            raise ValueError(
                f"cannot connect to the Dask scheduler at {address!r} within {timeout:g} s "
                f"({reason})"
            ) from None
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT)
        except Exception:
            client.close()
            raise ValueError(
                f"the Dask scheduler at {address!r} has no worker after {WORKER_WAIT:g} s "
                f"(start one: dask worker {address})"
            ) from None
    return client, True, address
