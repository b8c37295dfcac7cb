"""A Dask worker plugin that warms up poise on every worker (private; imports dask.distributed:
imported only by :func:`poise.batch.local_client`, and on the workers)."""

from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin


class WarmUp(WorkerPlugin):
    """Run :func:`poise.batch.warm_up` when a worker starts (or at registration on the running ones):
    imports poise and loads its compiled kernels before the first task."""

    idempotent = True  # (registered again by another client: nothing to redo on running workers)

    def setup(self, worker):
        from .batch import warm_up

        warm_up()
