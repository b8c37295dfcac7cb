"""The engines of :mod:`poise.batch` (private): run chunks of stances in this process, in local
processes, or on a Dask cluster (:mod:`poise._batch_dask`), a bounded number of chunks in flight."""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator

import numpy as np

from .errors import InputError, MissingExtraError


class _Done:
    """A finished 'future' (the in-process engine)."""

    def __init__(self, value):
        self._value = value

    def result(self):
        return self._value


class _InProcess:
    window = 1

    def submit(self, items, method, tol, options):
        from .batch import run_chunk

        return _Done(run_chunk(items, method, tol, options))

    def result(self, fut):
        return fut.result()

    def first_done(self, futures):
        return set(futures)

    def close(self, *, cancel: bool = False):
        pass


class _Processes:
    def __init__(self, n: int):
        import concurrent.futures as cf
        import multiprocessing as mp

        # forkserver: children start from a clean, single-threaded process (safe whatever threads
        # the caller runs, e.g. a progress bar or a Dask client), with poise imported once
        methods = mp.get_all_start_methods()
        ctx = mp.get_context("forkserver" if "forkserver" in methods else "spawn")
        if ctx.get_start_method() == "forkserver":
            ctx.set_forkserver_preload(["poise.batch", "poise.boundary"])
        self._cf = cf
        from .batch import _worker_init, run_chunk

        self._run = run_chunk
        self.pool = cf.ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),))
        self.window = 3 * n

    def submit(self, items, method, tol, options):
        return self.pool.submit(self._run, items, method, tol, options)

    def result(self, fut):
        return fut.result()

    def first_done(self, futures):
        return self._cf.wait(futures, return_when=self._cf.FIRST_COMPLETED).done

    def close(self, *, cancel: bool = False):
        self.pool.shutdown(wait=True, cancel_futures=cancel)


def _engine(workers, client):
    check_engine(workers, client)
    if client is not None:
        from ._batch_dask import _Dask

        return _Dask(client)
    if workers is None:
        return _InProcess()
    return _Processes(int(workers))


def check_engine(workers, client) -> None:
    """Refuse a bad ``workers``/``client`` pair before any work."""
    if client is not None:
        if workers is not None:
            raise InputError("give workers= (local processes) or client= (a Dask cluster), not both")
        try:
            import distributed
        except ImportError:
            raise MissingExtraError('client= needs dask.distributed: pip install "poise[batch]"') from None
        if not isinstance(client, distributed.Client):
            raise InputError(f"client must be a dask.distributed.Client, got {type(client).__name__}")
        return
    if workers is None:
        return
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InputError(f"workers must be None (this process) or a positive int (local processes), got {workers!r}")


def run_chunks(
    chunks: Iterable, *, method: str, tol: float, options: dict, workers=None, client=None, ordered: bool = True
) -> Iterator:
    """Run chunks of stance items (see :func:`run_chunk`) on an engine, a bounded number in flight.

    Parameters
    ----------
    chunks : iterable of (key, list of items)
        Read lazily, a few chunks ahead of the results.
    ordered : bool
        True: yield in the order of ``chunks``. False: as they finish (``poise batch`` writes
        each finished chunk at once).

    Yields
    ------
    (key, list of StanceResult)

    Raises
    ------
    WorkerLostError
        A local worker process died.
    """
    check_engine(workers, client)
    return _drive(workers, client, chunks, method, tol, options, ordered)


def _drive(workers, client, chunks, method, tol, options, ordered):
    """The loop of :func:`run_chunks`. The window is refilled as soon as any chunk finishes, in
    order too: a finished chunk waits for the earlier ones (at most ``2 * engine.window`` chunks
    held, running or waiting) instead of its worker waiting for new work while an earlier, longer
    chunk is computed."""
    from collections import deque
    from concurrent.futures.process import BrokenProcessPool

    engine = _engine(workers, client)
    pending: dict = {}
    ready: dict = {}  # finished, waiting for an earlier chunk (ordered): key -> (result, error)
    order: deque = deque()  # keys submitted and not yet yielded, in submission order (ordered)
    it = iter(chunks)
    exhausted = False
    finished = False
    try:
        while True:
            while not exhausted and len(pending) < engine.window and len(pending) + len(ready) < 2 * engine.window:
                try:
                    key, items = next(it)
                except StopIteration:
                    exhausted = True
                    break
                try:
                    pending[key] = engine.submit(items, method, tol, options)
                except BrokenProcessPool:  # (Python 3.10 reports a dead worker at the next submit)
                    raise _lost() from None
                order.append(key)
            if not pending and not ready:
                finished = True
                return
            if ordered and order[0] in ready:
                keys = []
            elif engine.window == 1:
                keys = list(pending)
            else:
                done = engine.first_done(list(pending.values()))
                keys = [k for k, f in pending.items() if f in done]
            for key in keys:
                ready[key] = _outcome(engine, pending.pop(key))
            turn = []
            if ordered:
                while order and order[0] in ready:
                    turn.append(order.popleft())
            else:
                turn = keys
                for key in keys:
                    order.remove(key)
            for key in turn:
                res, error = ready.pop(key)
                if error is not None:  # (raised in its turn: the chunks before it are delivered)
                    raise error
                yield key, res
    finally:
        if not finished:
            for f in pending.values():
                cancel = getattr(f, "cancel", None)
                if cancel is not None:
                    cancel()
        engine.close(cancel=not finished)


def _lost():
    from .batch import WorkerLostError

    return WorkerLostError("a worker process died (killed or out of memory) while computing a chunk of stances")


def _outcome(engine, fut) -> tuple:
    """``(results, None)`` of a finished chunk, or ``(None, WorkerLostError)`` when its worker died."""
    from concurrent.futures.process import BrokenProcessPool

    from .batch import WorkerLostError

    try:
        return engine.result(fut), None
    except BrokenProcessPool:
        return None, _lost()
    except Exception as exc:
        if type(exc).__name__ != "KilledWorker":  # (run_chunk itself never raises)
            raise
        return None, WorkerLostError(f"Dask gave up on a chunk of stances: the workers that ran it died ({exc})")
