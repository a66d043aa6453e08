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
    """Worker initializer: end this process when ``parent`` (the pool's owner) dies, and quietly on SIGINT."""
    try:
        import ctypes
        import signal

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)          # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:                           # the parent died before the prctl took effect
        os._exit(1)
    import signal

    # Ctrl-C reaches the whole process group: the parent reports it in one line; a worker ends without a word
    signal.signal(signal.SIGINT, lambda *_: os._exit(130))
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


# each worker is one core's worth of work: a BLAS library's own threads in every worker oversubscribe the cores,
# and OpenBLAS threads spin while they wait (a re-evaluation under load took 7-13 times its CPU time so)
_ONE_THREAD = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def single_threaded_workers() -> None:
    """Make processes started from now on use one BLAS thread each, unless the user has set any of the thread
    variables (then theirs apply as given)."""
    if any(name in os.environ for name in _ONE_THREAD):
        return
    for name in _ONE_THREAD:
        os.environ[name] = "1"


def process_pool(workers: int):
    """A ``ProcessPoolExecutor`` of ``workers`` spawned processes (fresh interpreters: no inherited Exudyn state)
    that end when this process ends, however it ends; one BLAS thread each."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    single_threaded_workers()

    return ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_die_with_parent,
                               initargs=(os.getpid(),))


SCHEDULER_TIMEOUT = 10.0     # s to reach a Dask scheduler before giving up


def in_dask_task() -> bool:
    """Whether this code runs inside a task on a Dask worker."""
    try:
        from dask.distributed import get_worker

        get_worker()
        return True
    except (ImportError, ValueError):
        return False


class DaskExecutor:
    """The part of ``concurrent.futures.Executor`` that corrsim uses (``submit``, ``map``, ``shutdown``) on a
    Dask cluster: ``scheduler`` is an address (tcp://host:8786) or "local" for a ``LocalCluster`` of
    ``workers`` processes on this machine. Workers elsewhere must see the run directory's paths (a shared file
    system), as the jobs pass paths, not files. Made inside a task of that cluster (a ``corrsim network`` curve
    whose traffic classes are tasks of their own), it submits to the same cluster through the worker's client,
    and the task leaves its worker's thread pool while it waits for them (Dask's ``worker_client``), so tasks
    waiting on tasks cannot hold every worker."""

    def __init__(self, scheduler: str, workers: int = 1):
        from dask.distributed import Client, LocalCluster

        from corrsim.errors import ConfigError

        import importlib.util

        self.cluster = None
        self.dashboard = None
        self._in_task = None
        if in_dask_task():
            from dask.distributed import worker_client

            self._in_task = worker_client()
            self.client = self._in_task.__enter__()
            return
        if scheduler == "local":
            single_threaded_workers()
            # the dashboard needs bokeh (not a dependency): served on a free port where it is installed
            served = importlib.util.find_spec("bokeh") is not None
            self.cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1, processes=True,
                                        dashboard_address=":0" if served else None)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(scheduler, timeout=SCHEDULER_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConfigError(f"cannot connect to the Dask scheduler at {scheduler} "
                                  f"({(str(exc).splitlines() or [type(exc).__name__])[0]})") from None
            served = True                   # a remote scheduler serves its own, if it has bokeh
        if served:
            self.dashboard = getattr(self.client, "dashboard_link", None)

    def submit(self, function, *args, retries: int = 0):
        """A future with ``.result()``; ``retries``: how often Dask runs the task again where its worker died."""
        return self.client.submit(function, *args, pure=False, retries=retries)

    def map(self, function, jobs):
        return self.client.gather(self.client.map(function, list(jobs), pure=False))

    def shutdown(self) -> None:
        if self._in_task is not None:           # the worker's own client: leave it open, rejoin the pool
            context, self._in_task = self._in_task, None
            context.__exit__(None, None, None)
            return
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.shutdown()


class InProcess:
    """The ``submit`` of an executor that runs each job at once, here (its future holds the result or the
    error)."""

    def submit(self, function, *args):
        from concurrent.futures import Future

        future = Future()
        try:
            future.set_result(function(*args))
        except Exception as exc:
            future.set_exception(exc)
        return future


def executor(workers: int = 1, scheduler: str | None = None):
    """Where parallel work goes: a :class:`DaskExecutor` given a ``scheduler``, a :func:`process_pool` of
    ``workers`` if more than one, else None (here, in this process)."""
    if scheduler:
        return DaskExecutor(scheduler, workers)
    return process_pool(workers) if workers > 1 else None


def map_jobs(function, jobs: list, workers: int = 1, scheduler: str | None = None) -> list:
    """``[function(job) for job in jobs]``, on a Dask cluster (``scheduler``: an address, or "local" for a
    ``LocalCluster`` of ``workers`` processes on this machine), on a process pool of ``workers``, or here. Only
    plain data crosses process boundaries: jobs and results must pickle."""
    if not scheduler and (workers <= 1 or len(jobs) <= 1):
        return [function(job) for job in jobs]
    with executor(workers if scheduler else min(workers, len(jobs)), scheduler) as pool:
        return list(pool.map(function, jobs))
