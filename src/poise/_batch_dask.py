"""The Dask engine of :mod:`poise.batch` (private): chunks of stances as tasks of a
:class:`dask.distributed.Client` (imported only when a client is given).

A chunk travels as one ``bytes`` object each way (its items pickled once by the client, its
results pickled once by the worker), not as Python objects: on Dask a task's arguments are
pickled by the client, unpickled and pickled again by the scheduler, and a result of many small
numpy arrays travels as one frame per array. With ``bytes`` the scheduler only copies a buffer
and the client does the same serialization work per stance as for local processes (measured in
``benchmarks/bench_batch.py``; see ``docs/batch.md``, "What to expect").
"""

from __future__ import annotations

import pickle


def run_pickled(blob: bytes, method: str, tol: float, options: dict) -> bytes:
    """:func:`poise.batch.run_chunk` on a pickled list of items; the results pickled (the Dask task).

    Parameters
    ----------
    blob : bytes
        ``pickle.dumps(items)``, ``items`` as :func:`poise.batch.run_chunk`.
    method, tol, options
        As :func:`poise.region`.

    Returns
    -------
    bytes
        ``pickle.dumps(list of StanceResult)``, one per item in the order of the items.
    """
    from .batch import run_chunk

    return pickle.dumps(run_chunk(pickle.loads(blob), method, tol, options), protocol=pickle.HIGHEST_PROTOCOL)  # noqa: S301 (our own client's bytes)


class _Dask:
    def __init__(self, client):
        from distributed import wait

        self.client = client
        self._wait = wait
        try:
            threads = sum(client.nthreads().values())
        except Exception:  # an adaptive cluster with no worker yet
            threads = 0
        self.window = max(4, 3 * threads)

    def submit(self, items, method, tol, options):
        blob = pickle.dumps(list(items), protocol=pickle.HIGHEST_PROTOCOL)
        return self.client.submit(run_pickled, blob, method, tol, options, pure=False)

    def result(self, fut):
        return pickle.loads(fut.result())  # noqa: S301 (our own workers' bytes)

    def first_done(self, futures):
        return self._wait(futures, return_when="FIRST_COMPLETED").done

    def close(self, *, cancel: bool = False):
        pass


#: Dask settings for a cluster that computes batches of stances (read when a scheduler, nanny or
#: worker starts: ``with dask.config.set(DASK_CONFIG): ...``, or environment variables for
#: ``dask worker``; see ``docs/batch.md``). A task holds the GIL for its whole run, so every
#: wake-up of a worker's event loop takes the GIL from it; the defaults wake it about 150 times a
#: second, and the statistical profiler (a walk of the task thread's stack every 10 ms) cost 15-25 %
#: of the workers' CPU time in ``benchmarks/bench_batch.py``.
DASK_CONFIG = {
    "distributed.worker.profile.enabled": False,  # no stack sampling of the task thread (the dashboard's profile)
    "distributed.admin.tick.interval": "200ms",  # the event loop's responsiveness check (default 20 ms)
    "distributed.admin.system-monitor.interval": "2s",  # CPU / memory / network gauges (default 500 ms)
    "distributed.worker.memory.monitor-interval": "1s",  # the memory limits' check (default 100 ms)
}


def local_client(n_workers: int | None = None, **kwargs):
    """A :class:`dask.distributed.Client` on a new ``LocalCluster`` set up for batches of stances.

    ``n_workers`` worker processes of one thread each (the work holds the GIL), started under
    :data:`DASK_CONFIG`, no dashboard, and a worker plugin that imports poise and loads its
    compiled kernels on every worker (:func:`poise.batch.warm_up`, also on a worker that the
    nanny restarts). ``client.close()`` closes the cluster too.

    Parameters
    ----------
    n_workers : int, optional
        Worker processes; default the cores this process may use (:func:`poise.batch.cpu_count`).
    **kwargs
        Passed to :class:`dask.distributed.LocalCluster` (through ``Client``), overriding
        ``threads_per_worker=1``, ``processes=True``, ``dashboard_address=None``.

    Returns
    -------
    dask.distributed.Client

    Raises
    ------
    InputError
        ``n_workers`` not a positive int.
    MissingExtraError
        dask.distributed is not installed (the ``batch`` extra).
    """
    import numpy as np

    from .errors import InputError, MissingExtraError

    if n_workers is None:
        from .batch import cpu_count

        n_workers = cpu_count()
    if isinstance(n_workers, bool) or not isinstance(n_workers, (int, np.integer)) or n_workers < 1:
        raise InputError(f"n_workers must be a positive int, got {n_workers!r}")
    try:
        import dask
        import distributed
    except ImportError:
        raise MissingExtraError('local_client needs dask.distributed: pip install "poise[batch]"') from None
    from ._batch_plugin import WarmUp

    settings = {"threads_per_worker": 1, "processes": True, "dashboard_address": None, **kwargs}
    with dask.config.set(DASK_CONFIG):
        client = distributed.Client(n_workers=int(n_workers), **settings)
    try:
        # (Client.register_plugin is distributed >= 2023.9; register_worker_plugin before it)
        register = getattr(client, "register_plugin", None) or client.register_worker_plugin
        register(WarmUp(), name="poise-warm-up")
    except BaseException:
        client.close()
        raise
    return client
