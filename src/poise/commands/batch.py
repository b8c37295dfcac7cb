"""``poise batch STANCES --out OUT``: the regions of many stances, resumable, on every core or a Dask cluster.

How a run survives an interruption (Ctrl-C, a killed worker, a lost machine, the command itself
killed): the stances are cut into numbered chunks of fixed index ranges. Each finished chunk is
written as one part file in the sidecar folder ``OUT.parts/`` (a temporary name, then an atomic
rename), next to a ``manifest.json`` that names the input (path and content hash), the method, the
tolerance and the chunk size. Re-running the same command finds the folder, checks the manifest,
and computes only the chunks that have no part file. When every chunk is there, ``OUT`` is
assembled part by part into a temporary file inside ``OUT.parts/``, renamed onto ``OUT`` in one
step, and the folder is removed. So ``OUT`` is either absent or complete, a row is never written
twice, and a chunk lost mid-way is computed again (its rows were never written).

A run holds an exclusive lock on ``OUT.parts/.lock`` from opening the folder to removing it (an
advisory ``flock``/``msvcrt`` lock, which the operating system drops when the process ends, however
it ends): a second ``poise batch`` writing the same ``OUT`` at the same time is refused with an
``InputError`` at once, instead of the two deleting each other's files.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import sys
import time
from pathlib import Path

from ._common import check_tol

NAME = "batch"
HELP = "compute the regions of many stances (a JSON-lines file or a folder of scenes) into Parquet or JSON lines"

_FORMATS = {".parquet": "parquet", ".pq": "parquet", ".jsonl": "jsonl", ".ndjson": "jsonl"}
_SCENE_SUFFIXES = {".json": "json", ".yaml": "yaml", ".yml": "yaml"}
_MANIFEST = "manifest.json"
_LOCK = ".lock"
_TAG = "poise-batch-parts"


def add_arguments(parser) -> None:
    parser.add_argument("stances", metavar="STANCES",
                        help="a JSON-lines file with one scene object per line, or a folder of scene files (.json/.yaml/.yml)")
    parser.add_argument("--out", metavar="OUT", required=True,
                        help="the table to write: .parquet (needs poise[batch]) or .jsonl, one row per stance")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="compute in N local worker processes (default: in this process)")
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="compute on the Dask cluster at ADDRESS (e.g. tcp://10.0.0.1:8786; needs poise[batch])")
    parser.add_argument("--method", choices=["auto", "numeric", "analytic"], default="auto",
                        help="auto (default): the analytic boundary for tame three-contact stances, else numeric")
    parser.add_argument("--tol", type=float, default=1e-6, help="as for `poise region` (default 1e-6)")
    parser.add_argument("--chunk-size", type=int, default=None, metavar="C",
                        help="stances per task and per part file (default: from the batch size and the workers; "
                        "a resumed run keeps the first run's)")
    parser.add_argument("--force", action="store_true",
                        help="replace OUT if it exists, and discard the saved parts of a different batch at OUT.parts")


def run(args) -> int:
    from .. import batch
    from .._io import check_output_path
    from ..errors import InputError

    check_tol(args.tol)
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    if args.chunk_size is not None and args.chunk_size < 1:
        raise InputError(f"--chunk-size must be at least 1, got {args.chunk_size}")
    out = Path(args.out)
    fmt = _FORMATS.get(out.suffix.lower())
    if fmt is None:
        raise InputError(f"--out {args.out}: the table must end in {', '.join(_FORMATS)}")
    if fmt == "parquet":
        batch._pyarrow()  # MissingExtraError now, not after the work
    source = _Source(Path(args.stances))
    check_output_path(out, force=args.force, inputs=[source.path])
    parts = Path(str(out) + ".parts")
    if source.path.is_dir() and parts.resolve() == source.path.resolve():
        raise InputError(f"--out {args.out}: its parts folder would be the input folder; choose another name")

    n = source.count()
    workers = args.workers
    nworkers = workers or 1
    client = lock = None
    try:
        if args.scheduler is not None:
            client = _connect(args.scheduler)
            nworkers = max(1, sum(client.nthreads().values()))
        chunk = args.chunk_size or min(128, max(8, math.ceil(n / (8 * nworkers))))
        manifest = {
            "format": _TAG,
            "version": 1,
            "stances": str(source.path.resolve()),
            "fingerprint": source.fingerprint(),
            "count": n,
            "method": args.method,
            "tol": args.tol,
            "chunk_size": chunk,
            "table": fmt,
        }
        manifest, done, lock = _open_parts(parts, manifest, force=args.force, explicit_chunk=args.chunk_size)
        chunk = manifest["chunk_size"]
        n_chunks = math.ceil(n / chunk)
        resumed = sum(min(chunk, n - k * chunk) for k in done)
        if done:
            print(f"poise batch: resuming: {resumed} of {n} stances are done (in {parts}); computing the rest", file=sys.stderr)
        todo = (
            (key, items) for key, items in batch.chunked(source.items(), chunk) if key not in done
        )
        step, close = batch.make_progress(None, n, initial=resumed)
        t0 = time.perf_counter()
        try:
            for key, results in batch.run_chunks(
                todo, method=args.method, tol=args.tol, options={}, workers=workers, client=client, ordered=False
            ):
                _write_part(parts, key, results, fmt)
                done.add(key)
                step(len(results))
        except KeyboardInterrupt:
            close()
            print(_resume_hint(parts, done, chunk, n, "interrupted"), file=sys.stderr)
            raise
        except batch.WorkerLostError as exc:
            close()
            raise batch.WorkerLostError(f"{exc}; {_resume_hint(parts, done, chunk, n, 'stopped')}") from None
        finally:
            close()
        elapsed = time.perf_counter() - t0
        if client is not None:
            client.close()
            client = None
        missing = sorted(set(range(n_chunks)) - done)
        if missing:  # (cannot happen unless a part was deleted during the run)
            raise InputError(f"{len(missing)} chunk(s) have no part file in {parts}; re-run the same command")
        counts = _assemble(parts, out, n_chunks, fmt)
        lock.remove_folder()
    finally:
        if client is not None:
            client.close()
        if lock is not None:
            lock.release()
    summary = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
    rate = (n - resumed) / elapsed if elapsed > 0 else float("nan")
    print(f"wrote {out}: {n} stances ({summary}); {n - resumed} computed in {elapsed:.1f} s ({rate:.0f} per second)")
    return 0


def _resume_hint(parts, done, chunk, n, what) -> str:
    saved = sum(min(chunk, n - k * chunk) for k in done)
    return f"poise batch: {what}; {saved} of {n} stances are saved in {parts}; re-run the same command to compute the rest"


def _connect(address):
    from ..errors import InputError, MissingExtraError

    try:
        from distributed import Client
    except ImportError:
        raise MissingExtraError('--scheduler needs dask.distributed: pip install "poise[batch]"') from None
    try:
        return Client(address, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler {address}: cannot connect to a Dask scheduler there ({exc})") from None


class _Source:
    """The stances of a JSON-lines file or of a folder of scene files, read lazily."""

    def __init__(self, path: Path):
        from ..errors import InputError

        self.path = path
        if not path.exists():
            raise InputError(f"STANCES {str(path)!r} does not exist; give a JSON-lines file or a folder of scene files")
        if path.is_dir():
            self.files = sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in _SCENE_SUFFIXES)
            if not self.files:
                raise InputError(f"folder {str(path)!r} has no scene files (.json, .yaml, .yml)")
        else:
            self.files = None

    def count(self) -> int:
        from ..errors import InputError

        if self.files is not None:
            return len(self.files)
        n = 0
        with open(self.path, "rb") as fh:
            for line in fh:
                if line.strip():
                    n += 1
        if n == 0:
            raise InputError(f"{self.path}: no stances (a JSON-lines file has one scene object per line)")
        return n

    def fingerprint(self) -> str:
        h = hashlib.sha256()
        if self.files is None:
            with open(self.path, "rb") as fh:
                for block in iter(lambda: fh.read(1 << 20), b""):
                    h.update(block)
        else:
            for p in self.files:
                st = p.stat()
                h.update(f"{p.name}\0{st.st_size}\0{st.st_mtime_ns}\n".encode())
        return h.hexdigest()

    def items(self):
        """``(index, kind, text, source)`` per stance; blank lines are skipped (not counted)."""
        if self.files is not None:
            for index, p in enumerate(self.files):
                try:
                    text = p.read_text(encoding="utf-8-sig")  # a byte order mark is dropped
                    yield index, _SCENE_SUFFIXES[p.suffix.lower()], text, str(p)
                except (OSError, UnicodeDecodeError) as exc:
                    yield index, "bad", f"an unreadable file {str(p)!r} ({exc})", str(p)
            return
        index = 0
        with open(self.path, "rb") as fh:
            for lineno, raw in enumerate(fh, start=1):
                if not raw.strip():
                    continue
                where = f"{self.path}:{lineno}"
                try:
                    # (without its line terminator: a truncated line's JSON error then points into
                    # the line, "line 1, column 19", not at "line 2, column 1" after it)
                    yield index, "json", raw.decode("utf-8-sig" if lineno == 1 else "utf-8").rstrip("\r\n"), where
                except UnicodeDecodeError as exc:
                    yield index, "bad", f"a line that is not UTF-8 (byte {exc.start})", where
                index += 1


def _open_parts(parts: Path, manifest: dict, *, force: bool, explicit_chunk):
    """Create ``parts`` with its manifest, or reopen it to resume, and lock it for this run.

    Returns ``(manifest, finished chunk keys, lock)``; the caller releases the lock (:class:`_PartsLock`).
    """
    from ..errors import InputError

    if (parts.exists() or parts.is_symlink()) and _read_manifest(parts) is None and not _only_a_lock(parts):
        raise InputError(
            f"{str(parts)!r} exists and is not a poise batch parts folder; move it away or choose another --out"
        )
    parts.mkdir(exist_ok=True)
    lock = _PartsLock(parts)
    try:
        # (read again under the lock: another run may have written or finished the folder meanwhile)
        old = _read_manifest(parts)
        keys = ("stances", "fingerprint", "count", "method", "tol", "table")
        if old is not None:
            same = all(old.get(k) == manifest[k] for k in keys) and old.get("version") == manifest["version"]
            if same and explicit_chunk is not None and old.get("chunk_size") != explicit_chunk:
                same = False
            if same:
                for stale in parts.glob(".*.tmp"):  # a part being written when the run was killed
                    stale.unlink(missing_ok=True)
                ext = _ext(manifest["table"])
                done = set()
                for p in parts.glob(f"part-*{ext}"):
                    try:
                        done.add(int(p.name[len("part-"): -len(ext)]))
                    except ValueError:
                        continue
                return old, done, lock
            if not force:
                diff = [k for k in keys if old.get(k) != manifest[k]] or ["chunk_size"]
                raise InputError(
                    f"{str(parts)!r} holds the saved parts of a different batch (it differs in {', '.join(diff)}); "
                    "re-run that batch's command to finish it, or pass --force to discard it"
                )
        lock.clear_folder()  # (a different batch's parts, with --force; or a lock left by a killed run)
        _atomic_write(parts / _MANIFEST, (json.dumps(manifest, indent=1) + "\n").encode())
        return manifest, set(), lock
    except BaseException:
        lock.release()
        raise


def _only_a_lock(parts: Path) -> bool:
    """``parts`` is a folder holding nothing but a lock file: one a killed run had just created."""
    try:
        return parts.is_dir() and not parts.is_symlink() and [p.name for p in parts.iterdir()] == [_LOCK]
    except OSError:
        return False


class _PartsLock:
    """An exclusive lock on ``parts/.lock`` for one run (see the module notes).

    Raises :class:`~poise.errors.InputError` when another process holds it. The operating system
    drops the lock when the process ends, so a killed run leaves nothing to clean up.
    """

    def __init__(self, parts: Path):
        from ..errors import InputError

        self.parts = parts
        for attempt in range(3):
            try:
                self.fd = os.open(parts / _LOCK, os.O_RDWR | os.O_CREAT, 0o644)
                break
            except FileNotFoundError:  # (the folder was removed by a run finishing just now)
                if attempt == 2:
                    raise
                parts.mkdir(exist_ok=True)
        try:
            _lock_fd(self.fd)
        except OSError:
            try:
                other = os.read(self.fd, 64).decode(errors="replace").strip()
            except OSError:
                other = ""
            os.close(self.fd)
            self.fd = None
            who = f" (process {other})" if other.isdigit() else ""
            raise InputError(
                f"another poise batch{who} is writing {str(parts)!r} now; wait for it to finish (then re-run this "
                "command to resume or to find OUT complete), or choose another --out"
            ) from None
        os.ftruncate(self.fd, 0)
        os.write(self.fd, f"{os.getpid()}\n".encode())

    def clear_folder(self) -> None:
        """Remove everything in the folder but the lock file, the manifest last (so that a run
        starting meanwhile sees a poise folder throughout)."""
        for p in sorted(self.parts.iterdir(), key=lambda p: p.name == _MANIFEST):
            if p.name == _LOCK:
                continue
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            else:
                p.unlink(missing_ok=True)

    def remove_folder(self) -> None:
        """Remove the whole folder, the lock file last (on Windows an open file cannot be removed:
        there the lock is released first)."""
        self.clear_folder()
        if os.name == "nt":
            self.release()
        (self.parts / _LOCK).unlink(missing_ok=True)
        try:
            self.parts.rmdir()
        except OSError:  # (a run that started just now has put its own lock in it: the folder is its)
            pass

    def release(self) -> None:
        if self.fd is not None:
            fd, self.fd = self.fd, None
            os.close(fd)  # (closing the descriptor drops the lock)


def _lock_fd(fd: int) -> None:
    """Lock ``fd`` exclusively without waiting; ``OSError`` when another process holds it."""
    try:
        import fcntl
    except ImportError:  # Windows
        import msvcrt

        msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
    else:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)


def _read_manifest(parts: Path):
    try:
        data = json.loads((parts / _MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("format") == _TAG else None


def _ext(fmt: str) -> str:
    return ".parquet" if fmt == "parquet" else ".jsonl"


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _write_part(parts: Path, key: int, results, fmt: str) -> None:
    path = parts / f"part-{key:07d}{_ext(fmt)}"
    if fmt == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        from ..batch import to_arrow

        sink = pa.BufferOutputStream()
        pq.write_table(to_arrow(results), sink)
        _atomic_write(path, sink.getvalue().to_pybytes())
    else:
        text = "".join(json.dumps(r.to_row(), allow_nan=False) + "\n" for r in results)
        _atomic_write(path, text.encode())


def _assemble(parts: Path, out: Path, n_chunks: int, fmt: str) -> dict:
    """Join the parts in chunk order into ``out`` (a temporary file in ``parts``, then one rename);
    returns the count of rows per status. Reads one part at a time (flat memory)."""
    ext = _ext(fmt)
    tmp = parts / f".assembled.{os.getpid()}.tmp"
    counts: dict = {}
    try:
        if fmt == "parquet":
            import pyarrow.parquet as pq

            from ..batch import arrow_schema

            with pq.ParquetWriter(tmp, arrow_schema()) as writer:
                for key in range(n_chunks):
                    table = pq.read_table(parts / f"part-{key:07d}{ext}", schema=arrow_schema())
                    for status in table.column("status").to_pylist():
                        counts[status] = counts.get(status, 0) + 1
                    writer.write_table(table)
        else:
            with open(tmp, "wb") as dst:
                for key in range(n_chunks):
                    with open(parts / f"part-{key:07d}{ext}", "rb") as src:
                        for line in src:
                            # rows are json.dumps of to_row(): the first '"status": "' is the key (a quote
                            # inside a string is escaped), so no need to parse the polygons to count
                            at = line.index(b'"status": "') + 11
                            status = line[at: line.index(b'"', at)].decode()
                            counts[status] = counts.get(status, 0) + 1
                            dst.write(line)
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return counts
