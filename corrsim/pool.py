"""Process pools whose workers end with their parent.

A worker of a plain ``ProcessPoolExecutor`` outlives a parent killed with SIGKILL (it waits on its task queue
for ever). Here each worker asks the Linux kernel for SIGKILL when its parent dies (``prctl(PR_SET_PDEATHSIG)``)
and, where that is unavailable, a watchdog thread ends it within a second of the parent's death.
"""

from __future__ import annotations

import os
import threading


def _watch_parent(parent: int) -> None:
    import time

    while True:
        if os.getppid() != parent:
            os._exit(1)
        time.sleep(0.5)


def _die_with_parent(parent: int) -> None:
    """Worker initializer: end this process when ``parent`` (the pool's owner) dies."""
    try:
        import ctypes
        import signal

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)          # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:                           # the parent died before the prctl took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def process_pool(workers: int):
    """A ``ProcessPoolExecutor`` of ``workers`` spawned processes (fresh interpreters: no inherited Exudyn state)
    that end when this process ends, however it ends."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_die_with_parent,
                               initargs=(os.getpid(),))


SCHEDULER_TIMEOUT = 10.0     # s to reach a Dask scheduler before giving up


def map_jobs(function, jobs: list, workers: int = 1, scheduler: str | None = None) -> list:
    """``[function(job) for job in jobs]``, on a Dask cluster (``scheduler``: an address, or "local" for a
    ``LocalCluster`` of ``workers`` processes on this machine), on a process pool of ``workers``, or here. Only
    plain data crosses process boundaries: jobs and results must pickle."""
    if scheduler:
        from dask.distributed import Client, LocalCluster

        from .errors import ConfigError

        if scheduler == "local":
            cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        else:
            try:
                cluster, client = None, Client(scheduler, timeout=SCHEDULER_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConfigError(f"cannot connect to the Dask scheduler at {scheduler} "
                                  f"({(str(exc).splitlines() or [type(exc).__name__])[0]})") from None
        try:
            return client.gather(client.map(function, jobs, pure=False))
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    if workers > 1 and len(jobs) > 1:
        with process_pool(min(workers, len(jobs))) as pool:
            return list(pool.map(function, jobs))
    return [function(job) for job in jobs]
