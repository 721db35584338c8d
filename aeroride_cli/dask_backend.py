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
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from aeroride_cli.errors import InputError

#: Seconds to wait for the scheduler to answer.
CONNECT_TIMEOUT = "10s"


@contextmanager
def dask_client(scheduler: str | None, n_workers: int = 0) -> Iterator[Any]:
    """A connected dask.distributed client, closed (with its local cluster) at the end.

    Parameters
    ----------
    scheduler : str or None
        ``tcp://HOST:PORT`` of a running scheduler; None starts a local cluster of
        worker processes for the duration of the context.
    n_workers : int
        Processes of the local cluster; 0 or -1: one per core.

    Raises
    ------
    InputError
        When dask.distributed is not installed or the scheduler cannot be reached.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise InputError("--backend dask needs dask.distributed: pip install 'aeroride[dask]'"
                         ) from exc
    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=True)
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
