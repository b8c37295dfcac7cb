"""Benchmark of the region queries (issue 12) and of the compact Region (issue 14 item 3).

    python benchmarks/bench_queries.py              # about a minute
    python benchmarks/bench_queries.py --repeat 5 --points 200000

Measured in one process, each against a baseline in the same run (timings on a shared machine are
noisy: medians and the slowest repeat are printed, and ratios to the baseline):

- ``Region.margin(points)`` on ``points`` random CoM positions, points per second; baseline
  ``Region.contains(points)`` (the binary-search point-in-polygon test) and the brute-force signed
  distance (every point to every edge segment);
- ``Region.center()`` and ``Region.nearest(point)``, milliseconds per call; baseline one exact point
  test ``poise.equilibrium``;
- the Region's size in memory (deep sizeof) and pickled, for the built-in tripods and 30 seeded
  random tame tripods at tol 1e-6; baseline the layout before issue 14 (one SupportPoint and one
  BoundaryPiece object with its own arrays per vertex and piece, rebuilt here from the region).

Prints a table and writes ``benchmarks/results/queries.json``.

    python benchmarks/bench_queries.py --nearest-wide --against /path/to/other/src --ks 4,6,8,12 --stances 8

times instead the FIRST ``Region.nearest(point)`` call on numeric regions of wide stances
(:func:`poise.testing.random_wide_stance`, stance ``i`` of ``k`` from ``default_rng([seed, k, i])``):
a fresh region per query (not timed), queries half-way and 97 % of the way from the deepest CoM to a
random vertex of the inner polygon and 30 % beyond it. Two worker processes, this checkout and
``--against`` (before a change: there the first call traces every typed piece), are asked the same
query one after the other, which goes first alternating, so both see the same load. Prints medians,
p90, p99 and max of wall and CPU time per k, the ratio of the medians, and (``--counts``) the support
solves and Newton solves of the local trace and of the full one; writes
``benchmarks/results/queries_nearest.json``.

    python benchmarks/bench_queries.py --nearest-agreement --ks 4,6,8,12 --stances 10

compares the local answers with the full trace's (the oracle of tests/test_nearest_local.py) on
nine queries per stance and prints the counts and the differences (relative to the region's size).
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import platform
import sys
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import poise  # noqa: E402
from poise.region import BoundaryPiece, SupportPoint  # noqa: E402
from poise.testing import random_tame_tripod  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
from test_region import deep_sizeof  # noqa: E402


def _stats(samples):
    a = np.asarray(samples, dtype=float)
    return {"median": float(np.median(a)), "worst": float(a.max()), "best": float(a.min())}


def _time(fn, repeat):
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def _brute_signed(poly, pts, inside):
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    ab2 = (ab * ab).sum(axis=1)
    d = np.empty(len(pts))
    for s in range(0, len(pts), 2048):
        p = pts[s : s + 2048]
        ap = p[:, None, :] - a[None]
        t = np.clip((ap * ab).sum(-1) / ab2, 0, 1)
        q = ap - t[..., None] * ab
        d[s : s + 2048] = np.sqrt((q * q).sum(-1)).min(axis=1)
    return np.where(inside, d, -d)


def _legacy(r):
    """The layout before issue 14: an object per vertex and per piece, each with its own arrays."""
    verts = tuple(SupportPoint(v.xy.copy(), v.direction.copy(), v.upper, v.forces.copy(), v.lift, v.slide, v.stick)
                  for v in r.vertices)
    pieces = tuple(BoundaryPiece(p.type, p.contacts, p.motion, p.sliding_directions, p.points.copy(), p.forces.copy())
                   for p in r.pieces)
    return {"status": r.status, "inner": r.inner.copy(), "outer": r.outer.copy(), "contacts": r.contacts,
            "vertices": verts, "pieces": pieces, "unbounded_directions": r.unbounded_directions.copy(),
            "box": r.box, "method": r.method, "n_solves": r.n_solves, "tol": r.tol}


def bench_margin(scenes, n_points, repeat):
    rows = {}
    rng = np.random.default_rng(0)
    for name, r in scenes.items():
        lo, hi = r.outer.min(axis=0), r.outer.max(axis=0)
        span = hi - lo
        pts = rng.uniform(lo - 0.25 * span, hi + 0.25 * span, size=(n_points, 2))
        r.margin(pts[:1000])  # warm up
        t_margin = _time(lambda r=r, pts=pts: r.margin(pts), repeat)
        t_contains = _time(lambda r=r, pts=pts: r.contains(pts), repeat)
        n_brute = min(n_points, 100_000)
        inside = r.contains(pts[:n_brute])
        sub = pts[:n_brute]
        t_brute = _time(lambda r=r, sub=sub, inside=inside: _brute_signed(r.inner, sub, inside), max(1, repeat // 2))
        err = float(np.abs(r.margin(pts[:n_brute]) - _brute_signed(r.inner, pts[:n_brute], inside)).max())
        m, c, b = (_stats(t) for t in (t_margin, t_contains, t_brute))
        rows[name] = {
            "vertices": len(r.inner),
            "points": n_points,
            "margin_points_per_s": n_points / m["median"],
            "margin_points_per_s_worst": n_points / m["worst"],
            "contains_points_per_s": n_points / c["median"],
            "brute_points_per_s": n_brute / b["median"],
            "margin_vs_brute_speedup": (n_points / m["median"]) / (n_brute / b["median"]),
            "max_abs_difference_to_brute_m": err,
        }
    return rows


def bench_center_nearest(scenes, repeat):
    rows = {}
    for name, r in scenes.items():
        xy, _ = r.center()
        probe = xy + 0.5 * (r.inner[0] - xy)
        t_center = _time(r.center, repeat)
        t_nearest = _time(lambda r=r, probe=probe: r.nearest(probe), repeat)
        t_eq = _time(lambda r=r, probe=probe: poise.equilibrium(r.contacts, probe), repeat)
        c, n, e = (_stats(t) for t in (t_center, t_nearest, t_eq))
        rows[name] = {
            "center_ms": 1e3 * c["median"], "center_ms_worst": 1e3 * c["worst"],
            "nearest_ms": 1e3 * n["median"], "nearest_ms_worst": 1e3 * n["worst"],
            "equilibrium_ms": 1e3 * e["median"],
            "center_vs_equilibrium": c["median"] / e["median"],
            "nearest_vs_equilibrium": n["median"] / e["median"],
        }
    return rows


def bench_size(scenes, n_random):
    rows = {}
    rng = np.random.default_rng(20261217)
    randoms = [poise.region(random_tame_tripod(rng), tol=1e-6) for _ in range(n_random)]
    cases = {name: [r] for name, r in scenes.items() if r.contacts.k == 3}
    cases[f"{n_random} random tame tripods"] = randoms
    for name, regions in cases.items():
        mem = [deep_sizeof(r) for r in regions]
        pk = [len(pickle.dumps(r)) for r in regions]
        old_mem = [deep_sizeof(_legacy(r)) for r in regions]
        old_pk = [len(pickle.dumps(_legacy(r))) for r in regions]
        pts = [len(r.inner) for r in regions]
        rows[name] = {
            "boundary_points_median": float(np.median(pts)), "boundary_points_max": int(max(pts)),
            "memory_bytes": _stats(mem), "pickle_bytes": _stats(pk),
            "legacy_memory_bytes": _stats(old_mem), "legacy_pickle_bytes": _stats(old_pk),
            "memory_ratio_median": float(np.median(np.array(mem) / np.array(old_mem))),
            "pickle_ratio_median": float(np.median(np.array(pk) / np.array(old_pk))),
            "share_within_30kB_memory": float(np.mean(np.array(mem) <= 30_000)),
            "share_within_30kB_pickle": float(np.mean(np.array(pk) <= 30_000)),
        }
    return rows


def _wide_queries(seed, k, i, tol=1e-6):
    """The stance and the three query points of ``--nearest-wide`` (as tests/test_nearest_local.py)."""
    from poise.testing import random_wide_stance

    c = random_wide_stance(np.random.default_rng([seed, k, i]), k)
    r = poise.region(c, method="numeric", tol=tol)
    if r.status != "bounded":
        return c, r, []
    rng = np.random.default_rng([seed, k, i, 1])
    ctr = r.center().xy
    v = r.inner[rng.integers(len(r.inner))]
    return c, r, [ctr + f * (v - ctr) for f in (0.5, 0.97, 1.3)]


def _nearest_worker(counts: bool, tol: float) -> int:
    """Answer ``seed k i j`` lines on stdin: the first ``nearest`` call's wall and CPU time for
    query ``j`` on a fresh region, and (``counts``) the trace's solves, as one JSON line."""
    import inspect

    poise.load_kernels()
    local = "trace" in inspect.signature(poise.Region.nearest).parameters
    for line in sys.stdin:
        seed, k, i, j = (int(x) for x in line.split())
        c, r, pts = _wide_queries(seed, k, i, tol)
        if j >= len(pts):
            print(json.dumps({"skip": r.status}), flush=True)
            continue
        r = poise.region(c, method="numeric", tol=tol)  # fresh: nothing traced
        w, cpu = time.perf_counter(), time.process_time()
        n = r.nearest(pts[j])
        out = {"wall": time.perf_counter() - w, "cpu": time.process_time() - cpu, "type": n.type,
               "local": local, "traced": len(r.known_pieces()) > 0}
        if counts:
            from poise.pieces import trace_pieces

            if local:
                from poise import _queries
                from poise.pieces import trace_window

                wins, _gap = _queries._windows(r, pts[j])
                tr = trace_window(r, wins or [(0.0, 2 * np.pi)], point=pts[j])
                out["window_rad"] = float(sum(b - a for a, b in wins)) if wins else 2 * np.pi
            else:
                tr = trace_pieces(r)
            out["solves"], out["newton"] = tr.n_solves, tr.n_newton
        print(json.dumps(out), flush=True)
    return 0


def _q(a):
    a = np.asarray(a, dtype=float)
    return {"median": float(np.median(a)), "p90": float(np.quantile(a, 0.9)), "p99": float(np.quantile(a, 0.99)),
            "max": float(a.max()), "n": int(len(a))}


def bench_nearest_wide(args) -> int:
    import subprocess

    def worker(src):
        env = dict(os.environ, PYTHONPATH=src)
        cmd = [sys.executable, str(Path(__file__).resolve()), "--nearest-worker", "--tol", repr(args.tol)]
        cmd += ["--counts"] if args.counts else []
        return subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)

    this = str(HERE.parent / "src")
    procs = {"after": worker(this), "before": worker(args.against)}
    rows = {}
    n = 0
    for k in [int(x) for x in args.ks.split(",")]:
        got = {"after": [], "before": []}
        for i in range(args.stances):
            for j in range(3):
                order = ("after", "before") if n % 2 == 0 else ("before", "after")
                n += 1
                for side in order:
                    p = procs[side]
                    p.stdin.write(f"{args.seed} {k} {i} {j}\n")
                    p.stdin.flush()
                    got[side].append(json.loads(p.stdout.readline()))
        row = {}
        for side, res in got.items():
            res = [x for x in res if "skip" not in x]
            row[side] = {"wall_ms": _q([1e3 * x["wall"] for x in res]), "cpu_ms": _q([1e3 * x["cpu"] for x in res]),
                         "local": bool(res and res[0]["local"]), "full_trace_fallbacks": sum(x["traced"] for x in res)}
            if args.counts and res:
                row[side]["solves"] = _q([x["solves"] for x in res])
                row[side]["newton"] = _q([x["newton"] for x in res])
                if "window_rad" in res[0]:
                    row[side]["window_rad"] = _q([x["window_rad"] for x in res])
        a, b = got["after"], got["before"]
        pairs = [(x, y) for x, y in zip(a, b) if "skip" not in x and "skip" not in y]
        row["types_equal"] = sum(x["type"] == y["type"] for x, y in pairs)
        row["queries"] = len(pairs)
        row["ratio_median_wall"] = row["after"]["wall_ms"]["median"] / row["before"]["wall_ms"]["median"]
        rows[k] = row
        print(f"k={k:<3} queries {len(pairs):>3}  first nearest() wall ms: after median {row['after']['wall_ms']['median']:.2f} "
              f"p90 {row['after']['wall_ms']['p90']:.2f} p99 {row['after']['wall_ms']['p99']:.2f} max {row['after']['wall_ms']['max']:.2f} | "
              f"before median {row['before']['wall_ms']['median']:.1f} p90 {row['before']['wall_ms']['p90']:.1f} "
              f"p99 {row['before']['wall_ms']['p99']:.1f} max {row['before']['wall_ms']['max']:.1f} | ratio {row['ratio_median_wall']:.4f} "
              f"| cpu after {row['after']['cpu_ms']['median']:.2f} before {row['before']['cpu_ms']['median']:.1f} "
              f"| types equal {row['types_equal']}/{len(pairs)} | full-trace fallbacks {row['after']['full_trace_fallbacks']}", flush=True)
        if args.counts:
            for side in ("after", "before"):
                r_ = row[side]
                print(f"      {side}: solves median {r_['solves']['median']:.0f} max {r_['solves']['max']:.0f}, "
                      f"newton median {r_['newton']['median']:.0f} max {r_['newton']['max']:.0f}"
                      + (f", window median {r_['window_rad']['median']:.3f} rad max {r_['window_rad']['max']:.3f}"
                         if "window_rad" in r_ else ""))
    for p in procs.values():
        p.stdin.close()
        p.wait()
    out = {"machine": {"python": platform.python_version(), "cpus": os.cpu_count()}, "against": args.against,
           "seed": args.seed, "stances_per_k": args.stances, "region_tol": args.tol, "rows": rows}
    default = HERE / "results" / ("queries_nearest.json" if args.tol == 1e-6 else f"queries_nearest_tol{args.tol:g}.json")
    path = Path(args.out if args.out != str(HERE / "results" / "queries.json") else default)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path}")
    return 0


def bench_nearest_agreement(args) -> int:
    """``--nearest-agreement``: the local answers against the full trace's on the same queries
    (each region answers locally first, then traces every piece): distances, points, normals,
    types and motions; a type may differ only where a junction lies between the two answers."""
    poise.load_kernels()
    rows = {"queries": 0, "types_equal": 0, "at_junction": 0, "other_type_differences": 0}
    dd, dq, dn, cpu = [], [], [], []
    for k in [int(x) for x in args.ks.split(",")]:
        for i in range(args.stances):
            c, r, pts = _wide_queries(args.seed, k, i)
            if not pts:
                continue
            size = float(np.ptp(r.outer, axis=0).max())
            rng = np.random.default_rng([args.seed, k, i, 2])
            ctr = r.center().xy
            verts = r.inner[rng.choice(len(r.inner), 3, replace=False)]
            pts = pts + [ctr + f * (v - ctr) for v in verts for f in (0.5, 0.97, 1.3)]
            local = []
            for p in pts:
                t = time.process_time()
                local.append(r.nearest(p))
                cpu.append(time.process_time() - t)
            for p, a in zip(pts, local):
                b = r.nearest(p, trace="full")
                rows["queries"] += 1
                dd.append(abs(np.linalg.norm(p - a.point) - np.linalg.norm(p - b.point)) / size)
                dq.append(float(np.linalg.norm(a.point - b.point)) / size)
                if a.type == b.type and a.motion == b.motion:
                    rows["types_equal"] += 1
                    dn.append(float(np.arccos(np.clip(a.normal @ b.normal, -1, 1))))
                else:
                    ends = r.pieces[b.piece].points[[0, -1]]
                    near = np.linalg.norm(ends - b.point, axis=1).min() <= np.linalg.norm(a.point - b.point) + 1e-9 * size
                    rows["at_junction" if near else "other_type_differences"] += 1
    rows["distance_difference_rel"] = _q(dd)
    rows["point_difference_rel"] = _q(dq)
    rows["normal_angle_rad_same_type"] = _q(dn)
    rows["local_cpu_ms"] = _q(1e3 * np.array(cpu))
    print(json.dumps(rows, indent=1))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--random", type=int, default=30)
    ap.add_argument("--out", default=str(HERE / "results" / "queries.json"))
    ap.add_argument("--nearest-wide", action="store_true", help="time the first nearest() on wide numeric regions")
    ap.add_argument("--against", default=None, help="with --nearest-wide: the other source tree (before)")
    ap.add_argument("--ks", default="4,6,8,12")
    ap.add_argument("--stances", type=int, default=8)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--counts", action="store_true", help="with --nearest-wide: also count the traces' solves")
    ap.add_argument("--tol", type=float, default=1e-6, help="with --nearest-wide: the regions' tol")
    ap.add_argument("--nearest-worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--nearest-agreement", action="store_true",
                    help="the local nearest() against the full trace's on wide stances (--ks, --stances, --seed)")
    args = ap.parse_args(argv)
    if args.nearest_worker:
        return _nearest_worker(args.counts, args.tol)
    if args.nearest_agreement:
        return bench_nearest_agreement(args)
    if args.nearest_wide:
        if not args.against:
            ap.error("--nearest-wide needs --against SRC (the source tree to compare with)")
        return bench_nearest_wide(args)
    scenes = {name: poise.region(poise.scene(name), tol=1e-6)
              for name in ("paper-experiment", "motivational", "flat-tripod", "quadruped-rough")}
    out = {
        "machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine(),
                    "cpus": os.cpu_count()},
        "margin": bench_margin(scenes, args.points, args.repeat),
        "center_nearest": bench_center_nearest(scenes, args.repeat),
        "size": bench_size(scenes, args.random),
    }
    print(f"{'margin':<18} {'verts':>6} {'Mpts/s med':>11} {'worst':>7} {'contains':>9} {'brute':>7} {'x brute':>8}")
    for name, row in out["margin"].items():
        print(f"{name:<18} {row['vertices']:>6} {row['margin_points_per_s'] / 1e6:>11.2f} "
              f"{row['margin_points_per_s_worst'] / 1e6:>7.2f} {row['contains_points_per_s'] / 1e6:>9.2f} "
              f"{row['brute_points_per_s'] / 1e6:>7.3f} {row['margin_vs_brute_speedup']:>8.1f}")
    print(f"\n{'queries [ms]':<18} {'center':>8} {'worst':>8} {'nearest':>8} {'worst':>8} {'equilibrium':>12}")
    for name, row in out["center_nearest"].items():
        print(f"{name:<18} {row['center_ms']:>8.2f} {row['center_ms_worst']:>8.2f} {row['nearest_ms']:>8.3f} "
              f"{row['nearest_ms_worst']:>8.3f} {row['equilibrium_ms']:>12.2f}")
    print(f"\n{'size [kB]':<26} {'points':>7} {'memory':>8} {'max':>7} {'pickle':>8} {'max':>7} "
          f"{'legacy mem':>11} {'legacy pkl':>11} {'<=30kB':>7}")
    for name, row in out["size"].items():
        print(f"{name:<26} {row['boundary_points_median']:>7.0f} {row['memory_bytes']['median'] / 1e3:>8.1f} "
              f"{row['memory_bytes']['worst'] / 1e3:>7.1f} {row['pickle_bytes']['median'] / 1e3:>8.1f} "
              f"{row['pickle_bytes']['worst'] / 1e3:>7.1f} {row['legacy_memory_bytes']['median'] / 1e3:>11.1f} "
              f"{row['legacy_pickle_bytes']['median'] / 1e3:>11.1f} {row['share_within_30kB_pickle']:>7.0%}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
