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
