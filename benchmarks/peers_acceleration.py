"""poise's exact point test under a CoM acceleration against hpp-centroidal-dynamics (issue 12, item 7).

hpp-centroidal-dynamics' ``computeEquilibriumRobustness(com, ddc)`` (``EQUILIBRIUM_ALGORITHM_LP``,
``m = 64`` generators per contact, one ``mu``) answers "feasible" when its robustness is >= 0. Its cones
are m-sided pyramids with edges on the exact cone, so they contain the exact cone shrunk to
``mu cos(pi / m)`` and lie inside the exact one, whatever their orientation. Hence, at every CoM:

    poise feasible with mu cos(pi/m)  =>  hpp feasible  =>  poise feasible with mu

and the two may differ only in the band between those two exact regions. This script samples CoM
positions around each benchmark stance's region, static and accelerated, and counts

* ``violations``: points where hpp contradicts one of the two implications (should be 0), and
* ``band``: points in the band (where a 64-gon and the exact cone legitimately differ),

and times both point tests (medians and 90th percentiles per point, same process).

    python benchmarks/peers_acceleration.py [--points 300] [--out benchmarks/results/peers_acceleration.json]

The run of benchmarks/results/peers_acceleration.txt used --points 60 (about 30 min on 2 shared cores,
most of it hpp's m = 64 LPs).

Needs the ``bench`` extra (``bash benchmarks/setup.sh``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import peers  # noqa: E402
import scenes  # noqa: E402

import poise  # noqa: E402
from poise.loads import STANDARD_GRAVITY  # noqa: E402

M = 64
ACCELERATIONS = [(0.0, 0.0, 0.0), (1.5, 0.0, 0.0), (0.0, -1.0, 0.5), (2.0, 1.0, -2.0), (-1.0, 2.5, 1.5)]


def _boundary_distance(poly, pts) -> np.ndarray:
    """Distance of each point to the boundary of a convex polygon (inside or outside)."""
    n = len(poly)
    return np.min([peers._seg_dist(poly[i], poly[(i + 1) % n], pts) for i in range(n)], axis=0)


def compare(contacts, acc, n_points: int, rng) -> dict:
    hpp = peers.import_hpp()
    mu = peers._uniform_mu(contacts)
    z = float(contacts.points[:, 2].mean()) + 0.5 * contacts.scale
    acc = np.asarray(acc, float)
    kw = dict(acceleration=acc, com_height=z) if acc.any() else {}
    reg = poise.region(contacts, method="numeric", tol=1e-5, **kw)
    if reg.status not in ("bounded", "degenerate") or not len(reg.outer):
        return {"status": reg.status}
    lo, hi = reg.outer.min(axis=0), reg.outer.max(axis=0)
    pad = 0.15 * (hi - lo).max()
    pts = rng.uniform(lo - pad, hi + pad, size=(n_points, 2))
    shrunk = contacts.with_mu(mu * np.cos(np.pi / M))
    t0 = time.perf_counter()
    exact = poise.equilibrium(contacts, pts, **kw).feasible
    t_poise = (time.perf_counter() - t0) / n_points
    inner = poise.equilibrium(shrunk, pts, **kw).feasible
    eq = hpp.Equilibrium("bench", 1.0, M, hpp.SOLVER_LP_QPOASES, True, 0, False)
    eq.setNewContacts(np.asarray(contacts.points, float), np.asarray(contacts.normals, float), mu,
                      hpp.EquilibriumAlgorithm.EQUILIBRIUM_ALGORITHM_LP)
    feas_h = np.zeros(n_points, dtype=bool)
    times = []
    for j, p in enumerate(pts):
        c = np.array([p[0], p[1], z])
        t1 = time.perf_counter()
        status, rob = eq.computeEquilibriumRobustness(c, acc)
        times.append(time.perf_counter() - t1)
        feas_h[j] = status == hpp.LP_STATUS_OPTIMAL and rob >= 0.0
    viol_in = int((inner & ~feas_h).sum())  # poise(mu cos) feasible, hpp not
    viol_out = int((feas_h & ~exact).sum())  # hpp feasible, poise(mu) not
    band = exact & ~inner
    # the distance of each violation from the exact region's boundary (relative to the stance size)
    bad = (inner & ~feas_h) | (feas_h & ~exact)
    depth = float(_boundary_distance(reg.inner, pts[bad]).max() / contacts.scale) if bad.any() else None
    return {
        "status": reg.status,
        "points": n_points,
        "feasible_exact": int(exact.sum()),
        "feasible_hpp": int(feas_h.sum()),
        "band": int(band.sum()),
        "hpp_in_band": int((band & feas_h).sum()),
        "violations_inner": viol_in,
        "violations_outer": viol_out,
        "violation_depth_rel": depth,
        "t_hpp_median_us": float(np.median(times) * 1e6),
        "t_hpp_p90_us": float(np.percentile(times, 90) * 1e6),
        "t_poise_mean_us": float(t_poise * 1e6),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=300)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(12)
    bench = scenes.paper_scenes() + scenes.tame_tripods(6) + scenes.stances(4, 3) + scenes.stances(6, 2)
    rows = []
    for sc in bench:
        for acc in ACCELERATIONS:
            try:
                res = compare(sc.contacts, acc, args.points, rng)
            except poise.PoiseError as exc:
                res = {"status": f"error: {exc}"}
            res.update(scene=sc.name, group=sc.group, acceleration=list(acc))
            rows.append(res)
            if "points" in res:
                print(f"{sc.name:28s} a={str(acc):20s} exact {res['feasible_exact']:4d} hpp {res['feasible_hpp']:4d} "
                      f"band {res['band']:3d} violations {res['violations_inner']}/{res['violations_outer']} "
                      f"hpp {res['t_hpp_median_us']:.0f} us (p90 {res['t_hpp_p90_us']:.0f})  "
                      f"poise {res['t_poise_mean_us']:.0f} us/point", flush=True)
            else:
                print(f"{sc.name:28s} a={acc}: {res['status']}", flush=True)
    done = [r for r in rows if "points" in r]
    total = {
        "g0": STANDARD_GRAVITY,
        "m": M,
        "cases": len(done),
        "points": sum(r["points"] for r in done),
        "band": sum(r["band"] for r in done),
        "violations": sum(r["violations_inner"] + r["violations_outer"] for r in done),
    }
    print(json.dumps(total))
    if args.out:
        Path(args.out).write_text(json.dumps({"summary": total, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
