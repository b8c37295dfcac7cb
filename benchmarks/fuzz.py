"""Seeded fuzzing of the certified numeric region, with every certificate checked independently.

Random stances (k = 1..12; tame tripods, general, empty, degenerate and unbounded kinds; scales
from 1 cm to 100 m, up to 1e6 m from the origin; normals up to 80 degrees from vertical; mu from
0.01 to 2) go through ``poise.region(method="numeric")``. For each answer:

* every inner vertex's witness forces balance the weight (eq. 1) inside the cones, and the exact
  point test ``poise.equilibrium`` accepts the vertex;
* no feasible point lies outside the outer polygon: points pushed just outside every outer
  vertex are rejected by ``poise.equilibrium`` (an independent solver), and the inner polygon lies
  in the region of circumscribed pyramids (``poise.project(..., cone="pyramid-outer")``, HiGHS);
* the only exception allowed is :class:`poise.InputError`.

Usage::

    python benchmarks/fuzz.py --n 10000 --seed 0            # writes benchmarks/results/fuzz.json
    python benchmarks/fuzz.py --n 500 --tol 1e-4 --json -   # print the JSON instead
    python benchmarks/fuzz.py --tol8                        # tol 1e-8 over the benchmark tripods

The generator :func:`random_stance` is importable (``tests/test_fuzz.py`` runs a slice).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import traceback
import warnings
from collections import Counter
from pathlib import Path

import numpy as np

KINDS = ("tame", "general", "empty", "degenerate", "unbounded")


def _normals(rng, k, max_tilt, azimuth=None):
    tilt = rng.uniform(0.0, max_tilt, k)
    az = rng.uniform(0, 2 * np.pi, k) if azimuth is None else azimuth
    return np.column_stack([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])


def _mu(rng, k, lo=0.01, hi=2.0):
    return np.exp(rng.uniform(np.log(lo), np.log(hi), k))


def random_stance(rng: np.random.Generator):
    """One random stance: ``(kind, points (k, 3) [m], normals (k, 3), mu (k,))``.

    The kind is drawn among :data:`KINDS`; the stance is scaled by ``s`` log-uniform in
    [0.01, 100] m and moved by up to 1e6 m (log-uniform distance, one in five at the origin).
    """
    kind = KINDS[int(rng.integers(len(KINDS)))]
    max_tilt = np.deg2rad(80.0)
    if kind == "tame":
        from poise.testing import random_tame_tripod

        c = random_tame_tripod(rng)
        pts, nrm, mu = c.points / c.scale, c.normals, c.mu * np.exp(rng.uniform(np.log(0.1), np.log(2.0), 3))
        mu = np.clip(mu, 0.01, 2.0)
    elif kind == "general":
        k = int(rng.integers(1, 13))
        pts = np.column_stack([rng.uniform(-0.5, 0.5, (k, 2)), rng.uniform(0, 0.5, k)])
        nrm, mu = _normals(rng, k, max_tilt), _mu(rng, k)
    elif kind == "empty":
        # every contact pushes the same horizontal way, with little friction
        k = int(rng.integers(1, 13))
        pts = np.column_stack([rng.uniform(-0.5, 0.5, (k, 2)), rng.uniform(0, 0.5, k)])
        az = rng.uniform(0, 2 * np.pi)
        tilt = rng.uniform(np.deg2rad(40), max_tilt, k)
        nrm = np.column_stack([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])
        mu = np.minimum(_mu(rng, k, 0.01, 0.3), 0.5 * np.tan(np.pi / 2 - tilt))
    elif kind == "degenerate":
        k = int(rng.integers(1, 7))
        u = rng.normal(size=3)
        u[2] *= 0.3
        u /= np.linalg.norm(u)
        pts = np.outer(rng.uniform(-0.5, 0.5, k), u)
        nrm, mu = _normals(rng, k, max_tilt), _mu(rng, k)
    else:  # unbounded: walls facing each other, squeezed with much friction
        k = int(rng.integers(2, 13))
        pts = np.column_stack([rng.uniform(-0.5, 0.5, (k, 2)), rng.uniform(0, 0.5, k)])
        side = np.where(np.arange(k) % 2 == 0, 0.0, np.pi) + rng.uniform(-0.3, 0.3, k)
        tilt = rng.uniform(np.deg2rad(60), max_tilt, k)
        nrm = np.column_stack([np.sin(tilt) * np.cos(side), np.sin(tilt) * np.sin(side), np.cos(tilt)])
        pts[:, 0] = np.where(np.arange(k) % 2 == 0, -0.5, 0.5) + 0.05 * rng.normal(size=k)
        mu = _mu(rng, k, 0.5, 2.0)
    s = float(np.exp(rng.uniform(np.log(0.01), np.log(100.0))))
    offset = np.zeros(3)
    if rng.random() > 0.2:
        dist = float(np.exp(rng.uniform(0.0, np.log(1e6))))
        az = rng.uniform(0, 2 * np.pi)
        offset = np.array([dist * np.cos(az), dist * np.sin(az), rng.uniform(-1, 1) * min(dist, 100.0)])
    return kind, pts * s + offset, nrm, mu


def _figures(c, tol):
    tilt = np.degrees(np.arccos(np.clip(c.normals[:, 2], -1, 1)))
    return dict(k=int(c.k), scale=float(c.scale), origin_distance=float(np.linalg.norm(c.points.mean(axis=0))),
                mu_min=float(c.mu.min()), mu_max=float(c.mu.max()), max_tilt_deg=float(tilt.max()), tol=tol)


def check_region(c, r) -> list[str]:
    """Independent checks of a region's certificates; returns the failures found (empty: all hold)."""
    import poise
    from poise import _polygon

    bad: list[str] = []
    pc = c.points.mean(axis=0)
    rel = c.points - pc
    size = c.scale
    # world coordinates 1e6 m from the origin round to 1e-10 m: allow a few units of that
    far = 1e-15 * float(np.linalg.norm(pc))
    size_tol = 1e-12 * size + far
    # a zero-area region has no strictly feasible force set to mix rounding-level cone violations
    # away with (projection.py's polish): its witnesses hold to the conic solver's precision
    cone_tol = 1e-9 if r.status == "degenerate" else 1e-12
    # witness forces: eq. 1 about the centroid (unit weight), inside the cones
    for v in r.vertices:
        f = np.asarray(v.forces)
        if not np.isfinite(f).all():
            bad.append("witness forces not finite")
            break
        # squeezing forces (a box-clipped unbounded region) can reach 1e9 times the weight, and
        # their rounding with them: every tolerance scales with the largest force
        big = max(1.0, float(np.abs(f).max()))
        if np.abs(f.sum(axis=0) - [0, 0, 1]).max() > 1e-12 * big:
            bad.append(f"witness forces do not balance the weight ({np.abs(f.sum(axis=0) - [0, 0, 1]).max():.2g})")
            break
        tau = np.cross(rel, f).sum(axis=0)
        xy = np.asarray(v.xy) - pc[:2]
        err = max(abs(tau[2]), np.abs([-tau[1] - xy[0], tau[0] - xy[1]]).max())
        if err > size_tol * big:
            bad.append(f"witness forces do not balance the torque ({err:.2g} N m per N)")
            break
        fn = np.einsum("ij,ij->i", f, c.normals)
        ft = np.linalg.norm(f - fn[:, None] * c.normals, axis=1)
        if (ft > c.mu * fn + cone_tol * big).any():
            bad.append(f"witness force outside its cone ({(ft - c.mu * fn).max():.2g})")
            break
    if r.status in ("bounded", "degenerate") and len(r.vertices):
        pts = np.array([v.xy for v in r.vertices])
        eq = poise.equilibrium(c, pts)
        if not np.all(eq.feasible):
            # the witness forces above are the vertex's certificate; the point test's tolerances
            # are its own, so this is reported apart (a disagreement, not a false certificate)
            bad.append(f"DISAGREE: point test rejects {int((~np.asarray(eq.feasible)).sum())} of {len(pts)} inner vertices")
            # and a hair inside: is it only the boundary's rounding? Each vertex moves towards the
            # centroid by 1e-9 of the stance size plus 100 units of the coordinates' rounding (far
            # from the origin a move of 1e-9 of a small region is below the last bit of the
            # coordinates, not inside), at most 1e-3 of the way
            if len(pts) >= 3:
                to_c = pts.mean(axis=0) - pts
                dist = np.linalg.norm(to_c, axis=1, keepdims=True)
                step = np.minimum(1e-9 * size + 100 * far, 1e-3 * dist)
                inward = pts + step * to_c / np.where(dist > 0, dist, 1.0)
                n_in = int((~np.asarray(poise.equilibrium(c, inward).feasible)).sum())
                if n_in:
                    bad.append(f"DISAGREE-INSIDE: point test rejects {n_in} points 1e-9 of the stance size inside the "
                               "inner vertices")
    if r.status == "bounded" and len(r.outer) >= 3:
        # probes: every outer edge's midpoint pushed out along the edge's normal, so each lies
        # outside the outer polygon by the margin, whatever the polygon's shape (slivers too)
        a, b = r.outer, np.roll(r.outer, -1, axis=0)
        e = b - a
        ln = np.linalg.norm(e, axis=1)
        keep = ln > 0
        nrm = np.column_stack([e[keep, 1], -e[keep, 0]]) / ln[keep, None]  # outward for ccw polygons
        span = float(np.ptp(r.outer, axis=0).max())
        probe = 0.5 * (a[keep] + b[keep]) + nrm * (1e-6 * span + 1e-7 * size + 100 * far)
        eq = poise.equilibrium(c, probe)
        acc = np.asarray(eq.feasible)
        if acc.any():
            # a counterexample only if its witness forces are feasible to rounding: the point test
            # accepts cone violations of its own tolerance (1e-11 of the weight), which on a sliver
            # 1e-10 m wide is worth far more than the probe's distance
            res = eq.residual
            exact = acc & (np.nan_to_num(res["cone"], nan=1.0) <= 1e-14) & (np.nan_to_num(res["force"], nan=1.0) <= 1e-12)
            exact &= np.nan_to_num(res["torque"], nan=1.0) <= 1e-12 * size + far
            if exact.any():
                bad.append(f"point test accepts {int(exact.sum())} points just outside the outer polygon, "
                           "with witness forces feasible to rounding")
            else:
                bad.append(f"DISAGREE: point test accepts {int(acc.sum())} points just outside the outer polygon "
                           f"within its tolerances (cone residual up to {np.nanmax(res['cone']):.2g})")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            po = poise.project(c, cone="pyramid-outer", sides=8, tol=1e-3)
        if po.status == "bounded" and len(po.outer) >= 3:
            d = _polygon.distance_to_polygon(po.outer, r.inner)
            if d.max() > 1e-7 * size + 100 * far:
                bad.append(f"inner polygon leaves the circumscribed-pyramid region by {d.max():.2g} m")
    if r.status == "unbounded" and len(r.inner) >= 3:
        # the recession cone: from a point a disc of radius rho inside the region, every point along a
        # reported ray is rho inside it too (the region plus its recession cone is the region), so 100
        # sizes out it is held unless the ray is wrong by more than rho / (100 size)
        x0 = r.inner.mean(axis=0)
        a, b = r.inner, np.roll(r.inner, -1, axis=0)
        e = b - a
        ln = np.hypot(e[:, 0], e[:, 1])
        keep = ln > 0
        rho = float(np.min((e[keep, 0] * (x0 - a[keep])[:, 1] - e[keep, 1] * (x0 - a[keep])[:, 0]) / ln[keep]))
        if rho > 1e-3 * size:
            out = x0 + 100 * size * np.asarray(r.unbounded_directions)
            held = np.asarray(poise.equilibrium(c, out).feasible)
            if not held.all():
                bad.append(f"{int((~held).sum())} of {len(held)} recession rays lead out of the region")
    return bad


def run_one(rng, tol):
    import poise

    kind, pts, nrm, mu = random_stance(rng)
    rec = dict(kind=kind)
    try:
        c = poise.Contacts(pts, nrm, mu)
    except poise.InputError as e:
        rec.update(status="input-error", message=str(e)[:200])
        return rec
    rec.update(_figures(c, tol))
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            r = poise.region(c, method="numeric", tol=tol)
        except poise.InputError as e:
            rec.update(status="input-error", message=str(e)[:200], time=time.perf_counter() - t0)
            return rec
        except Exception as e:  # noqa: BLE001 - every other exception is a failure to report
            rec.update(status="exception", message=f"{type(e).__name__}: {e}"[:500],
                       trace=traceback.format_exc()[-1500:], time=time.perf_counter() - t0)
            return rec
    rec.update(status=r.status, time=time.perf_counter() - t0, solves=int(r.n_solves), converged=bool(r.converged),
               gap=None if not np.isfinite(r.gap) else float(r.gap),
               warnings=[str(w.message)[:300] for w in caught if issubclass(w.category, poise.PoiseWarning)])
    try:
        fails = check_region(c, r)
    except Exception as e:  # noqa: BLE001
        fails = [f"checker raised {type(e).__name__}: {e}"[:300]]
    dis = [f for f in fails if f.startswith("DISAGREE")]
    fails = [f for f in fails if not f.startswith("DISAGREE")]
    if dis:
        rec["point_test_disagreements"] = dis
    if fails or dis:
        rec["stance"] = dict(points=c.points.tolist(), normals=c.normals.tolist(), mu=c.mu.tolist())
    if fails:
        rec["failures"] = fails
    return rec


def run(n: int, seed: int = 0, tol: float = 1e-4, progress: bool = False, checkpoint=None) -> dict:
    """Fuzz ``n`` stances; ``checkpoint(partial_results)`` is called every 500 stances."""
    rng = np.random.default_rng(seed)
    recs = []
    t0 = time.perf_counter()
    for i in range(n):
        recs.append(run_one(rng, tol))
        if (i + 1) % 500 == 0:
            if progress:
                print(f"{i + 1}/{n} stances, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
            if checkpoint is not None:
                checkpoint(_results(recs, i + 1, seed, tol, time.perf_counter() - t0))
    return _results(recs, n, seed, tol, time.perf_counter() - t0)


def _results(recs, n, seed, tol, wall) -> dict:
    times = np.array([r["time"] for r in recs if "time" in r])
    summary = dict(
        n=n, seed=seed, tol=tol, wall_s=wall,
        by_kind_status={f"{k}/{s}": v for (k, s), v in sorted(Counter((r["kind"], r["status"]) for r in recs).items())},
        by_status=dict(Counter(r["status"] for r in recs)),
        exceptions=sum(r["status"] == "exception" for r in recs),
        certificate_failures=sum(bool(r.get("failures")) for r in recs),
        point_test_disagreements=sum(bool(r.get("point_test_disagreements")) for r in recs),
        point_test_rejects_inside=sum(any("INSIDE" in m for m in r.get("point_test_disagreements", ())) for r in recs),
        not_converged=sum(r.get("converged") is False for r in recs),
        warned=sum(bool(r.get("warnings")) for r in recs),
        time_median_ms=float(np.median(times) * 1e3) if len(times) else None,
        time_p90_ms=float(np.quantile(times, 0.9) * 1e3) if len(times) else None,
        time_max_ms=float(times.max() * 1e3) if len(times) else None,
    )
    return dict(summary=summary, records=recs)


def _table(summary: dict) -> str:
    lines = [f"fuzz: {summary['n']} stances, seed {summary['seed']}, tol {summary['tol']:g}, {summary['wall_s']:.0f} s",
             "| kind/status | count |", "| --- | ---: |"]
    lines += [f"| {k} | {v} |" for k, v in summary["by_kind_status"].items()]
    lines += [f"exceptions other than InputError: {summary['exceptions']}",
              f"certificate failures: {summary['certificate_failures']}",
              f"stances where poise.equilibrium rejects a certified inner vertex: {summary['point_test_disagreements']}"
              f" (and points 1e-9 of the stance size inside them: {summary['point_test_rejects_inside']})",
              f"not converged (warned): {summary['not_converged']}; any PoiseWarning: {summary['warned']}",
              f"time per stance: median {summary['time_median_ms']:.1f} ms, p90 {summary['time_p90_ms']:.1f} ms, "
              f"max {summary['time_max_ms']:.0f} ms"]
    return "\n".join(lines)


def tol8(n_tame: int = 50, tol: float = 1e-8) -> dict:
    """The numeric region at ``tol`` over every bounded tame tripod of the benchmark sets (the
    paper's scenes, the motivational example, ``scenes.tame_tripods(n_tame)``, the built-in scenes)."""
    import poise

    sys.path.insert(0, str(Path(__file__).parent))
    import scenes as S

    sets = S.paper_scenes() + S.motivational_scenes()[0] + S.tame_tripods(n_tame) + S.builtin_scenes()
    rows = []
    for sc in sets:
        c = sc.contacts
        if c.k != 3 or not c.is_tame:
            continue
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = poise.region(c, method="numeric", tol=tol)
        if r.status == "bounded":
            rows.append(dict(scene=sc.name, converged=bool(r.converged), gap=float(r.gap), solves=int(r.n_solves),
                             time=time.perf_counter() - t0, warnings=[str(w.message)[:300] for w in caught]))
    ts = np.array([r["time"] for r in rows])
    ns = np.array([r["solves"] for r in rows])
    return dict(tol=tol, n=len(rows), converged=sum(r["converged"] for r in rows), max_gap=max(r["gap"] for r in rows),
                solves_median=float(np.median(ns)), solves_max=int(ns.max()), time_median_ms=float(np.median(ts) * 1e3),
                time_p90_ms=float(np.quantile(ts, 0.9) * 1e3), time_max_ms=float(ts.max() * 1e3),
                not_converged=[r for r in rows if not r["converged"]])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--json", default=str(Path(__file__).parent / "results" / "fuzz.json"),
                    help="where to write the results ('-' for stdout)")
    ap.add_argument("--tol8", action="store_true",
                    help="instead: tol 1e-8 over the bounded tame tripods of the benchmark sets (prints only)")
    args = ap.parse_args(argv)
    if args.tol8:
        print(json.dumps(tol8(), indent=1))
        return 0
    def write(out):
        text = json.dumps(out, indent=1)
        if args.json == "-":
            return
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(text)

    out = run(args.n, args.seed, args.tol, progress=True, checkpoint=write)
    print(_table(out["summary"]))
    for r in out["records"]:
        if r["status"] == "exception" or r.get("failures"):
            print("FAIL", {k: r[k] for k in r if k not in ("stance", "trace")})
    if args.json == "-":
        print(json.dumps(out, indent=1))
    else:
        write(out)
    return 1 if out["summary"]["exceptions"] or out["summary"]["certificate_failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
