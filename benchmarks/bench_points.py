"""Point queries: poise.equilibrium (one call, batched), equilibrium_many, required_friction.

    python benchmarks/bench_points.py            # full run (a few minutes on 2 shared cores)
    python benchmarks/bench_points.py --quick    # smoke run

Every figure is measured in this process next to its baseline, the general route (Clarabel, the
route every answer fell back to before the dedicated solver), so ratios are meaningful on a
loaded machine even when absolute times are not. Writes ``benchmarks/results/points.json`` and
prints a Markdown table (medians and p99 over repeats or stances).

Scenes:

- ``paper``: ``paper-experiment`` (the paper's Sec. 5 tripod) and ``motivational``;
- ``wide``: the wide random distribution of issue 11: mu uniform in 0.08..0.9 per contact,
  normals uniform up to 45 degrees from vertical, feet uniform in a square of side ``L`` with
  heights up to ``L / 2``, ``L`` log-uniform in 5 cm..3 m, up to 3 m from the origin,
  k = 3..12 (tripods tame; no tameness asked of k > 3). Seeded.

CoM positions are uniform in the stance's bounding box padded by 30 % (so both answers occur).

Batched figures are given screened (the default: cached Farkas certificates decide most
infeasible CoMs, :func:`poise._dual.screened_tests`) and unscreened (every CoM solved), measured
alternately in the same run on the same stances and points.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import poise
from poise.equilibrium import _general_tests
from poise.testing import random_tame_tripod

RESULTS = Path(__file__).resolve().parent / "results"


def _tilted(rng, max_tilt):
    tilt = np.arccos(rng.uniform(np.cos(max_tilt), 1.0))  # uniform on the spherical cap
    az = rng.uniform(0, 2 * np.pi)
    return np.array([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])


def wide_stance(rng, k: int) -> poise.Contacts:
    """One stance of the wide distribution (see the module notes)."""
    size = float(np.exp(rng.uniform(np.log(0.05), np.log(3.0))))
    center = rng.uniform(-3, 3, size=2) / np.sqrt(2)
    if k == 3:
        c = random_tame_tripod(rng, mu_range=(0.08, 0.9), max_tilt=np.deg2rad(45), height_spread=0.5, size=size)
        return c.transformed(translation=(center[0], center[1], 0.0))
    while True:
        xy = rng.uniform(-0.5, 0.5, size=(k, 2)) * size + center
        z = rng.uniform(0, 0.5, size=k) * size
        normals = np.array([_tilted(rng, np.deg2rad(45)) for _ in range(k)])
        mu = rng.uniform(0.08, 0.9, size=k)
        try:
            c = poise.Contacts(np.column_stack([xy, z]), normals, mu)
        except poise.InputError:
            continue
        if not c.is_collinear:
            return c


def coms_for(c, n, rng):
    lo, hi = c.points[:, :2].min(axis=0), c.points[:, :2].max(axis=0)
    pad = 0.3 * (hi - lo).max()
    return rng.uniform(lo - pad, hi + pad, size=(n, 2))


def clarabel_tests(c, pts):
    """The general route alone (Clarabel), as poise.equilibrium ran before the dedicated route."""
    n = len(pts)
    feas = np.zeros(n, dtype=bool)
    res = {key: np.full(n, np.nan) for key in ("force", "torque", "cone")}
    _general_tests(c, pts, feas, np.full((n, c.k, 3), np.nan), res, np.full(n, "", dtype=object), np.arange(n))
    return feas


def stats(times):
    t = np.asarray(times)
    return {"median": float(np.median(t)), "p99": float(np.percentile(t, 99)), "max": float(t.max()), "n": int(t.size)}


def bench_single(scenes, rng, repeats):
    """One call per CoM (a fresh point each time; the stance's rows are cached after its first call)."""
    out = {}
    for name, c in scenes:
        pts = coms_for(c, repeats, rng)
        poise.equilibrium(c, pts[0])  # warm: kernel loaded, rows cached
        t_fast, cpu_fast = [], []
        for p in pts:
            t, u = time.perf_counter(), time.process_time()
            poise.equilibrium(c, p)
            cpu_fast.append(time.process_time() - u)
            t_fast.append(time.perf_counter() - t)
        t_ref, cpu_ref = [], []
        for p in pts[: max(20, repeats // 10)]:
            t, u = time.perf_counter(), time.process_time()
            clarabel_tests(c, p[None])
            cpu_ref.append(time.process_time() - u)
            t_ref.append(time.perf_counter() - t)
        # wall time suffers from other processes on a shared machine; CPU time (process_time) less so
        out[name] = {"dual": stats(t_fast), "clarabel": stats(t_ref), "dual_cpu": stats(cpu_fast),
                     "clarabel_cpu": stats(cpu_ref)}
    return out


def bench_batched(scenes, rng, n_points, repeats):
    out = {}
    for name, c in scenes:
        pts = coms_for(c, n_points, rng)
        poise.equilibrium(c, pts[:2])
        ts, cpus, routes = [], [], None
        for _ in range(repeats):
            t, u = time.perf_counter(), time.process_time()
            r = poise.equilibrium(c, pts)
            cpus.append(time.process_time() - u)
            ts.append(time.perf_counter() - t)
            routes = r.route
        tb = []
        with _unscreened():
            for _ in range(repeats):
                t = time.perf_counter()
                poise.equilibrium(c, pts)
                tb.append(time.perf_counter() - t)
        sub = pts[: max(50, n_points // 20)]
        t = time.perf_counter()
        ref = clarabel_tests(c, sub)
        t_ref = time.perf_counter() - t
        agree = bool((r.feasible[: len(sub)] == ref).all())
        out[name] = {
            "points_per_s": float(n_points / np.median(ts)),
            "points_per_cpu_s": float(n_points / np.median(cpus)),
            "unscreened_points_per_s": float(n_points / np.median(tb)),
            "clarabel_points_per_s": float(len(sub) / t_ref),
            "fallback_fraction": float(np.mean(routes != "dual")),
            "agrees_with_clarabel": agree,
        }
    return out


def _unscreened():
    """A context in which batches are not screened by cached Farkas certificates (the baseline)."""
    import contextlib
    import importlib

    eq = importlib.import_module("poise.equilibrium")  # (the module; poise.equilibrium is the function)

    @contextlib.contextmanager
    def ctx():
        old = eq._SCREEN_MIN_BATCH
        eq._SCREEN_MIN_BATCH = np.inf
        try:
            yield
        finally:
            eq._SCREEN_MIN_BATCH = old

    return ctx()


def bench_wide_batched(rng, ks, per_k, n_points):
    """Batched points over many wide stances: points/s per stance, median and p1 (the slow tail),
    screened by cached Farkas certificates (the default) and unscreened, alternately on the same
    stance and points (the ratio is per stance: same load, same points)."""
    out = {}
    for k in ks:
        rates, base, ratio, fallback, ref_rates, inf_frac = [], [], [], [], [], []
        for j in range(per_k):
            c = wide_stance(rng, k)
            pts = coms_for(c, n_points, rng)
            poise.equilibrium(c, pts[:1])
            ts, tb = [], []
            for _ in range(3):
                t = time.perf_counter()
                r = poise.equilibrium(c, pts)
                ts.append(time.perf_counter() - t)
                with _unscreened():
                    t = time.perf_counter()
                    r0 = poise.equilibrium(c, pts)
                    tb.append(time.perf_counter() - t)
            assert (r.feasible == r0.feasible).all(), "the screen changed an answer"
            rates.append(n_points / np.median(ts))
            base.append(n_points / np.median(tb))
            ratio.append(np.median(tb) / np.median(ts))
            fallback.append(float(np.mean(r.route != "dual")))
            inf_frac.append(float(np.mean(~r.feasible)))
            if j < 3:
                t = time.perf_counter()
                ref = clarabel_tests(c, pts[:30])
                ref_rates.append(30 / (time.perf_counter() - t))
                assert (ref == r.feasible[:30]).all(), "the dedicated route disagrees with Clarabel"
        rates, base, ratio = np.array(rates), np.array(base), np.array(ratio)
        out[f"k={k}"] = {"points_per_s_median": float(np.median(rates)), "points_per_s_p1": float(np.percentile(rates, 1)),
                         "unscreened_points_per_s_median": float(np.median(base)),
                         "unscreened_points_per_s_p1": float(np.percentile(base, 1)),
                         "screen_speedup_median": float(np.median(ratio)), "screen_speedup_p1": float(np.percentile(ratio, 1)),
                         "infeasible_fraction_mean": float(np.mean(inf_frac)),
                         "fallback_fraction_mean": float(np.mean(fallback)),
                         "clarabel_points_per_s_median": float(np.median(ref_rates))}
    return out


def bench_many(rng, n, repeats):
    out = {}
    for label, ks in (("tripods", [3]), ("k=3..12", list(range(3, 13)))):
        stances = [wide_stance(rng, int(rng.choice(ks))) for _ in range(min(n, 2000))]
        stances = [stances[i] for i in rng.integers(0, len(stances), n)]
        coms = np.array([coms_for(c, 1, rng)[0] for c in stances])
        poise.equilibrium_many(stances[:10], coms[:10])
        ts, cpus = [], []
        for _ in range(repeats):
            t, u = time.perf_counter(), time.process_time()
            r = poise.equilibrium_many(stances, coms)
            cpus.append(time.process_time() - u)
            ts.append(time.perf_counter() - t)
        m = min(200, n)
        t = time.perf_counter()
        ref = np.array([clarabel_tests(c, p[None])[0] for c, p in zip(stances[:m], coms[:m])])
        t_ref = time.perf_counter() - t
        out[label] = {"stances_per_s": float(n / np.median(ts)), "stances_per_cpu_s": float(n / np.median(cpus)), "clarabel_stances_per_s": float(m / t_ref),
                      "fallback_fraction": float(np.mean(r.route != "dual")),
                      "agrees_with_clarabel": bool((ref == r.feasible[:m]).all()), "n": n}
    return out


def bench_friction(scenes, rng, n_points):
    out = {}
    for name, c in scenes:
        lo, hi = c.support_polygon.min(axis=0), c.support_polygon.max(axis=0)
        pts = rng.uniform(lo, hi, size=(n_points, 2))
        poise.required_friction(c, pts[:1])
        res = {}
        for rtol in (1e-3, 1e-6, 1e-10):
            t = time.perf_counter()
            lo_, hi_ = poise.required_friction(c, pts, rtol=rtol, bounds=True)
            dt = time.perf_counter() - t
            fin = np.isfinite(hi_) & (hi_ > 0)
            width = (hi_[fin] - lo_[fin]) / hi_[fin]
            res[f"rtol={rtol:g}"] = {"points_per_s": float(n_points / dt),
                                     "bracket_rel_width_median": float(np.median(width)) if fin.any() else None,
                                     "bracket_rel_width_max": float(width.max()) if fin.any() else None}
        # the baseline: bisection on Clarabel point tests (40 geometric halvings of [1e-4, 64])
        m = min(5, n_points)
        t = time.perf_counter()
        for p in pts[:m]:
            a, b = 1e-4, 64.0
            for _ in range(40):
                mid = np.sqrt(a * b)
                try:
                    ok = clarabel_tests(c.with_mu(c.mu * mid), p[None])[0]
                except poise.SolverError:
                    break
                a, b = (a, mid) if ok else (mid, b)
        res["clarabel_bisection_points_per_s"] = float(m / (time.perf_counter() - t))
        out[name] = res
    return out


def report(results):
    """The results as Markdown tables (what ``main`` prints and writes to ``results/points.md``)."""
    out = []
    out.append("| query | scene | poise | Clarabel route | ratio |\n|---|---|---:|---:|---:|")
    for name, r in results["single"].items():
        d, c = r["dual_cpu"], r["clarabel_cpu"]
        out.append(f"| one call, CPU time, median (p99) | {name} | {d['median'] * 1e6:.0f} us ({d['p99'] * 1e6:.0f}) | "
              f"{c['median'] * 1e6:.0f} us ({c['p99'] * 1e6:.0f}) | {c['median'] / d['median']:.1f}x |")
    for name, r in results["single"].items():
        d, c = r["dual"], r["clarabel"]
        out.append(f"| one call, wall time, median (p99) | {name} | {d['median'] * 1e6:.0f} us ({d['p99'] * 1e6:.0f}) | "
              f"{c['median'] * 1e6:.0f} us ({c['p99'] * 1e6:.0f}) | {c['median'] / d['median']:.1f}x |")
    for name, r in results["batched"].items():
        out.append(f"| batched points/s (per CPU s) | {name} | {r['points_per_s']:.0f} ({r['points_per_cpu_s']:.0f}), "
              f"unscreened {r['unscreened_points_per_s']:.0f}, fallback {r['fallback_fraction']:.2%} | "
              f"{r['clarabel_points_per_s']:.0f} | {r['points_per_s'] / r['clarabel_points_per_s']:.0f}x |")
    for name, r in results["wide_batched"].items():
        out.append(f"| batched points/s, median (p1) over stances | wide {name} | {r['points_per_s_median']:.0f} "
              f"({r['points_per_s_p1']:.0f}), fallback {r['fallback_fraction_mean']:.2%} | "
              f"{r['clarabel_points_per_s_median']:.0f} | {r['points_per_s_median'] / r['clarabel_points_per_s_median']:.0f}x |")
    out.append("\n| wide stances, batched | points/s screened, median (p1) | unscreened, median (p1) | "
          "speed-up per stance, median (p1) | infeasible |\n|---|---:|---:|---:|---:|")
    for name, r in results["wide_batched"].items():
        out.append(f"| {name} | {r['points_per_s_median']:.0f} ({r['points_per_s_p1']:.0f}) | "
              f"{r['unscreened_points_per_s_median']:.0f} ({r['unscreened_points_per_s_p1']:.0f}) | "
              f"{r['screen_speedup_median']:.2f}x ({r['screen_speedup_p1']:.2f}x) | {r['infeasible_fraction_mean']:.0%} |")
    for name, r in results["many"].items():
        out.append(f"| equilibrium_many stances/s (per CPU s) | wide {name} | {r['stances_per_s']:.0f} "
              f"({r['stances_per_cpu_s']:.0f}), fallback {r['fallback_fraction']:.2%} | "
              f"{r['clarabel_stances_per_s']:.0f} | {r['stances_per_s'] / r['clarabel_stances_per_s']:.0f}x |")
    for name, r in results["required_friction"].items():
        for key, v in r.items():
            if key.startswith("rtol"):
                out.append(f"| required_friction points/s, {key} | {name} | {v['points_per_s']:.0f} "
                      f"(bracket max {v['bracket_rel_width_max']:.1e}) | {r['clarabel_bisection_points_per_s']:.1f} | "
                      f"{v['points_per_s'] / r['clarabel_bisection_points_per_s']:.0f}x |")
    out.append(f"\ntotal {results['total_s']:.0f} s")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    q = args.quick
    rng = np.random.default_rng(20261217)
    paper = [("paper-experiment", poise.scene("paper-experiment")), ("motivational", poise.scene("motivational"))]
    wide = [(f"wide k={k}", wide_stance(rng, k)) for k in (3, 6, 12)]
    t0 = time.perf_counter()
    results = {
        "single": bench_single(paper + wide, rng, 200 if q else 2000),
        "batched": bench_batched(paper + wide, rng, 2000 if q else 20000, 3 if q else 5),
        "wide_batched": bench_wide_batched(rng, range(3, 13), 5 if q else 40, 500 if q else 2000),
        "many": bench_many(rng, 5000 if q else 50000, 2 if q else 3),
        "required_friction": bench_friction(paper + wide[:1], rng, 100 if q else 1000),
    }
    results["total_s"] = time.perf_counter() - t0
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / ("points-quick.json" if q else "points.json")).write_text(json.dumps(results, indent=1))
    text = report(results)
    print(text)
    if not q:
        (RESULTS / "points.md").write_text(
            f"# Point queries: `python benchmarks/bench_points.py` ({time.strftime('%d %b %Y %H:%M UTC', time.gmtime())}, "
            f"{results['total_s']:.0f} s)\n\n" + text + "\n")


if __name__ == "__main__":
    main()
