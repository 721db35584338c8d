"""Optional dask.distributed engine (``pip install 'aeroride[dask]'``).

:func:`dask_client` connects a :class:`dask.distributed.Client` to a running
scheduler, or starts a local cluster of worker *processes* (one thread each: the
work is many small NumPy calls, which threads would serialise on the GIL); a sweep
sends its chunks of setups with ``client.map``. :func:`dask_context` also selects
joblib's ``dask`` backend, so ``Parallel()`` runs on the cluster inside it (the speed
chunks of ``aeroride pmi``). The workers must be able to import ``aeroride_cli``
(install aeroride on every worker machine, same version): they receive plain data
(cars, settings, speed arrays) and return variance densities.
"""

from __future__ import annotations

import os
import ssl
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from aeroride_cli.errors import InputError

#: Seconds a scheduler has to accept the connection, complete the dask handshake and
#: answer an identity request (all of it: a silent peer cannot stretch it).
CONNECT_TIMEOUT = 10.0

_TLS_HELP = ("set the dask configuration distributed.comm.tls.ca-file, "
             "distributed.comm.tls.client.cert and distributed.comm.tls.client.key "
             "(e.g. the environment variables DASK_DISTRIBUTED__COMM__TLS__CA_FILE, "
             "..._CLIENT__CERT, ..._CLIENT__KEY), or use tcp:// on a trusted network")


class _Refused(Exception):
    """The peer is not a usable dask scheduler (the message says why)."""


def _connection_args(scheduler: str) -> dict[str, Any]:
    """Client connection arguments from the dask configuration (TLS certificates)."""
    from distributed.security import Security

    try:
        args: dict[str, Any] = Security().get_connection_args("client")
    except (OSError, ValueError) as exc:      # unreadable or invalid certificate files
        raise _Refused(f"the TLS configuration cannot be used ({exc}); {_TLS_HELP}") from None
    if scheduler.startswith("tls://") and args.get("ssl_context") is None:
        raise _Refused("a tls:// address needs TLS certificates (a CA file, a client "
                       "certificate and its key) and the dask configuration gives none "
                       f"that can be used: {_TLS_HELP}")
    return args


async def _identity(scheduler: str, timeout: float, args: dict[str, Any]) -> Any:
    """Connect, complete the dask handshake and ask the peer who it is."""
    from distributed.comm import connect

    comm = await connect(scheduler, timeout=timeout, **args)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def _describe(exc: BaseException) -> str:
    """``Type: message`` of an exception, with its cause when it has no message."""
    text = str(exc) or (str(exc.__cause__) if exc.__cause__ is not None else "")
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def check_scheduler(scheduler: str, timeout: float | None = None) -> None:
    """Check that ``scheduler`` is a dask.distributed scheduler, within ``timeout`` s.

    Opens one connection, completes the dask handshake and an ``identity`` request
    under one wall-clock limit (in a thread of its own, so a peer that accepts and
    then stays silent, or sends bytes of another protocol, cannot hold it longer).

    Raises
    ------
    InputError
        With one paragraph naming the address and what went wrong (unreachable, no
        answer in time, another protocol, TLS without certificates).
    """
    import asyncio

    limit = CONNECT_TIMEOUT if timeout is None else timeout
    where = f"the dask scheduler {scheduler!r}"
    outcome: dict[str, Any] = {}

    def run() -> None:
        try:
            args = _connection_args(scheduler)
            outcome["reply"] = asyncio.run(asyncio.wait_for(
                _identity(scheduler, limit, args), timeout=limit))
        except BaseException as exc:  # noqa: BLE001 - reported to the caller below
            outcome["error"] = exc

    worker = threading.Thread(target=run, name="aeroride-dask-check", daemon=True)
    worker.start()
    worker.join(limit + 0.5)
    if worker.is_alive() or isinstance(outcome.get("error"), TimeoutError):
        raise InputError(
            f"{where} accepted no dask connection within {limit:g} s (the handshake "
            "included): is it the scheduler's port (8786 by default), not the dashboard "
            "or another service, and is it up?", key="--scheduler")
    exc = outcome.get("error")
    if isinstance(exc, _Refused):
        raise InputError(f"cannot use {where}: {exc}", key="--scheduler")
    cause = exc.__cause__ if exc is not None and exc.__cause__ is not None else exc
    if isinstance(cause, ssl.SSLError):
        raise InputError(f"the TLS handshake with {where} failed ({cause}): is it a dask "
                         "scheduler with TLS, and do the certificates of the dask "
                         "configuration match it?", key="--scheduler")
    if isinstance(exc, OSError):
        raise InputError(f"cannot reach {where}: {_describe(exc)}", key="--scheduler")
    reply = outcome.get("reply")
    if exc is None and isinstance(reply, dict) and reply.get("type") not in (None, "Scheduler"):
        raise InputError(f"{where} is a dask {reply.get('type')}, not a scheduler: give the "
                         "scheduler's address (tcp://HOST:8786 by default)", key="--scheduler")
    if exc is not None or not (isinstance(reply, dict) and reply.get("type") == "Scheduler"):
        if isinstance(exc, MemoryError):
            what = "its first bytes announce a message larger than memory"
        elif exc is not None:
            what = _describe(exc)
        else:
            what = f"it answered {type(reply).__name__} {str(reply)[:60]!r}"
        raise InputError(
            f"{where} does not speak the dask protocol ({what}); give the address of a "
            "dask.distributed scheduler (tcp://HOST:8786 by default; for tls:// the "
            "certificates its TLS setup expects)", key="--scheduler")


@contextmanager
def dask_client(scheduler: str | None, n_workers: int = 0) -> Iterator[Any]:
    """A connected dask.distributed client, closed (with its local cluster) at the end.

    Parameters
    ----------
    scheduler : str or None
        ``tcp://HOST:PORT`` (or ``tls://``) of a running scheduler, checked first by
        :func:`check_scheduler`; None starts a local cluster of worker processes for
        the duration of the context.
    n_workers : int
        Processes of the local cluster; 0 or -1: one per core.

    Raises
    ------
    InputError
        When dask.distributed is not installed or the scheduler cannot be used.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise InputError("--backend dask needs dask.distributed: pip install 'aeroride[dask]'"
                         ) from exc
    cluster = None
    try:
        if scheduler:
            start = time.monotonic()
            check_scheduler(scheduler)
            left = max(1.0, CONNECT_TIMEOUT - (time.monotonic() - start))
            client = Client(scheduler, timeout=left, set_as_default=True)
        else:
            workers = n_workers if n_workers > 0 else (os.cpu_count() or 1)
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster, set_as_default=True)
    except (OSError, TimeoutError) as exc:
        if cluster is not None:
            cluster.close()
        raise InputError(f"cannot reach the dask scheduler {scheduler!r}: {exc}",
                         key="--scheduler") from None
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


@contextmanager
def dask_context(scheduler: str | None, n_workers: int = 0) -> Iterator[None]:
    """Connect a dask.distributed client (:func:`dask_client`) and select joblib's
    ``dask`` backend.

    Raises
    ------
    InputError
        When dask.distributed is not installed or the scheduler cannot be reached.
    """
    from joblib import parallel_config

    with dask_client(scheduler, n_workers), parallel_config(backend="dask"):
        yield
