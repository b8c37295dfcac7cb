"""Many stances at once: :func:`regions` on this process, on local worker processes or on a Dask cluster.

The work per stance is small (about 1-30 ms), so stances travel in chunks: one task computes a
chunk of stances and sends back one compact :class:`StanceResult` per stance (numpy arrays and
scalars, a few kB each, never a :class:`~poise.Region` with its Python objects per vertex). A
stance that fails gives a result with ``status == "error"`` and the message; the batch goes on.

The same chunked task runs in three places:

- ``workers=None``: in this process, one stance after the other;
- ``workers=N``: ``N`` local processes (:class:`concurrent.futures.ProcessPoolExecutor`);
- ``client=``: a :class:`dask.distributed.Client`, so any Dask deployment (``client.submit`` per
  chunk, the chunk pickled into one ``bytes`` object each way; Dask does the scheduling, retries
  tasks of a lost worker and moves the data). :func:`local_client` starts a ``LocalCluster`` set up
  for batches (:data:`DASK_CONFIG`).

At most a few chunks per worker are in flight at any time, so a batch of any length streams in
constant memory.
"""

from __future__ import annotations

import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._batch_dask import DASK_CONFIG, local_client
from ._batch_engines import check_engine, run_chunks  # noqa: F401 (public through poise.batch)
from ._batch_table import COLUMNS, _pyarrow, arrow_schema, to_arrow  # noqa: F401 (_pyarrow: for poise batch)
from .contacts import Contacts
from .errors import InputError, MissingExtraError, PoiseError

__all__ = [
    "regions", "StanceResult", "WorkerLostError", "BATCH_STATUSES", "COLUMNS", "arrow_schema", "to_arrow",
    "local_client", "DASK_CONFIG",
]  # fmt: skip

#: Values of :attr:`StanceResult.status`: a region's status, or ``"error"``.
BATCH_STATUSES = ("bounded", "empty", "unbounded", "degenerate", "error")

#: Options of :func:`poise.region` that a batch passes on (per stance).
_OPTIONS = {"cone", "sides", "box", "max_solves", "solver", "tol_lift", "tol_slide", "pieces"}

_NO_POLY = np.zeros((0, 2))
_NO_POLY.setflags(write=False)


class WorkerLostError(PoiseError, RuntimeError):
    """A local worker process died (killed, out of memory, crashed) while computing a chunk.

    The results of the chunks that finished before were already delivered; run the remaining
    stances again (``poise batch`` does so by itself when re-run).
    """


@dataclass(frozen=True, eq=False)
class StanceResult:
    """The compact result of one stance of a batch: arrays and scalars only (cheap to pickle).

    Attributes
    ----------
    index : int
        0-based position of the stance in the input.
    name : str
        The stance's name (``Contacts.name``), ``""`` when it has none or could not be read.
    status : str
        The region's status (``"bounded"``, ``"empty"``, ``"unbounded"``, ``"degenerate"``), or
        ``"error"`` when the stance failed (then :attr:`error` says why).
    method : str
        ``"analytic"``, ``"numeric"``, ... (see :attr:`poise.Region.method`); ``""`` on error.
    area, area_outer : float
        Areas of the inner and outer polygons [m^2]; ``nan`` on error.
    gap : float
        ``(area_outer - area) / area`` [-]; ``nan`` when empty or on error.
    hausdorff : float
        Hausdorff distance between the inner and outer polygons [m]; ``nan`` when empty or on error.
    inner, outer : ndarray, shape (n, 2) and (m, 2)
        The certified inner and outer polygons, counter-clockwise [m]; ``(0, 2)`` when empty or on error.
    piece_types : tuple of str
        Types of the analytic boundary pieces, counter-clockwise (``"two-contact"``, ``"SSI"``,
        ``"SSS"``); empty for numeric regions.
    n_solves : int
        Conic or linear programs solved.
    converged, certified : bool
        As :attr:`poise.Region.converged` and :attr:`poise.Region.certified` (False on error).
    time : float
        Wall time spent on this stance in the worker [s] (reading the scene included).
    error : str
        ``""``, or on error the exception's type and message (``"InputError: ..."``).
    warnings : tuple of str
        Messages of the warnings the stance raised (for example a region that did not converge).
    source : str
        Where the stance came from (a file and line, for ``poise batch``); ``""`` for the API.
    """

    index: int
    name: str
    status: str
    method: str = ""
    area: float = math.nan
    area_outer: float = math.nan
    gap: float = math.nan
    hausdorff: float = math.nan
    inner: np.ndarray = field(default_factory=lambda: _NO_POLY)
    outer: np.ndarray = field(default_factory=lambda: _NO_POLY)
    piece_types: tuple = ()
    n_solves: int = 0
    converged: bool = False
    certified: bool = False
    time: float = 0.0
    error: str = ""
    warnings: tuple = ()
    source: str = ""

    @property
    def ok(self) -> bool:
        """Whether the stance was computed (``status != "error"``)."""
        return self.status != "error"

    @classmethod
    def from_region(cls, index: int, reg, *, seconds: float = 0.0, caught=(), source: str = "") -> StanceResult:
        """The compact record of a :class:`~poise.Region` (drops the contacts, vertices and pieces)."""
        empty = reg.status == "empty"

        def poly(p):
            a = np.ascontiguousarray(p, dtype=float).reshape(-1, 2)
            a.setflags(write=False)
            return a

        area, area_outer = float(reg.area), float(reg.area_outer)  # (each once: Region.gap recomputes both)
        if empty:
            gap = math.nan
        elif reg.status == "degenerate" or area == 0:
            gap = 0.0 if area_outer == 0 else math.inf
        else:
            gap = (area_outer - area) / area  # as Region.gap
        return cls(
            index=int(index),
            name=str(reg.contacts.name or ""),
            status=reg.status,
            method=str(reg.method),
            area=area,
            area_outer=area_outer,
            gap=gap,
            hausdorff=math.nan if empty else _hausdorff(reg),
            inner=poly(reg.inner),
            outer=poly(reg.outer),
            piece_types=_piece_types(reg),
            n_solves=int(reg.n_solves),
            converged=bool(reg.converged),
            certified=bool(reg.certified),
            time=float(seconds),
            warnings=tuple(caught),
            source=source,
        )

    def to_row(self) -> dict[str, Any]:
        """One row of ``poise batch``'s output: plain Python values, ``None`` for missing numbers."""

        def num(v):
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "index": int(self.index),
            "name": self.name,
            "source": self.source,
            "status": self.status,
            "method": self.method or None,
            "area": num(self.area),
            "area_outer": num(self.area_outer),
            "gap": num(self.gap),
            "hausdorff": num(self.hausdorff),
            "inner": self.inner.tolist(),
            "outer": self.outer.tolist(),
            "piece_types": list(self.piece_types),
            "n_solves": int(self.n_solves),
            "converged": bool(self.converged),
            "certified": bool(self.certified),
            "time": float(self.time),
            "error": self.error or None,
            "warnings": list(self.warnings),
        }

    def __repr__(self) -> str:
        if not self.ok:
            return f"<StanceResult #{self.index} error {self.error!r}>"
        return (
            f"<StanceResult #{self.index} {self.status} method={self.method} area={self.area:.6g} m^2 "
            f"gap={self.gap:.2e} pieces={len(self.piece_types)} time={self.time * 1e3:.2f} ms>"
        )


def _hausdorff(reg) -> float:
    """:attr:`poise.Region.hausdorff`, the same value without its all-pairs cost (about 10 ms for the
    350-point polygons of an analytic region at tol 1e-6: three times the region itself)."""
    known = reg.__dict__.get("hausdorff") if hasattr(reg, "__dict__") else None
    if known is not None:
        return float(known)
    return hausdorff_nested(np.asarray(reg.inner, dtype=float), np.asarray(reg.outer, dtype=float))


def hausdorff_nested(inner: np.ndarray, outer: np.ndarray, *, compiled: bool = True) -> float:
    """Hausdorff distance between nested convex polygons ``inner ⊆ outer`` (both counter-clockwise) [m],
    in ``O((n + m) w)`` instead of all pairs (``w`` a few hill-climbing steps).

    It is attained at a vertex ``q`` of ``outer`` (as in :func:`poise._polygon.hausdorff`). For ``q``
    outside ``inner``, ``dist(q, inner) = max_u (u . q - h(u))`` over unit ``u`` (``h`` the support
    function of ``inner``); the maximand is concave in the angle of ``u`` where it is positive, so the
    signed distances ``s_i(q)`` of ``q`` to the edge lines, in edge order, rise and then fall over the
    edges with ``s_i(q) > 0``. Starting from the edge that the ray from the centroid through ``q``
    crosses (where ``s_i(q) > 0``), a hill-climb finds the edge of largest ``s_i(q)``, and the nearest
    point of ``inner`` lies on it or at its ends: the distance is the one to that edge (and, for
    collinear neighbours, to the two edges on each side).

    Parameters
    ----------
    inner : ndarray, shape (n, 2)
    outer : ndarray, shape (m, 2)
    compiled : bool
        Use the compiled kernel (``poise._margin_kernel``, the same steps in scalar code) when numba
        is at hand; False keeps numpy (the tests compare the two).

    Returns
    -------
    float
        ``0`` when every outer vertex is in ``inner``; ``nan`` when one polygon is empty.
    """
    from . import _polygon

    if compiled and len(inner) >= 3 and len(outer) >= 3:
        from . import _margin_kernel
        from ._jit import lazy

        fast = lazy(_margin_kernel._HAUSDORFF, _margin_kernel.hausdorff_kernel)
        if fast is not None:
            got = fast(np.ascontiguousarray(inner, dtype=float), np.ascontiguousarray(outer, dtype=float))
            if got >= 0:
                return float(got)
    if len(inner) >= 3:
        step = np.roll(inner, -1, axis=0) - inner
        inner = inner[np.hypot(step[:, 0], step[:, 1]) > 0]
    if len(inner) < 3 or len(outer) < 3 or not abs(_polygon.area(inner)) > 0:
        return _polygon.hausdorff(inner, outer)
    n = len(inner)
    a = inner
    c = inner.mean(axis=0)
    ang = np.unwrap(np.arctan2(inner[:, 1] - c[1], inner[:, 0] - c[0]))
    if not (np.diff(ang) > 0).all():  # (not ccw around its centroid: not a convex ccw polygon)
        return _polygon.hausdorff(inner, outer)
    e = np.roll(inner, -1, axis=0) - a
    length2 = (e * e).sum(axis=1)
    normal = np.column_stack([e[:, 1], -e[:, 0]]) / np.sqrt(length2)[:, None]  # outward (ccw)
    offset = (normal * a).sum(axis=1)
    aq = np.arctan2(outer[:, 1] - c[1], outer[:, 0] - c[0])
    aq = ang[0] + np.mod(aq - ang[0], 2 * np.pi)
    idx = np.searchsorted(ang, aq, side="right") - 1  # the edge the ray from c through q crosses
    idx %= n

    def sd(i):
        return (normal[i] * outer).sum(axis=1) - offset[i]

    cur = sd(idx)
    outside = cur > 0
    if not outside.any():
        return 0.0
    for _ in range(n):
        left, right = sd((idx - 1) % n), sd((idx + 1) % n)
        move = np.where(right > cur, 1, np.where(left > cur, -1, 0)) * outside
        if not move.any():
            break
        idx = (idx + move) % n
        cur = np.maximum(cur, np.where(move > 0, right, left))
    q = outer[outside]
    best = np.full(len(q), np.inf)
    for k in (-2, -1, 0, 1, 2):
        i = (idx[outside] + k) % n
        t = np.clip(((q - a[i]) * e[i]).sum(axis=1) / length2[i], 0.0, 1.0)
        p = a[i] + t[:, None] * e[i]
        best = np.minimum(best, np.hypot(q[:, 0] - p[:, 0], q[:, 1] - p[:, 1]))
    return float(best.max())


def _piece_types(reg) -> tuple:
    """The types of a region's pieces, from its compact arrays when it has them (not building the pieces)."""
    types = getattr(reg, "piece_types", None)
    if types is None:
        known = reg.known_pieces()  # (batches do not trace numeric regions' pieces)
        # the stacked pieces' types, without building (and decoding the forces of) every piece
        types = known.types if hasattr(known, "types") else [p.type for p in known]
    return tuple(str(t) for t in types)


# ---------------------------------------------------------------------------------------------
# the task: one chunk of stances, run wherever the chunk is sent


def _error(index: int, exc: BaseException, *, name: str = "", seconds: float = 0.0, source: str = "") -> StanceResult:
    msg = str(exc).strip() or repr(exc)
    return StanceResult(
        index=int(index), name=name, status="error", error=f"{type(exc).__name__}: {msg}", time=seconds, source=source
    )


def _stance_of(kind: str, payload, source: str) -> Contacts:
    """The Contacts of one item of a chunk (see :func:`run_chunk`)."""
    if kind == "contacts":
        return payload
    if kind == "bad":
        raise InputError(f"a stance must be a poise.Contacts, got {payload}")
    from . import scenes

    if kind not in ("json", "yaml"):  # pragma: no cover (the batch module builds the items)
        raise InputError(f"unknown stance kind {kind!r}")
    data = scenes.read_text(payload, kind, source=source)
    return scenes.parse_scene(data, source=source)


def run_chunk(items, method: str, tol: float, options: dict) -> list[StanceResult]:
    """Compute one chunk of stances (the task that is sent to a worker).

    Parameters
    ----------
    items : list of (int, str, object, str)
        ``(index, kind, payload, source)``: ``kind`` is ``"contacts"`` (payload a
        :class:`~poise.Contacts`), ``"json"`` or ``"yaml"`` (payload a scene's text, read here so
        that the reading is done in parallel too and a bad scene is an error of its stance), or
        ``"bad"`` (payload the description of an item that is not a stance).
    method, tol, options
        As :func:`poise.region`.

    Returns
    -------
    list of StanceResult
        One per item, in the order of ``items``. Never raises for one stance's failure.
    """
    from .api import region

    options = dict(options)
    typed = bool(options.pop("pieces", False))  # trace numeric regions' typed pieces (issue 15)
    out = []
    for index, kind, payload, source in items:
        t0 = time.perf_counter()
        name = ""
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                contacts = _stance_of(kind, payload, source)
                name = str(contacts.name or "")
                reg = region(contacts, tol=tol, method=method, **options)
                if typed:
                    reg.pieces  # noqa: B018 (traced now, inside the timing and the warnings' record)
            messages = tuple(f"{w.category.__name__}: {w.message}" for w in caught)
            out.append(StanceResult.from_region(index, reg, seconds=time.perf_counter() - t0, caught=messages, source=source))
        except Exception as exc:  # one stance's failure is its result, not the batch's
            out.append(_error(index, exc, name=name, seconds=time.perf_counter() - t0, source=source))
    return out


def _worker_init(parent: int) -> None:
    """Start of a local worker process: leave Ctrl-C to the parent, exit when the parent is gone
    (a killed parent leaves no orphans computing on), load the compiled kernel once."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch():
        while True:
            time.sleep(0.5)
            try:
                os.kill(parent, 0)
            except ProcessLookupError:
                os._exit(1)
            except OSError:  # pragma: no cover (alive, but another user's: cannot happen for our parent)
                pass

    threading.Thread(target=watch, name="poise-batch-parent-watch", daemon=True).start()
    warm_up()


def warm_up() -> None:
    """Load (or compile) every numba kernel (:func:`poise.load_kernels`: the analytic boundary's,
    the numeric region's, the polygon distances of each result row), so the first chunk of a fresh
    worker is not slower than the others. Safe to call on Dask workers (``client.run(warm_up)``)."""
    from . import _jit
    from .boundary import _kernels

    _kernels.kernel()
    _jit.load_all()


# ---------------------------------------------------------------------------------------------
# the public API


def check_options(method: str, tol: float, options: dict) -> None:
    """Refuse a bad ``method``, ``tol`` or option name before any work (shared with ``poise batch``)."""
    if method not in ("auto", "numeric", "analytic"):
        raise InputError(f"method must be 'auto', 'numeric' or 'analytic', got {method!r}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) or not (math.isfinite(tol) and tol > 0):
        raise InputError(f"tol must be a positive number, got {tol!r}")
    unknown = sorted(set(options) - _OPTIONS)
    if unknown:
        raise InputError(f"unknown option(s) {unknown} for a batch; poise.region takes {sorted(_OPTIONS)}")


def make_progress(progress, total: int | None, *, initial: int = 0, desc: str = "stances"):
    """A progress callback ``(n_new) -> None`` plus a closer, from ``progress`` as in :func:`regions`."""
    if progress is None:
        progress = sys.stderr.isatty() and _has_tqdm()
    if progress is False:
        return (lambda n: None), (lambda: None)
    if callable(progress) and progress is not True:
        done = [initial]

        def step(n):
            done[0] += n
            progress(done[0], total)

        return step, (lambda: None)
    try:
        from tqdm.auto import tqdm
    except ImportError:
        raise MissingExtraError('progress=True needs tqdm: pip install "poise[batch]"') from None
    try:
        width, height = os.get_terminal_size(sys.stderr.fileno())
    except (OSError, ValueError, AttributeError):
        width = height = 0
    # (tqdm draws nothing on a terminal that reports no size, e.g. a fresh pty: assume 80 x 24)
    size = {"dynamic_ncols": True} if width > 0 and height > 0 else {"ncols": 80, "nrows": 24}
    bar = tqdm(total=total, initial=initial, unit="stance", desc=desc, file=sys.stderr, smoothing=0.1, **size)
    return bar.update, bar.close


def _has_tqdm() -> bool:
    try:
        import tqdm  # noqa: F401
    except ImportError:
        return False
    return True


def _items(stances) -> Iterator:
    for index, s in enumerate(stances):
        if isinstance(s, Contacts):
            yield index, "contacts", s, ""
        else:
            yield index, "bad", f"{type(s).__name__} ({_short(s)})", ""


def _short(obj) -> str:
    try:
        text = repr(obj)
    except Exception:
        text = "?"
    return text if len(text) <= 60 else text[:57] + "..."


def _cut(items: Iterable, want) -> Iterator:
    """``(chunk number, list of items)`` from an iterable, lazily; each chunk has ``want(done)``
    items (``done`` the number of items in the chunks before), the last one what is left."""
    chunk: list = []
    key = done = 0
    size = want(done)
    for item in items:
        chunk.append(item)
        if len(chunk) >= size:
            yield key, chunk
            key += 1
            done += len(chunk)
            chunk = []
            size = want(done)
    if chunk:
        yield key, chunk


def chunked(items: Iterable, size: int) -> Iterator:
    """``(chunk number, list of up to size items)`` from an iterable, lazily."""
    return _cut(items, lambda done: size)


def tapered(items: Iterable, size: int, total: int, parallel: int) -> Iterator:
    """:func:`chunked`, with the chunks shrinking towards the end of a batch of known length
    ``total``: each chunk has at most ``remaining / (2 * parallel)`` stances and at least
    ``size / 8`` (a task's overhead stays small against its work), so that the workers finish
    together instead of one of them computing a last full chunk alone."""
    floor = max(1, size // 8)
    return _cut(items, lambda done: max(floor, min(size, math.ceil((int(total) - done) / (2 * parallel)))))


def _parallel(workers=None, client=None) -> int:
    """The number of tasks that run at once on an engine (1 in this process)."""
    if client is not None:
        try:
            return max(1, sum(client.nthreads().values()))
        except Exception:  # pragma: no cover (no worker yet)
            return 1
    return 1 if workers is None else int(workers)


def default_chunk_size(workers=None, client=None, total: int | None = None) -> int:
    """Stances per task: large enough that a task's overhead (about 1 ms locally, a few ms on Dask)
    is small against its work (1-30 ms per stance), small enough to keep every worker busy (at
    least 4 tasks per worker when the batch's length ``total`` is known)."""
    if client is None and workers is None:
        return 16
    base = 64 if client is not None else 32
    parallel = _parallel(workers, client)
    if total is None:
        return base
    return max(1, min(base, math.ceil(total / (4 * parallel))))


def regions(
    stances: Iterable[Contacts],
    *,
    method: str = "auto",
    tol: float = 1e-6,
    workers: int | None = None,
    client=None,
    progress: bool | Callable | None = None,
    chunk_size: int | None = None,
    **options,
) -> Iterator[StanceResult]:
    """The feasible CoM regions of many stances, on this process, local processes or a Dask cluster.

    Parameters
    ----------
    stances : iterable of Contacts
        Any iterable, a generator too; it is read lazily, a few chunks ahead of the results. An
        item that is not a :class:`~poise.Contacts` gives an ``"error"`` result at its index.
    method : {"auto", "numeric", "analytic"}
        As :func:`poise.region`.
    tol : float
        As :func:`poise.region`.
    workers : int, optional
        ``None`` (default): compute in this process. ``N``: in ``N`` local worker processes.
    client : dask.distributed.Client, optional
        Compute on this Dask cluster (needs ``poise`` importable on its workers). Not with ``workers``.
    progress : bool or callable, optional
        ``None`` (default): a tqdm bar on stderr when stderr is a terminal (and tqdm is installed).
        ``True``/``False``: always/never. A callable is called as ``progress(done, total)`` after
        each chunk (``total`` is ``None`` when ``stances`` has no length).
    chunk_size : int, optional
        Stances per task (default 16 in this process; 32 for local processes and 64 on Dask, or
        fewer so that each worker gets at least 4 tasks when ``stances`` has a length). On
        workers or Dask, with ``stances`` of known length, the last chunks are smaller
        (:func:`tapered`), so that the workers finish together.
    **options
        Passed to :func:`poise.region` for every stance (``cone``, ``sides``, ``box``,
        ``max_solves``, ``solver``, ``tol_lift``, ``tol_slide``), except ``pieces=True``: trace the
        typed pieces of numeric regions too (:func:`poise.typed_pieces`, 8-10 times the cost of the
        region), so that their ``piece_types`` are filled. Without it a numeric stance's
        ``piece_types`` is empty; analytic stances always have theirs.

    Returns
    -------
    iterator of StanceResult
        A lazy iterator, one result per stance **in input order** (``list(...)`` for a list).
        Work starts at the first ``next()``; closing the iterator early stops the workers. The
        arguments are checked at the call, before any work.

    Raises
    ------
    InputError
        A bad ``method``, ``tol``, ``workers``, ``chunk_size`` or option name (at the call).
    WorkerLostError
        A local worker process died (while iterating; results before it were delivered).

    Examples
    --------
    >>> import numpy as np, poise
    >>> from poise.testing import random_tame_tripod
    >>> rng = np.random.default_rng(0)
    >>> stances = (random_tame_tripod(rng) for _ in range(3))
    >>> [(r.index, r.method, r.ok) for r in poise.regions(stances, progress=False)]
    [(0, 'analytic', True), (1, 'analytic', True), (2, 'analytic', True)]
    """
    check_options(method, tol, options)
    if isinstance(stances, (Contacts, str, bytes)) or not isinstance(stances, Iterable):
        raise InputError(f"stances must be an iterable of poise.Contacts, got {type(stances).__name__}")
    check_engine(workers, client)  # now; processes start only when the iterator is first advanced
    try:
        total = len(stances)  # type: ignore[arg-type]
    except TypeError:
        total = None
    if chunk_size is None:
        chunk_size = default_chunk_size(workers, client, total)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise InputError(f"chunk_size must be a positive int, got {chunk_size!r}")
    step, close = make_progress(progress, total)
    return _ordered_results(stances, method, tol, options, workers, client, int(chunk_size), step, close, total)


def _ordered_results(stances, method, tol, options, workers, client, chunk_size, step, close, total=None):
    parallel = _parallel(workers, client)
    if total is not None and parallel > 1:
        chunks = tapered(_items(stances), chunk_size, total, parallel)  # (the workers finish together)
    else:
        chunks = chunked(_items(stances), chunk_size)
    try:
        for _, results in run_chunks(chunks, method=method, tol=tol, options=options, workers=workers, client=client):
            step(len(results))
            yield from results
    finally:
        close()


def cpu_count() -> int:
    """Cores this process may use (``os.sched_getaffinity`` where available)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover (macOS, Windows)
        return os.cpu_count() or 1
