"""The Dask engine of :mod:`poise.batch` (private): chunks of stances as tasks of a
:class:`dask.distributed.Client` (imported only when a client is given)."""

from __future__ import annotations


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
        from .batch import run_chunk

        return self.client.submit(run_chunk, items, method, tol, options, pure=False)

    def first_done(self, futures):
        return self._wait(futures, return_when="FIRST_COMPLETED").done

    def close(self, *, cancel: bool = False):
        pass
