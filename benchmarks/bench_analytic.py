"""Micro-benchmark of the analytic boundary (issue 3): the full typed boundary of ``paper-experiment``.

    python benchmarks/bench_analytic.py            # 200 repeats (about 10 s)
    python benchmarks/bench_analytic.py --repeat 50
    python benchmarks/bench_analytic.py --against /path/to/other/src --tripods 300   # A/B, see below
    python benchmarks/bench_analytic.py --stages --tripods 300 [--routes numpy]      # per-stage times
    python benchmarks/bench_analytic.py --tail --tripods 1000 [--routes numpy]       # the slowest 2 %
    python benchmarks/bench_analytic.py --against /path/to/other/src --peer-hpp 4 --tol 1e-1  # both vs hpp

Times, in one process and on the same scene:

- ``poise.boundary.analytic_region(c, tol=1e-7)``: every piece of Theorem 1, typed, with its forces and
  its motion at onset; SSS curves sampled so that the polygon through the points is within ``1e-7``
  of the region's size of the curve (certified: the Hausdorff distance between the inner polygon and
  the polygon of supporting lines at the points is reported); with the compiled SSS kernel (numba,
  the ``fast`` extra) when it is installed, and again with numpy only;
- ``poise.region(c, method="numeric")`` at ``tol = 1e-6`` (default) and at the relative area gap
  the analytic region reaches, for comparison.

Prints a small table and writes ``benchmarks/results/analytic.json``. The target of issue 3 is a
median of at most 2 ms for the analytic boundary.

``--against SRC`` instead times this checkout's ``src`` against another source tree (an older
commit's ``src``, e.g. from ``git worktree add`` or ``git archive``) on the same wide tame tripods
(:func:`poise.testing.random_wide_tripod`): each tree in its own fresh process (so each imports its
own poise and loads its own compiled kernel), both trees in every round and in alternating order
(the machine's load hits both alike), the least time per stance over the rounds and ``--repeat``
runs. It reports, per route (numba, numpy only), each tree's median / p90 / p99 / max and the
per-stance ratios (other / this), and writes ``benchmarks/results/analytic_against.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import poise  # noqa: E402
from poise.boundary import _kernels, analytic_region  # noqa: E402

HERE = Path(__file__).resolve().parent
TARGET_MS = 2.0


def _hausdorff_nested(inner: np.ndarray, outer: np.ndarray) -> float:
    """max over outer vertices of the distance to the inner polygon (vectorized, nested convex)."""
    a, b = inner, np.roll(inner, -1, axis=0)
    ab = b - a
    best = np.full(len(outer), np.inf)
    for s in range(0, len(outer), 512):
        p = outer[s : s + 512]
        ap = p[:, None, :] - a[None]
        t = np.clip((ap * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0, 1)
        d = ap - t[..., None] * ab
        best[s : s + 512] = np.sqrt((d * d).sum(-1)).min(axis=1)
    return float(best.max())


def _numba_version():
    try:
        import numba
    except ImportError:
        return None
    return numba.__version__


def _time(fn, repeat: int) -> np.ndarray:
    fn()  # warm up (imports, caches)
    out = np.empty(repeat)
    for r in range(repeat):
        t0 = time.perf_counter()
        fn()
        out[r] = time.perf_counter() - t0
    return out * 1e3


#: The timing worker of ``--against``: run as ``python -c`` with the source tree first on the path.
_WORKER = r"""
import json, os, sys, time
for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(v, "1")
src, route, n, tol, repeat, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
sys.path.insert(0, src)
import numpy as np
import poise
if not os.path.realpath(poise.__file__).startswith(os.path.realpath(src)):
    sys.exit(f"poise imported from {poise.__file__}, not from {src}")
from poise.boundary import _kernels, analytic_region
from poise.testing import random_wide_tripod
if route == "numba":
    if _kernels.kernel() is None:
        sys.exit("the compiled kernel is not available in " + src)
else:
    _kernels._STATE.update(tried=True, kernel=None)
cs = [random_wide_tripod(np.random.default_rng([seed, 3, i])) for i in range(n)]
for c in cs[:20]:
    analytic_region(c, tol=tol)  # warm up
out = []
for c in cs:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        analytic_region(c, tol=tol)
        best = min(best, time.perf_counter() - t0)
    out.append(best * 1e3)
print(json.dumps(out))
"""


#: The worker of ``--against ... --peer-hpp``: the 50 tame tripods of run_all (benchmarks/scenes.py),
#: poise's analytic region (``poise.region(c, method="analytic", tol=...)``) and hpp-centroidal-dynamics'
#: own time (``peers.HppPolytope(m).t_project``, as run_all reports it) on each, one after the other.
_WORKER_HPP = r"""
import json, os, sys, time
for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(v, "1")
src, route, n, tol, repeat, bench, m = (sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]),
                                        int(sys.argv[5]), sys.argv[6], int(sys.argv[7]))
sys.path.insert(0, src)
sys.path.insert(1, bench)
import numpy as np
import poise
if not os.path.realpath(poise.__file__).startswith(os.path.realpath(src)):
    sys.exit(f"poise imported from {poise.__file__}, not from {src}")
from poise.boundary import _kernels
import peers, scenes
if route == "numba":
    poise.load_kernels()
else:
    _kernels._STATE.update(tried=True, kernel=None)
cs = [s.contacts for s in scenes.tame_tripods(n)]
hp = peers.HppPolytope(m)
for c in cs[:10]:
    poise.region(c, method="analytic", tol=tol)
    hp.region(c)
out, ref = [], []
for c in cs:
    best, best_h = float("inf"), float("inf")
    for _ in range(repeat):  # (each method's runs back to back, as run_all's: a call of the other
        # in between evicts the caches, which costs either side about 0.3 ms)
        t0 = time.perf_counter()
        poise.region(c, method="analytic", tol=tol)
        best = min(best, time.perf_counter() - t0)
    for _ in range(repeat):
        hp.region(c)
        best_h = min(best_h, hp.t_project)
    out.append(best * 1e3)
    ref.append(best_h * 1e3)
print(json.dumps([out, ref]))
"""


def peer_hpp(args) -> int:
    """``--against SRC --peer-hpp M``: both trees against hpp-centroidal-dynamics (M generators) on
    the 50 tame tripods of run_all, in alternating fresh processes; per-scene ratios hpp / poise."""
    import subprocess

    trees = {"this": str(HERE.parent / "src"), "other": str(Path(args.against).resolve())}
    route = args.routes.split(",")[0]
    times = {name: [] for name in trees}
    hpp = {name: [] for name in trees}
    for rnd in range(args.rounds):
        for name in (("this", "other") if rnd % 2 == 0 else ("other", "this")):
            cmd = [sys.executable, "-c", _WORKER_HPP, trees[name], route, "50", repr(args.tol),
                   str(args.against_repeat), str(HERE), str(args.peer_hpp)]
            env = dict(os.environ, POISE_NUMBA="1" if route == "numba" else "0")
            done = subprocess.run(cmd, capture_output=True, text=True, env=env)
            if done.returncode:
                print(done.stderr, file=sys.stderr)
                return 1
            t, h = json.loads(done.stdout)
            times[name].append(t)
            hpp[name].append(h)
    h_all = np.min(np.array(hpp["this"] + hpp["other"]), axis=0)  # hpp's least over every process
    result = {"tol": args.tol, "route": route, "hpp_generators": args.peer_hpp, "rounds": args.rounds,
              "repeat": args.against_repeat, "hpp": _stats(h_all)}
    print(f"{route}, the 50 tame tripods of run_all, poise analytic tol {args.tol:g} against hpp PP m={args.peer_hpp} "
          f"(least of {args.rounds} rounds x {args.against_repeat} runs):")
    st = result["hpp"]
    print(f"  hpp   median {st['median_ms']:.3f}  p90 {st['p90_ms']:.3f}  max {st['max_ms']:.3f} ms")
    for name in trees:
        best = np.min(np.array(times[name]), axis=0)
        ratio = h_all / best
        st = _stats(best)
        result[name] = {**st, "hpp_over_poise_median": float(np.median(ratio)),
                        "hpp_over_poise_min": float(ratio.min()), "hpp_over_poise_p10": float(np.percentile(ratio, 10))}
        print(f"  {name:5s} median {st['median_ms']:.3f}  p90 {st['p90_ms']:.3f}  max {st['max_ms']:.3f} ms;  "
              f"hpp / poise per scene: median {np.median(ratio):.3f}, p10 {np.percentile(ratio, 10):.3f}, "
              f"min {ratio.min():.3f}   ({trees[name]})")
    out = HERE / "results" / "analytic_vs_hpp.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1))
    print(f"wrote {out}")
    return 0


def _stats(ms) -> dict:
    ms = np.asarray(ms)
    return {"median_ms": float(np.median(ms)), "p90_ms": float(np.percentile(ms, 90)),
            "p99_ms": float(np.percentile(ms, 99)), "max_ms": float(ms.max())}


def against(args) -> int:
    """``--against SRC``: this checkout's src and SRC, timed in alternating fresh processes."""
    import subprocess

    trees = {"this": str(HERE.parent / "src"), "other": str(Path(args.against).resolve())}
    if not (Path(trees["other"]) / "poise" / "__init__.py").exists():
        print(f"--against {args.against}: no poise package there (give the tree's src directory)", file=sys.stderr)
        return 2
    result = {"this": trees["this"], "other": trees["other"], "tripods": args.tripods, "tol": args.tol,
              "rounds": args.rounds, "repeat": args.against_repeat, "seed": args.seed,
              "load_average_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None, "routes": {}}
    for route in args.routes.split(","):
        times = {name: [] for name in trees}
        for rnd in range(args.rounds):
            for name in (("this", "other") if rnd % 2 == 0 else ("other", "this")):
                cmd = [sys.executable, "-c", _WORKER, trees[name], route, str(args.tripods), repr(args.tol),
                       str(args.against_repeat), str(args.seed)]
                env = dict(os.environ, POISE_NUMBA="1" if route == "numba" else "0")
                done = subprocess.run(cmd, capture_output=True, text=True, env=env)
                if done.returncode:
                    print(done.stderr, file=sys.stderr)
                    return 1
                times[name].append(json.loads(done.stdout))
        best = {name: np.min(np.array(t), axis=0) for name, t in times.items()}
        ratio = best["other"] / best["this"]
        row = {name: _stats(best[name]) for name in trees}
        row["ratio_other_over_this"] = {
            "per_stance_median": float(np.median(ratio)), "per_stance_p10": float(np.percentile(ratio, 10)),
            "per_stance_p90": float(np.percentile(ratio, 90)),
            **{f"of_{q}": row["other"][f"{q}_ms"] / row["this"][f"{q}_ms"] for q in ("median", "p90", "p99", "max")},
        }
        if args.per_stance:
            row["per_stance_ms"] = {name: best[name].tolist() for name in trees}
        result["routes"][route] = row
        print(f"{route}, {args.tripods} wide tripods, tol {args.tol:g} (least of {args.rounds} rounds x {args.against_repeat} runs):")
        for name in trees:
            st = row[name]
            print(f"  {name:5s} median {st['median_ms']:.3f}  p90 {st['p90_ms']:.3f}  p99 {st['p99_ms']:.3f}  "
                  f"max {st['max_ms']:.3f} ms   ({trees[name]})")
        rt = row["ratio_other_over_this"]
        print(f"  other / this: per stance median {rt['per_stance_median']:.3f} (p10 {rt['per_stance_p10']:.3f}, "
              f"p90 {rt['per_stance_p90']:.3f}); of the medians {rt['of_median']:.3f}, p90 {rt['of_p90']:.3f}, "
              f"p99 {rt['of_p99']:.3f}, max {rt['of_max']:.3f}")
    out = Path(args.out if args.out != str(HERE / "results" / "analytic.json") else HERE / "results" / "analytic_against.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1))
    print(f"wrote {out}")
    return 0


def stages(args) -> int:
    """``--stages``: per-stage times of this checkout's analytic route on the wide tripods, from timers
    wrapped round the stages of ``assemble._build_raw`` and ``assemble._region_raw`` (each stance's least
    of three runs)."""
    import collections

    from poise.boundary import _compact, _sss_trace, assemble
    from poise.boundary import sss as _sss
    from poise.testing import random_wide_tripod

    if args.routes.split(",")[0] == "numba":
        poise.load_kernels()
    else:
        _kernels._STATE.update(tried=True, kernel=None)
    acc = collections.defaultdict(float)

    def wrap(mod, name):
        fn = getattr(mod, name)

        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                acc[name] += time.perf_counter() - t0

        setattr(mod, name, timed)

    for name in ("_check_input", "_linear_pieces", "_end_state", "_end_states", "_slope", "_region_of", "_region_raw"):
        if hasattr(assemble, name):  # (the stages of this checkout: older ones lack some)
            wrap(assemble, name)
    wrap(_compact, "scaled_geometry")
    for name in ("trace_arc", "trace_loop"):
        wrap(_sss, name)
    wrap(_sss_trace, "seed_dual")
    try:  # (the loop's seed, where the loop has a module of its own)
        from poise.boundary import _sss_loop

        wrap(_sss_loop, "seed_dual")
    except ImportError:
        pass
    cs = [random_wide_tripod(np.random.default_rng([args.seed, 3, i])) for i in range(args.tripods)]
    for c in cs[:20]:
        analytic_region(c, tol=args.tol)
    rows = []
    for c in cs:
        best = None
        for _ in range(3):
            acc.clear()
            t0 = time.perf_counter()
            analytic_region(c, tol=args.tol)
            t = time.perf_counter() - t0
            if best is None or t < best[0]:
                best = (t, dict(acc))
        rows.append(best)
    total = np.array([r[0] for r in rows]) * 1e3
    names = sorted({k for _, a in rows for k in a})
    print(f"{args.routes.split(',')[0]}, {args.tripods} wide tripods, tol {args.tol:g}: total median {np.median(total):.3f} ms")
    for k in names:
        v = np.array([a.get(k, 0.0) for _, a in rows]) * 1e3
        print(f"  {k:16s} median {np.median(v):.3f}  mean {v.mean():.3f}  p99 {np.percentile(v, 99):.3f} ms  (on {int((v > 0).sum())} stances)")
    return 0


def tail(args) -> int:
    """``--tail``: what makes the slowest stances slow. Times each wide tripod (CPU time, least of
    three runs, first of ``--routes``), then for the slowest 2 % prints the support points, the
    dense Newton batches (points, time), the refinement levels and the time in the other stages
    of the SSS tracing (CPU-time timers wrapped round ``_sss_trace``'s functions; nested times overlap)."""
    import collections

    from poise.boundary import _sss_trace, fallback_counts
    from poise.testing import random_wide_tripod

    if args.routes.split(",")[0] == "numba":
        poise.load_kernels()
    else:
        _kernels._STATE.update(tried=True, kernel=None)
    acc = collections.defaultdict(float)
    dense = []

    def wrap(name):
        fn = getattr(_sss_trace, name)

        def timed(*a, **k):
            t0 = time.process_time()  # (CPU time, as the totals: the machine may be shared)
            try:
                return fn(*a, **k)
            finally:
                dt = time.process_time() - t0
                acc[name] += dt
                if name == "_batch" and k.get("link") is not None:
                    dense.append((len(a[1]), dt))

        setattr(_sss_trace, name, timed)

    for name in ("_batch", "_two_levels", "_refine_levels", "_continue", "_sag_all", "_derivative", "_rescue"):
        wrap(name)
    cs = [random_wide_tripod(np.random.default_rng([args.seed, 3, i])) for i in range(args.tripods)]
    for c in cs[:20]:
        analytic_region(c, tol=args.tol)
    rows = []
    for c in cs:
        best = None
        for _ in range(3):
            acc.clear()
            dense.clear()
            fallback_counts(reset=True)
            t0 = time.process_time()
            r = analytic_region(c, tol=args.tol)
            t = time.process_time() - t0
            if best is None or t < best[0]:
                npts = 0 if r.inner is None else len(r.inner)
                best = (t, dict(acc), list(dense), fallback_counts(), npts)
        rows.append(best)
    ms = np.array([r[0] for r in rows]) * 1e3
    pts = np.array([r[4] for r in rows])
    st = _stats(ms)
    print(f"{args.routes.split(',')[0]}, {args.tripods} wide tripods, tol {args.tol:g}, CPU time: median "
          f"{st['median_ms']:.3f}  p90 {st['p90_ms']:.3f}  p99 {st['p99_ms']:.3f}  max {st['max_ms']:.3f} ms; "
          f"points median {int(np.median(pts))}, CPU per point (all stances) {ms.sum() / max(pts.sum(), 1) * 1e3:.3f} us")
    slow = np.argsort(-ms)[: max(1, args.tripods // 50)]
    print(f"the slowest {len(slow)} (points: median {int(np.median(pts[slow]))}; CPU time per point "
          f"{ms[slow].sum() / max(pts[slow].sum(), 1) * 1e3:.3f} us):")
    for i in slow.tolist():
        t, a, dn, fb, npts = rows[i]
        dn_pts = sum(n for n, _ in dn)
        dn_us = sum(d for _, d in dn) / max(dn_pts, 1) * 1e6
        stages_ = "  ".join(f"{k.lstrip('_')} {v * 1e3:.2f}" for k, v in sorted(a.items(), key=lambda kv: -kv[1]))
        print(f"  {i:4d} {t * 1e3:6.2f} ms  points {npts:5d}  dense {dn_pts:5d} ({dn_us:.2f} us each)  "
              f"refine_level {fb.get('refine_level', 0)}  coarse_split {fb.get('coarse_split', 0)}  | {stages_}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=200, help="timed runs of the analytic boundary (default 200)")
    ap.add_argument("--numeric-repeat", type=int, default=10, help="timed runs of each numeric region (default 10)")
    ap.add_argument("--scene", default="paper-experiment")
    ap.add_argument("--tol", type=float, default=1e-7, help="SSS sampling tolerance relative to the region's size")
    ap.add_argument("--out", default=str(HERE / "results" / "analytic.json"))
    ap.add_argument("--against", metavar="SRC", help="time this checkout's src against another source tree")
    ap.add_argument("--tripods", type=int, default=300, help="--against: wide tame tripods (default 300)")
    ap.add_argument("--rounds", type=int, default=2, help="--against: rounds, each tree once per round (default 2)")
    ap.add_argument("--against-repeat", type=int, default=3, help="--against: runs per stance and round (default 3)")
    ap.add_argument("--routes", default="numba,numpy", help="--against: comma-separated routes (numba, numpy)")
    ap.add_argument("--per-stance", action="store_true",
                    help="--against: also write each tree's least time per stance (ms, stance order) to the JSON")
    ap.add_argument("--seed", type=int, default=11, help="--against: seed of the tripods (default 11, as bench_wide)")
    ap.add_argument("--stages", action="store_true", help="per-stage times on --tripods wide tripods (first of --routes)")
    ap.add_argument("--tail", action="store_true",
                    help="the slowest 2 %% of --tripods wide tripods: points, dense batches, refinement, stage times")
    ap.add_argument("--peer-hpp", type=int, metavar="M", help="--against: both trees against hpp-centroidal-dynamics "
                    "with M generators on the 50 tame tripods of run_all (first of --routes)")
    args = ap.parse_args(argv)
    if args.against and args.peer_hpp:
        return peer_hpp(args)
    if args.stages:
        return stages(args)
    if args.tail:
        return tail(args)
    if args.against:
        return against(args)

    c = poise.scene(args.scene)
    r = analytic_region(c, tol=args.tol)  # (compiles the numba kernel on first use, if installed)
    compiled = _kernels.kernel() is not None
    t_an = _time(lambda: analytic_region(c, tol=args.tol), args.repeat)
    # the same with numpy only (no numba), in the same run
    state = dict(_kernels._STATE)
    _kernels._STATE.update(tried=True, kernel=None)
    try:
        r_np = analytic_region(c, tol=args.tol)
        t_np = _time(lambda: analytic_region(c, tol=args.tol), args.repeat)
    finally:
        _kernels._STATE.update(state)
    size = float(np.ptp(r.inner, axis=0).max())
    haus = _hausdorff_nested(r.inner, r.outer)
    pieces = [
        {"type": p.type, "contacts": list(p.contacts), "motion": p.motion, "points": len(p.points)} for p in r.pieces
    ]

    route = "numba" if compiled else "numpy"
    rows = [(f"analytic ({route})", f"tol {args.tol:g} of size", t_an, r)]
    if compiled:
        rows.append(("analytic (numpy only)", f"tol {args.tol:g} of size", t_np, r_np))
    numeric = {}
    for label, tol in (("numeric, tol 1e-6", 1e-6), ("numeric, same gap", max(r.gap, 1e-9))):
        rn = poise.region(c, method="numeric", tol=tol)
        t_num = _time(lambda tol=tol: poise.region(c, method="numeric", tol=tol), args.numeric_repeat)
        rows.append((label, f"area gap {tol:.2g}", t_num, rn))
        numeric[label] = {
            "tol": tol,
            "median_ms": float(np.median(t_num)),
            "min_ms": float(t_num.min()),
            "area": rn.area,
            "gap": rn.gap,
            "hausdorff": _hausdorff_nested(rn.inner, rn.outer),
            "n_solves": rn.n_solves,
            "vertices": len(rn.inner),
        }

    print(f"scene {args.scene!r}: {len(r.pieces)} pieces {[p.type for p in r.pieces]}, {len(r.inner)} boundary points")
    print(f"{'method':24s} {'setting':22s} {'median ms':>10s} {'min ms':>8s} {'area m^2':>12s} {'hausdorff m':>12s}")
    for label, setting, t, reg in rows:
        h = haus if reg is r else _hausdorff_nested(reg.inner, reg.outer)
        print(f"{label:24s} {setting:22s} {np.median(t):10.3f} {t.min():8.3f} {reg.area:12.8f} {h:12.3e}")
    met = float(np.median(t_an)) <= TARGET_MS
    print(f"target: analytic median <= {TARGET_MS} ms ({route}): {'met' if met else 'MISSED'}")
    if not compiled:
        print("(numba is not installed: pip install -e '.[fast]' for the compiled kernel)")

    result = {
        "scene": args.scene,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "numba": _numba_version(),
        "analytic": {
            "route": route,
            "tol": args.tol,
            "repeat": args.repeat,
            "median_ms": float(np.median(t_an)),
            "min_ms": float(t_an.min()),
            "p90_ms": float(np.percentile(t_an, 90)),
            "target_ms": TARGET_MS,
            "target_met": met,
            "area": r.area,
            "size": size,
            "hausdorff_inner_outer": haus,
            "hausdorff_relative": haus / size,
            "boundary_points": len(r.inner),
            "pieces": pieces,
        },
        "analytic_numpy_only": {
            "median_ms": float(np.median(t_np)),
            "min_ms": float(t_np.min()),
            "p90_ms": float(np.percentile(t_np, 90)),
            "boundary_points": len(r_np.inner),
            "area": r_np.area,
        },
        "numeric": numeric,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
