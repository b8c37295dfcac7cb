"""Throughput, scaling and memory of batches (issue 14): ``poise.regions`` and ``poise batch``.

    python benchmarks/bench_batch.py                # full run (10-20 min on 2 shared cores)
    python benchmarks/bench_batch.py --quick        # smoke run (about 1 min)
    python benchmarks/bench_batch.py --skip-memory  # without the 100,000-stance Parquet run

Stances: random tame tripods (``poise.testing.random_tame_tripod``, seeded, size 0.3 m, normals up
to 40 deg from vertical, mu in [0.1, 1]), computed with ``method="auto"`` (the analytic boundary)
at ``tol=1e-6``. All ratios come from the same run, one after the other, on the same stances.

1. **Per core**: the bare loop ``[poise.region(c) for c in stances]`` and ``poise.regions(stances)``
   in this process (one core), after a warm-up; regions per second of wall time and per second of
   this process's CPU time (``time.process_time``: what one core gives when the machine is shared),
   the batch's CPU overhead against the bare loop, and the per-stance time (median, 90th and 99th
   percentiles) the results report.
2. **Local processes and Dask**, in rounds (``--rounds``, default 5), each round back to back so
   that its ratios compare runs under the same load: first what the two cores give at that moment
   (the bare loop in one process, then in two independent processes at once: on a shared virtual
   machine often well below 2, the ceiling of any 2-worker scaling), then ``workers=1``, and in turns
   (reversed every other round) ``workers=2``, a ``dask.distributed.LocalCluster`` with 2 worker
   processes (1 thread each, Dask's default settings) and ``poise.batch.local_client(2)`` (the same
   with ``poise.batch.DASK_CONFIG``). Each cluster is started for its run and warmed up before the
   clock (``client.run(poise.batch.warm_up)`` and a 20-stance batch), as a local pool's start
   (processes, imports, the numba kernel: 1-2 s on a quiet machine) is reported apart; the rates are
   *steady*: the stances after the first chunk, over the time from the first result to the last.
   Over the same window, the CPU time of every process of the route (this one, where a
   LocalCluster's scheduler and nannies run, and its descendants) per stance: a route's cost to the
   machine, far less sensitive than a rate to what other users run meanwhile. The ratios 2 workers
   / 1 worker and Dask / local (rates, and local's CPU per stance over Dask's) are the medians over
   the rounds; the 1-minute load average before each run is recorded.
3. **Size**: each bounded region's pickled size (the issue's limit: 30 kB at tol 1e-6), with its
   number of boundary points.
4. **Memory**: ``poise batch`` (the CLI, in a subprocess) on a JSON-lines file of 100,000 stances
   (500 distinct tripods, cycled; ``--memory-stances flat``: tripods on flat ground, cheaper) into
   Parquet with ``--workers 2``; the resident memory (RSS) of the command and of its workers sampled
   every 0.5 s, reported at 10 %, 50 % and 100 % of the stances, as the median over the first and the
   last third of the computing (flat: no growth between them), at its peak while computing and while
   assembling ``OUT``, with the trace in the JSON.

Prints a table and writes ``benchmarks/results/batch.json``. Targets: at least 400 regions per
second per core; 2 workers at least 1.7 times 1 worker; the LocalCluster at least 80 % of the local
processes; memory flat (no growth with the number of stances: compare the RSS at 10 % and 100 %).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import poise  # noqa: E402
from poise import batch  # noqa: E402
from poise.testing import random_tame_tripod, random_wide_stance  # noqa: E402

HERE = Path(__file__).resolve().parent
TARGETS = {"per_core": 400.0, "scaling_2_vs_1": 1.7, "dask_vs_local": 0.8}


def stances(n: int, seed: int = 14) -> list:
    rng = np.random.default_rng(seed)
    return [random_tame_tripod(rng, size=0.3) for _ in range(n)]


def cpu_tree() -> dict:
    """CPU time [s] (user + system) of this process and of each of its descendants (local worker
    processes, the forkserver, Dask's worker processes: the LocalCluster's scheduler and nannies
    run in this process), by pid; empty without psutil."""
    try:
        import psutil
    except ImportError:
        return {}
    me = psutil.Process()
    out = {}
    for p in [me, *me.children(recursive=True)]:
        try:
            t = p.cpu_times()
        except psutil.Error:
            continue
        out[p.pid] = t.user + t.system
    return out


def timed(items, **kwargs) -> dict:
    """Run one batch; wall time, the steady rate after the first chunk, the per-stance times, and
    the CPU time that every process of the route (this one and its descendants) spent per stance
    over the same steady window (``cpu_ms_per_stance``: what the route costs the machine, much less
    sensitive than a rate to what other users run at the same time)."""
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    c0 = time.process_time()
    first = None
    n_first = 0
    times = []
    statuses = {}
    total = len(items)
    cpu_first = cpu_last = {}
    for i, r in enumerate(batch.regions(items, progress=False, **kwargs)):
        now = time.perf_counter()
        if first is None:
            first = now
            cpu_first = cpu_tree()
        if now - first < 1e-3:  # the rest of the first chunk, delivered at once
            n_first = i + 1
        elif i == total - 1:  # (before the local pool shuts down: its workers still count)
            cpu_last = cpu_tree()
        times.append(r.time)
        statuses[r.status] = statuses.get(r.status, 0) + 1
    end = time.perf_counter()
    cpu = time.process_time() - c0
    n = len(times)
    steady = (n - n_first) / (end - first) if end > first else float("nan")
    me = os.getpid()
    spent = {p: cpu_last[p] - cpu_first[p] for p in cpu_last if p in cpu_first}
    cpu_route = sum(spent.values()) if spent else float("nan")
    t = np.array(times) * 1e3
    return {
        "n": n,
        "load_1min_before": load,
        "wall_s": end - t0,
        "startup_s": first - t0,
        "rate_wall": n / (end - t0),
        "rate_steady": steady,
        "cpu_ms_per_stance": 1e3 * cpu_route / max(1, n - n_first),
        "cpu_s_this_process": spent.get(me, float("nan")),
        "cpu_s_others": sorted((v for p, v in spent.items() if p != me), reverse=True),
        "rate_per_cpu_s": n / cpu if cpu > 0 else float("nan"),  # this process's CPU only
        "ms_median": float(np.median(t)),
        "ms_p90": float(np.percentile(t, 90)),
        "ms_p99": float(np.percentile(t, 99)),
        "ms_max": float(t.max()),
        "statuses": statuses,
    }


def _third(samples, j: int) -> float:
    """Median RSS of the command over third ``j`` (0, 1, 2) of ``samples``."""
    m = len(samples)
    part = samples[j * m // 3 : max(j * m // 3 + 1, (j + 1) * m // 3)]
    return float(np.median([s[2] for s in part]))


def bench_memory(n: int, workers: int, pool: list, tmp: Path) -> dict:
    import psutil

    from poise.scenes import scene_to_dict

    src = tmp / "stances.jsonl"
    with open(src, "w") as fh:
        lines = [scene_to_dict(c) for c in pool]
        for i, d in zip(range(n), itertools.cycle(lines)):
            d = dict(d, name=f"s{i}")
            fh.write(json.dumps(d) + "\n")
    out = tmp / "out.parquet"
    env = dict(os.environ, PYTHONPATH=str(Path(poise.__file__).resolve().parents[1]))
    cmd = [sys.executable, "-m", "poise.cli", "batch", str(src), "--out", str(out), "--workers", str(workers)]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    ps = psutil.Process(proc.pid)
    parts = Path(str(out) + ".parts")
    samples = []  # (t, stances done, rss of the command, rss of the workers)
    while proc.poll() is None:
        try:
            main = ps.memory_info().rss
            kids = sum(k.memory_info().rss for k in ps.children(recursive=True))
        except psutil.Error:
            break
        try:
            done = sum(1 for _ in parts.glob("part-*"))
        except OSError:
            done = 0
        samples.append((time.perf_counter() - t0, done, main, kids))
        time.sleep(0.5)
    stdout, stderr = proc.communicate()
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"poise batch failed: {stderr}")
    import pyarrow.parquet as pq

    meta = pq.ParquetFile(out).metadata
    n_parts = max(s[1] for s in samples) if samples else 0
    mb = 1 / 2**20

    def at(frac):
        target = frac * n_parts
        for s in samples:
            if s[1] >= target:
                return {"t_s": s[0], "rss_mb": s[2] * mb, "workers_rss_mb": s[3] * mb}
        return None

    compute = [s for s in samples if s[1] > 0]
    n_total = max(s[1] for s in samples) if samples else 0
    last = next((i for i, s in enumerate(compute) if s[1] == n_total), len(compute))
    working = compute[:last] or compute  # before the last part: computing
    assembling = compute[last:]  # then assembling OUT from the parts and removing them
    step = max(1, len(samples) // 60)
    return {
        "n": n,
        "workers": workers,
        "rows": meta.num_rows,
        "file_mb": out.stat().st_size * mb,
        "wall_s": wall,
        "rate": n / wall,
        "at_10": at(0.1),
        "at_50": at(0.5),
        "at_100": at(1.0),
        "peak_rss_mb": max(s[2] for s in compute) * mb if compute else None,
        "min_rss_mb_computing": min(s[2] for s in working) * mb if working else None,
        "peak_workers_rss_mb": max(s[3] for s in compute) * mb if compute else None,
        "peak_rss_mb_computing": max(s[2] for s in working) * mb if working else None,
        "peak_rss_mb_assembling": max(s[2] for s in assembling) * mb if assembling else None,
        # flatness: the command's median RSS over the first and the last third of the computing
        # phase (the RSS swings with the rows of the chunks in flight; growth would show here)
        "rss_mb_median_first_third": _third(working, 0) * mb if working else None,
        "rss_mb_median_last_third": _third(working, 2) * mb if working else None,
        "trace": [(round(s[0], 1), s[1], round(s[2] * mb, 1), round(s[3] * mb, 1)) for s in samples[::step]],
        "trace_columns": ["t_s", "parts_done", "rss_mb", "workers_rss_mb"],
        "samples": len(samples),
        "stdout": stdout.strip(),
    }


def bare(items) -> dict:
    """``[poise.region(c) for c in items]``: the baseline without any batching."""
    t0, c0 = time.perf_counter(), time.process_time()
    for c in items:
        poise.region(c, tol=1e-6)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"n": len(items), "wall_s": wall, "rate_wall": len(items) / wall, "rate_per_cpu_s": len(items) / cpu}


def sizes(items, limit: int = 30_000) -> dict:
    """Pickled size of each bounded region (the issue's limit: 30 kB at tol 1e-6), with the
    boundary points it holds, and the time a compact analytic region takes to rebuild its
    polygons and forces once they have left the shared cache (``poise._stacked``)."""
    import pickle

    from poise import _stacked

    nbytes, points, rebuild = [], [], []
    for c in items:
        r = poise.region(c, tol=1e-6)
        if r.status == "bounded":
            nbytes.append(len(pickle.dumps(r)))
            points.append(len(r.inner))
            if isinstance(r.__dict__.get("_inner"), _stacked.LazyBoundary):
                _stacked._CACHE.clear()
                t0 = time.perf_counter()
                r.inner, [p.forces for p in r.pieces]
                rebuild.append((time.perf_counter() - t0) / len(r.inner))
    b, p = np.array(nbytes, dtype=float), np.array(points, dtype=float)
    over = b > limit
    q = np.array(rebuild) * 1e6
    return {
        "n_bounded": len(b), "bytes_median": float(np.median(b)), "bytes_p90": float(np.percentile(b, 90)),
        "bytes_p99": float(np.percentile(b, 99)),
        "bytes_max": float(b.max()), "share_within_limit": float(1 - over.mean()), "limit": limit,
        "points_median": float(np.median(p)), "points_max": float(p.max()),
        "bytes_per_point_median": float(np.median(b / p)),
        "points_min_over_limit": float(p[over].min()) if over.any() else None,
        "n_compact": len(q),
        "rebuild_us_per_point_median": float(np.median(q)) if len(q) else None,
        "rebuild_us_per_point_p90": float(np.percentile(q, 90)) if len(q) else None,
    }  # fmt: skip


def _print_sizes(label: str, sz: dict) -> None:
    print(f"{label}: pickled median {sz['bytes_median'] / 1e3:.1f} kB, p90 {sz['bytes_p90'] / 1e3:.1f}, p99 "
          f"{sz['bytes_p99'] / 1e3:.1f}, max {sz['bytes_max'] / 1e3:.1f}; {sz['share_within_limit'] * 100:.1f} % of "
          f"{sz['n_bounded']} bounded regions within {sz['limit'] / 1e3:.0f} kB; {sz['bytes_per_point_median']:.1f} "
          f"bytes per boundary point (median), points median {sz['points_median']:.0f}, max {sz['points_max']:.0f}; "
          f"rebuilt out of the cache in {sz['rebuild_us_per_point_median']} us per point (median, p90 "
          f"{sz['rebuild_us_per_point_p90']})")


_BARE_CHILD = """
import sys, time, numpy as np, poise
from poise import batch
from poise.testing import random_tame_tripod
rng = np.random.default_rng(int(sys.argv[1]))
items = [random_tame_tripod(rng, size=0.3) for _ in range(int(sys.argv[2]))]
batch.warm_up()
for c in items[:50]:
    poise.region(c, tol=1e-6)
t0 = time.perf_counter()
for c in items:
    poise.region(c, tol=1e-6)
print(len(items) / (time.perf_counter() - t0))
"""


def hardware_scaling(n: int) -> dict:
    """What two cores give this moment: the bare loop in one process alone, then in two
    independent processes at once (no batching, no shared state); ``ratio`` = the pair's summed
    rate over the lone one's. On a shared virtual machine it is often well below 2."""

    def start(seed):
        env = dict(os.environ, PYTHONPATH=str(Path(poise.__file__).resolve().parents[1]))
        return subprocess.Popen([sys.executable, "-c", _BARE_CHILD, str(seed), str(n)], stdout=subprocess.PIPE,
                                text=True, env=env)

    def rate(proc):
        out, _ = proc.communicate()
        return float(out.strip().splitlines()[-1])

    solo = rate(start(1))
    a, b = start(2), start(3)
    pair = rate(a) + rate(b)
    return {"solo": solo, "pair": pair, "ratio": pair / solo}


def _median(values):
    v = [x for x in values if x is not None]
    return float(np.median(v)) if v else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small batches (a smoke run)")
    ap.add_argument("--n", type=int, default=None, help="stances per measured batch (default 2000; quick 150)")
    ap.add_argument("--rounds", type=int, default=None, help="rounds of 1 worker, 2 workers, Dask (default 5; quick 1)")
    ap.add_argument("--skip-memory", action="store_true", help="skip the 100,000-stance Parquet run")
    ap.add_argument("--memory-n", type=int, default=None, help="stances of the memory run (default 100,000)")
    ap.add_argument("--memory-stances", choices=["tripods", "flat"], default="tripods",
                    help="the memory run's stances: the benchmark's tripods (default), or tripods on flat ground "
                    "(vertical normals: the region is the support triangle, several times cheaper; for a shared machine)")
    ap.add_argument("--out", default=str(HERE / "results" / "batch.json"))
    args = ap.parse_args(argv)
    n = args.n or (150 if args.quick else 2000)
    rounds = args.rounds or (1 if args.quick else 5)
    n_mem = args.memory_n or (5_000 if args.quick else 100_000)
    res: dict = {
        "machine": {"cpus": batch.cpu_count(), "python": platform.python_version(), "load_1min": os.getloadavg()[0]},
        "poise": poise.__version__,
        "stances": n,
        "rounds": rounds,
        "command": " ".join([Path(sys.argv[0]).name, *(argv if argv is not None else sys.argv[1:])]),
    }
    pool = stances(n)

    # one core: warm up (load the numba kernel now, as the workers do, instead of after 0.2 s of
    # analytic work inside the measured loop; caches), then the bare loop and the batch in this process
    batch.warm_up()
    list(batch.regions(pool[:50], progress=False))
    res["bare"] = bare(pool)
    res["in_process"] = timed(pool)
    res["sizes"] = sizes(pool)
    _print_sizes("region size (these tame tripods)", res["sizes"])
    wide_rng = np.random.default_rng(20261217)
    res["sizes_wide"] = sizes([random_wide_stance(wide_rng, k=3, tame=True) for _ in range(n // 2)])
    _print_sizes("region size (issue 11's wide tame tripods)", res["sizes_wide"])
    r = res["in_process"]
    print(f"bare loop   : {res['bare']['rate_wall']:7.1f} regions/s ({res['bare']['rate_per_cpu_s']:.1f} per CPU second)")
    print(f"in process  : {r['rate_wall']:7.1f} regions/s ({r['rate_per_cpu_s']:.1f} per CPU second)   per stance "
          f"median {r['ms_median']:.2f} ms, p90 {r['ms_p90']:.2f}, p99 {r['ms_p99']:.2f}, max {r['ms_max']:.1f}")

    # rounds, back to back so that each ratio compares runs under the same load; the three
    # 2-worker routes in turns (local, Dask, Dask as poise sets it up; reversed every other round)
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        LocalCluster = None
        print("dask        : not installed (skipped)")
    res["rounds_detail"] = []

    def on_dask(tuned: bool) -> dict:
        """A fresh LocalCluster of 2 worker processes (1 thread each), started and warmed up before
        the clock (as a local pool's start is not in its steady rate): Dask's defaults, or
        ``poise.batch.local_client(2)`` (``poise.batch.DASK_CONFIG``, the warm-up plugin)."""
        if tuned:
            client = batch.local_client(2, silence_logs=40)
        else:
            client = Client(LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                         silence_logs=40))
        try:
            client.run(batch.warm_up)
            list(batch.regions(pool[:20], client=client, progress=False))
            return timed(pool, client=client)
        finally:
            cluster = client.cluster
            client.close()
            if cluster is not None:
                cluster.close()

    for k in range(rounds):
        hw = hardware_scaling(min(n, 1000))
        one = timed(pool, workers=1)
        order = ["local", "dask", "dask_tuned"] if LocalCluster is not None else ["local"]
        if k % 2:
            order.reverse()
        got = {}
        for route in order:
            got[route] = timed(pool, workers=2) if route == "local" else on_dask(route == "dask_tuned")
        two, dk, dt = got["local"], got.get("dask"), got.get("dask_tuned")

        def vs(a, two, key="rate_steady"):
            if a is None:
                return None
            if key == "cpu_ms_per_stance":  # (cost: the local route's over the other's)
                return two[key] / a[key]
            return a[key] / two[key]

        rd = {
            "order": order, "workers_1": one, "workers_2": two, "dask": dk, "dask_tuned": dt,
            "scaling_2_vs_1": two["rate_steady"] / one["rate_steady"],
            "dask_vs_local": vs(dk, two), "dask_tuned_vs_local": vs(dt, two),
            "dask_vs_local_cpu": vs(dk, two, "cpu_ms_per_stance"),
            "dask_tuned_vs_local_cpu": vs(dt, two, "cpu_ms_per_stance"),
            "hardware": hw,
            "load_1min": os.getloadavg()[0],
        }  # fmt: skip
        res["rounds_detail"].append(rd)
        print(f"round {k + 1}     : 1 worker {one['rate_steady']:6.1f}/s, 2 workers {two['rate_steady']:6.1f}/s"
              + (f", dask {dk['rate_steady']:6.1f}/s, dask (poise's settings) {dt['rate_steady']:6.1f}/s" if dk else "")
              + f"; two independent bare loops at once / one alone {hw['ratio']:.2f}"
              + f"  (starts {one['startup_s']:.1f} / {two['startup_s']:.1f} s; load before each run "
              + ", ".join(f"{r}: {got[r]['load_1min_before']:.1f}" for r in order) + ")")
        if dk:
            print("              CPU per stance, all processes of the route: "
                  + ", ".join(f"{r} {got[r]['cpu_ms_per_stance']:.2f} ms (this process {got[r]['cpu_s_this_process']:.2f} s)"
                              for r in ("local", "dask", "dask_tuned")))

    rds = res["rounds_detail"]
    ratios = {
        "per_core": res["in_process"]["rate_wall"],
        "per_cpu_second": res["in_process"]["rate_per_cpu_s"],
        "bare_per_cpu_second": res["bare"]["rate_per_cpu_s"],
        "batch_overhead_cpu": res["bare"]["rate_per_cpu_s"] / res["in_process"]["rate_per_cpu_s"] - 1,
        "scaling_2_vs_1": _median([rd["scaling_2_vs_1"] for rd in rds]),
        "scaling_2_vs_1_all": [rd["scaling_2_vs_1"] for rd in rds],
        "hardware_2_vs_1": _median([rd["hardware"]["ratio"] for rd in rds]),
        "hardware_2_vs_1_all": [rd["hardware"]["ratio"] for rd in rds],
        "dask_vs_local": _median([rd["dask_vs_local"] for rd in rds]),
        "dask_vs_local_all": [rd["dask_vs_local"] for rd in rds],
        "dask_tuned_vs_local": _median([rd["dask_tuned_vs_local"] for rd in rds]),
        "dask_tuned_vs_local_all": [rd["dask_tuned_vs_local"] for rd in rds],
        "dask_vs_local_cpu": _median([rd["dask_vs_local_cpu"] for rd in rds]),
        "dask_vs_local_cpu_all": [rd["dask_vs_local_cpu"] for rd in rds],
        "dask_tuned_vs_local_cpu": _median([rd["dask_tuned_vs_local_cpu"] for rd in rds]),
        "dask_tuned_vs_local_cpu_all": [rd["dask_tuned_vs_local_cpu"] for rd in rds],
    }
    res["ratios"] = ratios

    if not args.skip_memory:
        with tempfile.TemporaryDirectory(prefix="poise-bench-batch-") as tmp:
            mem_pool = pool[:500] if args.memory_stances == "tripods" else [
                random_tame_tripod(np.random.default_rng(i), size=0.3, max_tilt=0.0) for i in range(500)
            ]
            m = bench_memory(n_mem, 2, mem_pool, Path(tmp))
            m["stances"] = args.memory_stances
        res["memory"] = m
        print(f"memory      : {m['n']} {m['stances']} stances -> Parquet ({m['rows']} rows, {m['file_mb']:.0f} MB) in "
              f"{m['wall_s']:.0f} s ({m['rate']:.0f}/s); RSS of the command at 10/50/100 %: "
              + " / ".join(f"{m[k]['rss_mb']:.0f}" for k in ("at_10", "at_50", "at_100") if m[k])
              + f" MB, peak {m['peak_rss_mb']:.0f} MB (computing {m['peak_rss_mb_computing']:.0f}, assembling "
              f"{m['peak_rss_mb_assembling'] or float('nan'):.0f}); workers' peak {m['peak_workers_rss_mb']:.0f} MB")
        ratios["memory_computing_peak_minus_min_mb"] = m["peak_rss_mb_computing"] - m["min_rss_mb_computing"]
        ratios["memory_median_last_minus_first_third_mb"] = m["rss_mb_median_last_third"] - m["rss_mb_median_first_third"]
        ratios["memory_assembling_peak_mb"] = m["peak_rss_mb_assembling"]

    def fmt(v, spec=".2f"):
        return "n/a" if v is None else format(v, spec)

    print()
    print(f"per core            : {ratios['per_core']:.0f} regions/s, {ratios['per_cpu_second']:.0f} per CPU second "
          f"(target >= {TARGETS['per_core']:.0f}); batching overhead {ratios['batch_overhead_cpu'] * 100:+.1f} % "
          "CPU against the bare loop")
    print(f"2 workers / 1 worker: {fmt(ratios['scaling_2_vs_1'])} median of {rounds} "
          f"({', '.join(fmt(v) for v in ratios['scaling_2_vs_1_all'])}) (target >= {TARGETS['scaling_2_vs_1']})")
    print(f"hardware (2 bare loops at once / 1): {fmt(ratios['hardware_2_vs_1'])} median of {rounds} "
          f"({', '.join(fmt(v) for v in ratios['hardware_2_vs_1_all'])}): what the two cores gave, the ceiling of the above")
    for key, label in (("dask", "dask / local (2+2)  "), ("dask_tuned", "dask, poise's settings / local")):
        print(f"{label}: {fmt(ratios[key + '_vs_local'])} median of {rounds} "
              f"({', '.join(fmt(v) for v in ratios[key + '_vs_local_all'])}) (target >= {TARGETS['dask_vs_local']}); "
              f"by CPU per stance {fmt(ratios[key + '_vs_local_cpu'])} "
              f"({', '.join(fmt(v) for v in ratios[key + '_vs_local_cpu_all'])})")
    if "memory" in res:
        mm = res["memory"]
        print(f"memory (RSS)        : median {mm['rss_mb_median_first_third']:.0f} MB over the first third of the "
              f"computing, {mm['rss_mb_median_last_third']:.0f} MB over the last "
              f"({ratios['memory_median_last_minus_first_third_mb']:+.1f} MB); swings of "
              f"{ratios['memory_computing_peak_minus_min_mb']:.0f} MB from lowest to highest while computing "
              f"{mm['n']} stances; {fmt(ratios['memory_assembling_peak_mb'], '.0f')} MB at most while assembling")
    print(f"load average (1 min) at the start: {res['machine']['load_1min']:.2f} on {res['machine']['cpus']} cores")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(res, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
