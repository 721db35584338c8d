"""Worker processes of a parallel sweep, started before the serial set-up.

A loky worker takes about a second to start (a fresh interpreter that imports NumPy,
SciPy and the model). :func:`start_workers` launches the pool as the first thing a
sweep command does, so that start-up overlaps the main process's own imports,
setup validation and variant building; :func:`executor` returns the same pool when
the work is submitted. This module imports nothing heavy until it starts a pool.
"""

from __future__ import annotations

import importlib
import os
from typing import Any

__all__ = ["AUTO_PARALLEL_SPEEDS", "IDLE_TIMEOUT", "ONE_CAR_PARALLEL_SPEEDS", "THREAD_ENV",
           "cores", "effective_jobs", "executor", "start_workers"]

#: With ``n_jobs=0`` (auto) a sweep runs in process below this many speeds in total
#: (setups to compute x analysis speeds, about 0.06 ms each): starting worker
#: processes would cost more than it saves (measured on 2 cores: 80 setups on two
#: circuits 1.3-1.4 s in process against 1.7-2.2 s with two workers, even at 240).
#: Above it, all cores.
AUTO_PARALLEL_SPEEDS = 40_000
#: With ``n_jobs=0`` (auto) the index of one car (``aeroride pmi``) is computed in
#: process below this many analysis speeds (over the car and its baseline), else on all
#: cores.
ONE_CAR_PARALLEL_SPEEDS = 4_000

#: Seconds an idle worker waits for work before it exits.
IDLE_TIMEOUT = 300
#: One BLAS/OpenMP thread per worker: the matrices are small (8 x 8) and the workers
#: already use every core.
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def effective_jobs(n_jobs: int, n_points: int, n_speeds: int) -> int:
    """Worker processes for ``n_points`` setups of ``n_speeds`` speeds each (``n_jobs``:
    0 auto, -1 all cores, else that many); 1 means in process."""
    if n_jobs == 1:
        return 1
    if n_jobs == 0 and n_points * n_speeds < AUTO_PARALLEL_SPEEDS:
        return 1
    jobs = cores() if n_jobs <= 0 else n_jobs
    return max(1, min(jobs, n_points))


def cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on every platform
        return os.cpu_count() or 1


def executor(jobs: int) -> Any:
    """The reusable loky pool of ``jobs`` worker processes (started if needed).

    The same arguments every time, so a pool started by :func:`start_workers` is the
    one the work is submitted to.
    """
    # joblib's flavour of the loky pool: ``Parallel`` (the speed chunks of one car)
    # shares the process-wide loky pool and expects it.
    from joblib.executor import get_memmapping_executor

    return get_memmapping_executor(jobs, timeout=IDLE_TIMEOUT, env=THREAD_ENV)


def _warm_up(module: str) -> None:
    """Import ``module`` in a worker (what its first task would do)."""
    importlib.import_module(module)


def start_workers(jobs: int, module: str) -> None:
    """Start ``jobs`` worker processes and have them import ``module`` (the engine whose
    functions the work will run, e.g. ``"aeroride_cli.sweep.engine"``), without waiting.

    Nothing is started for ``jobs`` below 2 (the sweep runs in process). The module is
    named rather than imported here, so the main process does not pay for its import
    before the workers start.
    """
    if jobs < 2:
        return
    ex = executor(jobs)
    for _ in range(jobs):
        ex.submit(_warm_up, module)
