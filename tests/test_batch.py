"""Batches of stances: poise.regions() in process, in local processes, on a Dask LocalCluster, and
the resumable `poise batch` command (Parquet / JSON lines, progress on a terminal only)."""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
import time
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import poise
from poise.batch import StanceResult
from poise.scenes import scene_to_dict
from poise.testing import assert_regions_close, random_stance, random_tame_tripod

SRC = str(Path(poise.__file__).resolve().parents[1])


def _stances(n, seed=0):
    """Tame tripods (analytic), with a 4-contact stance (numeric) every fifth."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        c = random_tame_tripod(rng, size=0.4) if i % 5 else random_stance(rng, 4, size=0.6)
        out.append(c)
    return out


def _check_equal(res: StanceResult, reg, index):
    """A batch result against poise.region() computed here, independently."""
    assert res.index == index
    assert res.status == reg.status and res.method == reg.method
    # (numeric regions' typed pieces are traced only with pieces=True: see the test below)
    assert res.piece_types == tuple(p.type for p in reg.known_pieces())
    if reg.status == "empty":
        assert res.inner.shape == (0, 2)
        return
    # A worker that has not loaded the compiled kernels yet takes the numpy route. Its numeric
    # refinement asks other directions than the compiled fast path's, and on an analytic arc that
    # turns by more than 1 rad its coarse level is one batch where the compiled route walks
    # (docs/conventions.md): another certified region, not always the same polygons. Both reach
    # the tolerance, and each one's certified sandwich contains the other's inner polygon
    # (assert_regions_close below).
    if reg.method == "numeric":
        assert res.gap <= reg.tol and reg.gap <= reg.tol
    assert res.area <= reg.area_outer * (1 + 1e-9) and reg.area <= res.area_outer * (1 + 1e-9)
    assert _same_certified_area(res.area, res.gap, reg)
    # the batch's polygons are a region as good as the sequential one: same certified sandwich
    scale = reg.contacts.scale
    assert_regions_close(_AsRegion(res), reg, 1e-9 * scale)


def _same_certified_area(area, gap, reg) -> bool:
    """Whether two regions' inner areas agree within their certified gaps (each inner area is at most
    the true area, each outer one at least it: ``outer = inner (1 + gap)``)."""
    gaps = sum(g for g in (gap, reg.gap) if g is not None and np.isfinite(g))  # (no gap: zero area)
    return abs(area - reg.area) <= gaps * max(area, reg.area) + 1e-12 * reg.contacts.scale**2


class _AsRegion:
    """The part of the Region interface that assert_regions_close reads."""

    def __init__(self, r):
        self.status, self.inner, self.outer, self.hausdorff = r.status, r.inner, r.outer, r.hausdorff


# ------------------------------------------------------------------------------------------ API


def test_regions_in_process_equal_sequential_and_in_order():
    stances = _stances(7, seed=1)
    out = poise.regions(iter(stances), progress=False)  # a generator in, an iterator out
    assert not isinstance(out, list)
    results = list(out)
    assert len(results) == len(stances)
    for i, (res, c) in enumerate(zip(results, stances)):
        _check_equal(res, poise.region(c), i)
        assert res.ok and res.error == "" and res.time > 0


def test_regions_local_processes_equal_sequential():
    stances = _stances(10, seed=2)
    seq = [poise.region(c) for c in stances]
    results = list(poise.regions((c for c in stances), workers=2, chunk_size=3, progress=False))
    assert [r.index for r in results] == list(range(10))
    for i, (res, reg) in enumerate(zip(results, seq)):
        _check_equal(res, reg, i)


def test_pieces_true_traces_numeric_regions_typed_pieces():
    stances = [random_stance(np.random.default_rng(4), 4, size=0.6), poise.scene("paper-experiment")]
    plain = list(poise.regions(stances, progress=False))
    typed = list(poise.regions(stances, progress=False, pieces=True))
    assert plain[0].method == "numeric" and plain[0].piece_types == ()
    assert typed[0].piece_types == tuple(p.type for p in poise.region(stances[0]).pieces) != ()
    assert typed[1].piece_types == plain[1].piece_types != ()  # analytic: always typed


def test_failing_stance_does_not_abort_the_batch():
    rng = np.random.default_rng(3)
    good = [random_tame_tripod(rng, size=0.4) for _ in range(3)]
    # steep ground: a tripod whose normals lean 70 deg is not tame, so method="analytic" must fail
    steep = poise.Contacts(
        [[0, 0, 0], [0.3, 0, 0], [0, 0.3, 0]],
        [[np.sin(1.2), 0, np.cos(1.2)], [0, 0, 1], [0, 0, 1]],
        0.9,
    )
    assert steep.is_tame is False
    batch = [good[0], "not a stance", good[1], steep, good[2]]
    for workers in (None, 2):
        results = list(poise.regions(batch, method="analytic", workers=workers, chunk_size=2, progress=False))
        assert [r.index for r in results] == [0, 1, 2, 3, 4]
        assert [r.status for r in results].count("error") == 2
        assert results[1].status == "error" and "InputError" in results[1].error and "str" in results[1].error
        assert results[3].status == "error" and results[3].error.startswith("NotTameError")
        assert results[3].inner.shape == (0, 2) and np.isnan(results[3].area)
        for i, j in ((0, 0), (2, 1), (4, 2)):
            _check_equal(results[i], poise.region(good[j], method="analytic"), i)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"method": "exact"}, "method"),
        ({"tol": 0.0}, "tol"),
        ({"workers": 0}, "workers"),
        ({"workers": 1.5}, "workers"),
        ({"chunk_size": 0}, "chunk_size"),
        ({"colour": "red"}, "unknown option"),
        ({"client": object()}, "client"),
    ],
)
def test_bad_arguments_are_refused_at_the_call(kwargs, match):
    with pytest.raises(poise.InputError, match=match):
        poise.regions(_stances(1), **kwargs)  # no next(): refused before any work


def test_stance_result_is_compact_and_picklable():
    (res,) = poise.regions(_stances(2)[1:], progress=False)
    blob = pickle.dumps(res)
    assert len(blob) < 30_000  # arrays and scalars, no Region, no Contacts
    back = pickle.loads(blob)
    assert np.array_equal(back.inner, res.inner) and back.piece_types == res.piece_types
    row = back.to_row()
    assert json.loads(json.dumps(row, allow_nan=False)) == row


def test_docstring_example():
    import doctest

    from poise import batch

    result = doctest.testmod(batch, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def test_progress_callable_counts_every_stance():
    seen = []
    list(poise.regions(_stances(5), chunk_size=2, progress=lambda done, total: seen.append((done, total))))
    assert seen == [(2, 5), (4, 5), (5, 5)]


class _ScriptedEngine:
    """An engine whose chunks finish at scripted times (no processes): chunk ``k`` is 'done' at
    ``finish[k]``; ``first_done`` advances the clock to the next finish among those asked about."""

    window = 2

    def __init__(self, finish, fail=()):
        self.finish, self.fail = finish, set(fail)
        self.now = 0.0
        self.log = []  # ("submit", key) / ("yield", key), in the order they happened

    def submit(self, items, method, tol, options):
        key = items[0]
        self.log.append(("submit", key))
        return (key, self.now + self.finish[key])

    def first_done(self, futures):
        self.now = max(self.now, min(t for _, t in futures))
        return {f for f in futures if f[1] <= self.now}

    def result(self, fut):
        if fut[0] in self.fail:
            raise BrokenProcessPool("scripted death")
        return [f"result {fut[0]}"]

    def close(self, *, cancel=False):
        pass


def _run_scripted(monkeypatch, engine, n, ordered=True):
    from poise import _batch_engines

    monkeypatch.setattr(_batch_engines, "_engine", lambda workers, client: engine)
    chunks = ((k, [k]) for k in range(n))
    for key, res in _batch_engines.run_chunks(chunks, method="auto", tol=1e-6, options={}, ordered=ordered):
        assert res == [f"result {key}"]
        engine.log.append(("yield", key))


def test_in_order_delivery_refills_the_window_when_any_chunk_finishes(monkeypatch):
    # chunk 0 is long: chunks 1, 2, 3 finish first; each finish frees a place for the next chunk
    # at once (not after chunk 0), up to 2 * window chunks held (running or finished and waiting);
    # the results still come in input order
    engine = _ScriptedEngine({0: 10.0, 1: 1.0, 2: 1.0, 3: 1.0, 4: 1.0, 5: 1.0})
    _run_scripted(monkeypatch, engine, 6)
    assert [k for a, k in engine.log if a == "yield"] == list(range(6))
    submitted_before_0 = [k for a, k in engine.log[: engine.log.index(("yield", 0))] if a == "submit"]
    assert submitted_before_0 == [0, 1, 2, 3]
    # as they finish (poise batch): chunk 0 last
    engine = _ScriptedEngine({0: 10.0, 1: 1.0, 2: 1.0, 3: 1.0})
    _run_scripted(monkeypatch, engine, 4, ordered=False)
    assert [k for a, k in engine.log if a == "yield"] == [1, 2, 3, 0]


def test_in_order_delivery_reports_a_dead_worker_in_its_turn(monkeypatch):
    # chunk 2's worker died before chunks 0 and 1 finished: they are delivered, then the error
    engine = _ScriptedEngine({0: 5.0, 1: 4.0, 2: 1.0, 3: 1.0}, fail={2})
    with pytest.raises(poise.batch.WorkerLostError, match="worker process died"):
        _run_scripted(monkeypatch, engine, 4)
    assert [k for a, k in engine.log if a == "yield"] == [0, 1]


# ---------------------------------------------------------------------------------- Dask cluster


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    ) as cluster, distributed.Client(cluster) as client:
        yield cluster, client


def test_local_cluster_equal_sequential(dask_cluster):
    cluster, client = dask_cluster
    assert len(client.nthreads()) == 2
    stances = _stances(8, seed=4)
    results = list(poise.regions(iter(stances + [None]), client=client, chunk_size=2, progress=False))
    assert [r.index for r in results] == list(range(9))
    for i, c in enumerate(stances):
        _check_equal(results[i], poise.region(c), i)
    assert results[8].status == "error" and "NoneType" in results[8].error
    # the work ran on the cluster's two worker processes, not here
    assert len({w for w in client.run(os.getpid).values()} - {os.getpid()}) == 2


def test_local_client_is_set_up_for_batches():
    """poise.batch.local_client: worker processes of one thread, Dask's stack sampler off and the
    event loops' checks slowed (poise.batch.DASK_CONFIG, read by every worker at its start), the
    warm-up plugin run on every worker; results equal to the sequential ones; close() ends it all."""
    pytest.importorskip("distributed")
    import dask

    before = dask.config.get("distributed.worker.profile.enabled")
    client = poise.batch.local_client(2, silence_logs=40)
    try:
        assert sorted(client.nthreads().values()) == [1, 1]
        pids = client.run(os.getpid)
        assert len(set(pids.values()) - {os.getpid()}) == 2
        assert set(client.run(lambda: dask.config.get("distributed.worker.profile.enabled")).values()) == {False}
        assert set(client.run(lambda: dask.config.get("distributed.admin.tick.interval")).values()) == {"200ms"}
        callbacks = client.run(lambda dask_worker: sorted(dask_worker.periodic_callbacks))
        assert all("profile" not in cbs and "tick" in cbs for cbs in callbacks.values())
        assert set(client.run(lambda dask_worker: "poise-warm-up" in dask_worker.plugins).values()) == {True}
        assert set(client.run(lambda: "poise.boundary._kernels" in sys.modules).values()) == {True}
        stances = _stances(6, seed=7)
        results = list(poise.regions(stances + ["no stance"], client=client, chunk_size=2, progress=False))
        assert [r.index for r in results] == list(range(7))
        for i, c in enumerate(stances):
            _check_equal(results[i], poise.region(c), i)
        assert results[6].status == "error" and "str" in results[6].error
    finally:
        client.close()
    # this process's own configuration is left as it was
    assert dask.config.get("distributed.worker.profile.enabled") == before
    for pid in pids.values():  # the worker processes are gone
        for _ in range(100):
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            raise AssertionError(f"worker process {pid} still runs after client.close()")


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_local_client_refuses_a_bad_n_workers(bad):
    pytest.importorskip("distributed")
    with pytest.raises(poise.InputError, match="n_workers must be a positive int"):
        poise.batch.local_client(bad)


def test_local_client_without_dask_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # (import distributed raises ImportError)
    with pytest.raises(poise.errors.MissingExtraError, match=r"poise\[batch\]"):
        poise.batch.local_client(2)


def test_cli_on_a_dask_scheduler(dask_cluster, tmp_path):
    cluster, _ = dask_cluster
    pytest.importorskip("pyarrow")
    stances = _write_jsonl(tmp_path / "s.jsonl", 6, seed=5)
    out = tmp_path / "r.jsonl"
    proc = _cli("batch", str(tmp_path / "s.jsonl"), "--out", str(out), "--scheduler", cluster.scheduler_address)
    assert proc.returncode == 0, proc.stderr
    rows = _jsonl_rows(out)
    assert [r["index"] for r in rows] == list(range(6))
    for row, c in zip(rows, stances):
        # (a worker on the numpy route may sample a long arc elsewhere: equal within both gaps)
        assert _same_certified_area(row["area"], row["gap"], poise.region(c))


# ------------------------------------------------------------------------------------------ CLI


def _cli(*args, env=None, **kwargs):
    e = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    e.update(env or {})
    return subprocess.run(
        [sys.executable, "-m", "poise.cli", *args], capture_output=True, text=True, env=e, timeout=300, **kwargs
    )


def _write_jsonl(path, n, seed=0, *, size=0.4):
    rng = np.random.default_rng(seed)
    stances = []
    with open(path, "w") as fh:
        for i in range(n):
            c = random_tame_tripod(rng, size=size)
            d = scene_to_dict(c)
            d["name"] = f"stance-{i}"
            fh.write(json.dumps(d) + "\n")
            stances.append(c)
    return stances


def _jsonl_rows(path):
    with open(path) as fh:
        return [json.loads(line) for line in fh]


def test_cli_parquet_schema_and_rows(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    pa = pytest.importorskip("pyarrow")
    folder = tmp_path / "scenes"
    folder.mkdir()
    rng = np.random.default_rng(6)
    stances = [random_tame_tripod(rng, size=0.4), random_stance(rng, 4, size=0.6)]
    (folder / "a.json").write_text(json.dumps(scene_to_dict(stances[0])))
    (folder / "b.yaml").write_text(json.dumps(scene_to_dict(stances[1])))  # JSON is YAML
    (folder / "c.json").write_text('{"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1]}]}')  # no mu
    (folder / "notes.txt").write_text("not a scene")
    out = tmp_path / "out.parquet"
    proc = _cli("batch", str(folder), "--out", str(out), "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    assert "3 stances" in proc.stdout
    assert not Path(str(out) + ".parts").exists()
    table = pq.read_table(out)
    poly = pa.list_(pa.list_(pa.float64(), 2))
    expected = {
        "index": pa.int64(), "name": pa.string(), "source": pa.string(), "status": pa.string(),
        "method": pa.string(), "area": pa.float64(), "area_outer": pa.float64(), "gap": pa.float64(),
        "hausdorff": pa.float64(), "inner": poly, "outer": poly, "piece_types": pa.list_(pa.string()),
        "n_solves": pa.int64(), "converged": pa.bool_(), "certified": pa.bool_(), "time": pa.float64(),
        "error": pa.string(), "warnings": pa.list_(pa.string()),
    }  # fmt: skip
    assert {f.name: f.type for f in table.schema} == expected
    assert table.schema.names[:4] == ["index", "name", "source", "status"]
    rows = table.to_pylist()
    assert [r["index"] for r in rows] == [0, 1, 2]
    assert [Path(r["source"]).name for r in rows] == ["a.json", "b.yaml", "c.json"]
    for row, c in zip(rows[:2], stances):
        reg = poise.region(c)
        assert row["status"] == reg.status and row["method"] == reg.method and row["error"] is None
        assert row["piece_types"] == [p.type for p in reg.known_pieces()]
        # (the CLI's process and this one may take the numpy or the compiled route of the analytic
        # boundary: the same region within both certificates, not always the same points)
        got = SimpleNamespace(status=row["status"], inner=np.array(row["inner"]), outer=np.array(row["outer"]),
                              hausdorff=row["hausdorff"])
        assert_regions_close(got, reg, 1e-9 * reg.contacts.scale)
        assert _same_certified_area(row["area"], row["gap"], reg)
    bad = rows[2]
    assert bad["status"] == "error" and "mu" in bad["error"] and "c.json" in bad["error"]
    assert bad["area"] is None and bad["inner"] == [] and bad["method"] is None


def test_cli_jsonl_equals_parquet(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    _write_jsonl(tmp_path / "s.jsonl", 5, seed=7)
    with open(tmp_path / "s.jsonl", "a") as fh:
        fh.write("\n{not json\n")
    a, b = tmp_path / "a.jsonl", tmp_path / "b.parquet"
    for out in (a, b):
        # (the numpy routes throughout: a process switches to the compiled kernels once it has
        # worked 0.2 s, at a point that differs from run to run, and the routes' regions agree
        # to their certificates, not to the last bit; the writers are under test here)
        proc = _cli("batch", str(tmp_path / "s.jsonl"), "--out", str(out), "--chunk-size", "2",
                    env={"POISE_NUMBA": "0"})
        assert proc.returncode == 0, proc.stderr
    ra, rb = _jsonl_rows(a), pq.read_table(b).to_pylist()
    assert len(ra) == 6 and ra[5]["status"] == "error" and ra[5]["source"].endswith("s.jsonl:7")
    strip = [{k: v for k, v in r.items() if k != "time"} for r in ra]
    assert strip == [{k: v for k, v in r.items() if k != "time"} for r in rb]


def test_cli_refuses_to_overwrite(tmp_path):
    _write_jsonl(tmp_path / "s.jsonl", 2)
    out = tmp_path / "r.jsonl"
    out.write_text("mine\n")
    proc = _cli("batch", str(tmp_path / "s.jsonl"), "--out", str(out))
    assert proc.returncode == 2 and "--force" in proc.stderr
    assert out.read_text() == "mine\n"
    (tmp_path / "q.jsonl.parts").mkdir()  # somebody's folder, not ours
    proc = _cli("batch", str(tmp_path / "s.jsonl"), "--out", str(tmp_path / "q.jsonl"), "--force")
    assert proc.returncode == 2 and "not a poise batch parts folder" in proc.stderr
    proc = _cli("batch", str(tmp_path / "s.jsonl"), "--out", str(tmp_path / "r.txt"))
    assert proc.returncode == 2 and ".parquet" in proc.stderr


def _run_until_parts(args, parts: Path, n_parts: int, sig, **popen):
    e = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    # A child inherits an ignored SIGINT (pytest started with `&` from a script, or under nohup), and
    # Python then leaves Ctrl-C ignored, as it should: the CLI would finish the batch and exit 0. Give the
    # CLI what a terminal gives it. (A handled signal is reset to the default across exec.)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        proc = subprocess.Popen(
            [sys.executable, "-m", "poise.cli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env=e, **popen,
        )
    finally:
        signal.signal(signal.SIGINT, before)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if parts.is_dir() and len(list(parts.glob("part-*"))) >= n_parts:
            break
        time.sleep(0.01)
    assert proc.poll() is None, "the batch ended before it could be interrupted"
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, out, err


@pytest.mark.slow
@pytest.mark.parametrize("sig, workers", [(signal.SIGKILL, []), (signal.SIGINT, ["--workers", "2"])])
def test_resume_after_killing_the_cli(tmp_path, sig, workers):
    n, chunk = 400, 4  # (enough that the batch is still running when a worker is killed)
    stances = _write_jsonl(tmp_path / "s.jsonl", n, seed=8)
    out = tmp_path / "r.jsonl"
    parts = Path(str(out) + ".parts")
    args = ["batch", str(tmp_path / "s.jsonl"), "--out", str(out), "--chunk-size", str(chunk), *workers]
    code, _, err = _run_until_parts(args, parts, 3, sig)
    assert code != 0, err
    assert not out.exists()  # never a partial OUT
    if sig == signal.SIGINT:
        assert "re-run the same command" in err
    saved = sorted(parts.glob("part-*.jsonl"))
    assert 3 <= len(saved) < n // chunk
    saved_rows = {p.name: p.read_text() for p in saved}
    for text in saved_rows.values():  # a part is whole: chunk rows, each complete JSON
        assert len([json.loads(line) for line in text.splitlines()]) == chunk

    proc = _cli(*args)
    assert proc.returncode == 0, proc.stderr
    done = len(saved) * chunk
    assert f"resuming: {done} of {n}" in proc.stderr
    assert f"{n - done} computed" in proc.stdout  # only the missing stances
    rows = _jsonl_rows(out)
    assert [r["index"] for r in rows] == list(range(n))  # none lost, none twice
    assert [r["name"] for r in rows] == [f"stance-{i}" for i in range(n)]
    assert not parts.exists()
    # the rows saved before the interruption are in the output unchanged
    kept = "".join(saved_rows.values()).splitlines()
    assert set(kept) <= set(out.read_text().splitlines())
    for i in (0, n - 1):
        assert _same_certified_area(rows[i]["area"], rows[i]["gap"], poise.region(stances[i]))


def test_resume_refuses_a_different_batch(tmp_path):
    _write_jsonl(tmp_path / "s.jsonl", 3)
    out = tmp_path / "r.jsonl"
    parts = Path(str(out) + ".parts")
    parts.mkdir()
    (parts / "manifest.json").write_text(json.dumps({"format": "poise-batch-parts", "version": 1, "tol": 0.1}))
    proc = _cli("batch", str(tmp_path / "s.jsonl"), "--out", str(out))
    assert proc.returncode == 2 and "different batch" in proc.stderr
    proc = _cli("batch", str(tmp_path / "s.jsonl"), "--out", str(out), "--force")
    assert proc.returncode == 0, proc.stderr
    assert len(_jsonl_rows(out)) == 3


def test_a_second_run_on_the_same_out_is_refused_and_the_first_finishes(tmp_path):
    # Before, the second run "resumed" the first's folder: it deleted the part the first was writing
    # (a stale temporary file, to its eyes), and whichever finished first removed the folder under the
    # other, which then failed with a bare "No such file or directory".
    n, chunk = 2000, 4  # (the first run lasts seconds: the second starts while it works)
    _write_jsonl(tmp_path / "s.jsonl", n, seed=12)
    out = tmp_path / "r.jsonl"
    parts = Path(str(out) + ".parts")
    args = ["batch", str(tmp_path / "s.jsonl"), "--out", str(out), "--chunk-size", str(chunk)]
    e = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    first = subprocess.Popen([sys.executable, "-m", "poise.cli", *args], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=e)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and first.poll() is None and len(list(parts.glob("part-*"))) < 2:
        time.sleep(0.01)
    assert first.poll() is None, "the first batch ended before the second could start"
    second = _cli(*args)
    assert second.returncode == 2, second.stderr
    assert "another poise batch" in second.stderr and f"process {first.pid}" in second.stderr, second.stderr
    assert "Traceback" not in second.stderr
    _, err = first.communicate(timeout=240)
    assert first.returncode == 0, err
    rows = _jsonl_rows(out)
    assert [r["index"] for r in rows] == list(range(n))  # none lost, none twice
    assert not parts.exists()


def test_parts_lock_is_exclusive_and_dropped_on_release(tmp_path):
    from poise.commands.batch import _PartsLock
    from poise.errors import InputError

    parts = tmp_path / "o.jsonl.parts"
    parts.mkdir()
    held = _PartsLock(parts)
    with pytest.raises(InputError, match=f"another poise batch \\(process {os.getpid()}\\)"):
        _PartsLock(parts)
    held.release()
    again = _PartsLock(parts)  # free once released
    (parts / "part-0000000.jsonl").write_text("{}\n")
    again.remove_folder()
    assert not parts.exists()
    again.release()


def test_progress_on_a_terminal_not_in_a_pipe(tmp_path):
    pytest.importorskip("tqdm")
    import pty

    _write_jsonl(tmp_path / "s.jsonl", 6, seed=9)
    args = ["batch", str(tmp_path / "s.jsonl"), "--chunk-size", "2"]
    # in a pipe: no bar at all
    piped = _cli(*args, "--out", str(tmp_path / "a.jsonl"))
    assert piped.returncode == 0, piped.stderr
    assert "stance" not in piped.stderr and "\r" not in piped.stderr and "%" not in piped.stderr
    # on a terminal (stderr is a pty): the bar, counting to 6 of 6
    master, slave = pty.openpty()
    e = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen(
        [sys.executable, "-m", "poise.cli", *args, "--out", str(tmp_path / "b.jsonl")],
        stdout=subprocess.PIPE, stderr=slave, stdin=subprocess.DEVNULL, env=e,
    )  # fmt: skip
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    proc.wait(timeout=120)
    os.close(master)
    text = b"".join(chunks).decode(errors="replace")
    assert proc.returncode == 0, text
    assert "6/6" in text and "100%" in text and "stance" in text
    assert _jsonl_rows(tmp_path / "a.jsonl") and len(_jsonl_rows(tmp_path / "b.jsonl")) == 6


def test_hausdorff_nested_equals_the_all_pairs_distance():
    from scipy.spatial import ConvexHull

    from poise import _polygon
    from poise.batch import hausdorff_nested

    rng = np.random.default_rng(10)
    for trial in range(200):
        pts = rng.normal(size=(rng.integers(3, 40), 2)) * rng.uniform(0.01, 3, size=2)
        inner = pts[ConvexHull(pts).vertices]  # counter-clockwise
        extra = rng.normal(size=(rng.integers(1, 30), 2)) * rng.uniform(0.01, 4)
        if trial % 3 == 0:  # a thin shell: outer vertices just outside the inner polygon
            extra = inner * (1 + rng.uniform(0, 1e-6, size=(len(inner), 1)))
        both = np.vstack([inner, extra])
        outer = both[ConvexHull(both).vertices]
        expected = _polygon.hausdorff(inner, outer)
        for compiled in (True, False):  # the numba kernel (when installed) and the numpy route
            got = hausdorff_nested(inner, outer, compiled=compiled)
            assert got == pytest.approx(expected, rel=1e-9, abs=1e-14)
            if trial % 10 == 0:  # repeated vertices (zero-length edges) are dropped, not divided by
                twice = np.repeat(inner, 2, axis=0)
                assert hausdorff_nested(twice, outer, compiled=compiled) == pytest.approx(expected, rel=1e-9, abs=1e-14)
    square = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    assert hausdorff_nested(square, square) == 0.0
    assert hausdorff_nested(square, square, compiled=False) == 0.0


@pytest.mark.slow
def test_resume_after_a_worker_is_killed(tmp_path):
    psutil = pytest.importorskip("psutil")
    n, chunk = 400, 4  # (enough that the batch is still running when a worker is killed)
    _write_jsonl(tmp_path / "s.jsonl", n, seed=11)
    out = tmp_path / "r.jsonl"
    parts = Path(str(out) + ".parts")
    args = ["batch", str(tmp_path / "s.jsonl"), "--out", str(out), "--chunk-size", str(chunk), "--workers", "2"]
    e = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen(
        [sys.executable, "-m", "poise.cli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=e
    )
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if parts.is_dir() and len(list(parts.glob("part-*"))) >= 2:
            break
        time.sleep(0.01)
    assert proc.poll() is None, "the batch ended before a worker could be killed"
    # the pool's workers are the children of the forkserver, itself a child of the command
    family = psutil.Process(proc.pid).children(recursive=True)
    workers = [p for p in family if p.ppid() != proc.pid]
    assert workers
    workers[0].kill()
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1
    assert "worker process died" in err and "re-run the same command" in err
    assert not out.exists()
    done = len(list(parts.glob("part-*.jsonl"))) * chunk
    again = _cli(*args)
    assert again.returncode == 0, again.stderr
    assert f"{n - done} computed" in again.stdout
    assert [r["index"] for r in _jsonl_rows(out)] == list(range(n))


@pytest.mark.parametrize("total, size, parallel", [(600, 32, 2), (7, 32, 2), (1, 5, 4), (1000, 64, 3), (50, 1, 2)])
def test_tapered_chunks_cover_the_batch_in_order_and_shrink_at_its_end(total, size, parallel):
    from poise.batch import tapered

    chunks = list(tapered(iter(range(total)), size, total, parallel))
    assert [k for k, _ in chunks] == list(range(len(chunks)))
    assert [x for _, c in chunks for x in c] == list(range(total))  # every item once, in order
    lengths = [len(c) for _, c in chunks]
    assert max(lengths) <= size and min(lengths) >= 1
    assert lengths[:-1] == sorted(lengths[:-1], reverse=True)  # never growing (the last is what is left)
    floor = max(1, size // 8)
    done = 0
    for n in lengths[:-1]:  # each chunk at most half a worker's share of what is left, at least size / 8
        assert floor <= n <= max(floor, -(-(total - done) // (2 * parallel)))
        done += n
