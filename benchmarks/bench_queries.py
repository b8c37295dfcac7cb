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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--random", type=int, default=30)
    ap.add_argument("--out", default=str(HERE / "results" / "queries.json"))
    args = ap.parse_args(argv)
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
