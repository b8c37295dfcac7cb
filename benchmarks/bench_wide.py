"""Benchmark over the wide stance distribution of issue 11 (:func:`poise.testing.random_wide_stance`).

    python benchmarks/bench_wide.py                 # 1000 tripods, 200 stances each of k = 4, 6, 8, 12
    python benchmarks/bench_wide.py --quick         # 60 tripods, 20 stances per k (smoke test)

Stance ``i`` of group ``g`` is drawn from ``numpy.random.default_rng([seed, g, i])`` (``--seed``,
default 11; ``g`` = 3 for the tame tripods, ``g = k`` for the k-contact stances): every figure can be
reproduced stance by stance.

Measured, in one process (wall time, ``time.perf_counter``; each stance's time is the least of
``--repeat`` runs, default 3, which removes most of the noise of a shared machine; the numeric region,
far slower, is run once per stance):

- **tripods** (tame, the analytic set): ``poise.boundary.analytic_region(c, tol=1e-7)`` with the
  compiled kernel (numba, the ``fast`` extra) and with numpy only (as under ``POISE_NUMBA=0``); the
  numeric region ``poise.region(c, method="numeric")`` at ``tol = 1e-6`` and at *equal accuracy*:
  the relative area gap the analytic region certifies between its inner and outer polygons
  (floored at ``1e-8``, the numeric certificates' rounding floor); per stance the ratio
  numeric (equal accuracy) / analytic; how often each fallback of the analytic route ran
  (:func:`poise.boundary.fallback_counts`);
- **k-contact stances** (k = 4, 6, 8, 12; tame or not): the numeric region at ``tol = 1e-6`` and
  ``1e-2``;
- **the built-in scenes** (``poise.scenes.list_scenes()``): the analytic boundary where it applies,
  the numeric region at ``1e-6`` and ``1e-2``;
- **how cost grows** (fitted exponents of ``time ~ x^p`` by least squares in log-log): analytic time
  against the number of boundary points (per stance) and against ``tol`` (medians over the first
  ``--sweep`` tripods); numeric time against ``tol`` (tripods and k = 6) and against k.

Writes ``benchmarks/results/wide.json`` (every number) and ``benchmarks/results/wide.md`` (tables).

    python benchmarks/bench_wide.py --only numeric --ks 3,4,6,8,12 --stances 200 --start both

    python benchmarks/bench_wide.py --only numeric --against /path/to/other/src

times only the numeric region (tol 1e-2 and 1e-6; ``k = 3`` are the wide tame tripods) and, with
``--start both``, each stance with the closed-form start (:mod:`poise._start`) and with the fixed
directions, one after the other (which goes first alternates), so both see the same load; it prints medians, p90, p99, max and the ratio
of the medians (closed-form / fixed). ``--start fixed`` or ``closed-form`` times one of them.
``--against SRC`` times this checkout against another source tree instead (two worker processes
asked the same stance one after the other: before / after a change, under the same load).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
import warnings
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import poise  # noqa: E402
from poise.boundary import _kernels, analytic_region, fallback_counts  # noqa: E402
from poise.testing import random_wide_stance, random_wide_tripod  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import describe, machine_speed  # noqa: E402

HERE = Path(__file__).resolve().parent
ANALYTIC_TOL = 1e-7
NUMERIC_FLOOR = 1e-8
TARGETS = {
    "analytic_numba_median_ms": 1.0,
    "analytic_numba_p99_ms": 3.0,
    "analytic_numba_max_ms": 10.0,
    "analytic_numpy_median_ms": 2.0,
    "ratio_min": 5.0,
    "ratio_median": 15.0,
}


def stats(ms) -> dict:
    """median, p90, p99, max (and n) of times [ms]."""
    a = np.asarray(ms, dtype=float)
    a = a[np.isfinite(a)]
    if len(a) == 0:
        return {"n": 0}
    return {
        "n": len(a),
        "median": float(np.median(a)),
        "p90": float(np.percentile(a, 90)),
        "p99": float(np.percentile(a, 99)),
        "max": float(a.max()),
    }


def best_of(fn, repeat: int):
    """(result, least wall time [ms] of ``repeat`` runs)."""
    best = np.inf
    out = None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best * 1e3


def fit_power(x, y) -> float | None:
    """Exponent ``p`` of ``y ~ x^p`` (least squares in log-log), or None with too few points."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    m = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if m.sum() < 3 or np.ptp(np.log(x[m])) == 0:
        return None
    return float(np.polyfit(np.log(x[m]), np.log(y[m]), 1)[0])


class numpy_only:
    """Context: the analytic route without the compiled kernel (as under ``POISE_NUMBA=0``)."""

    def __enter__(self):
        self.state = dict(_kernels._STATE)
        _kernels._STATE.update(tried=True, kernel=None)

    def __exit__(self, *exc):
        _kernels._STATE.update(self.state)


def numeric(c, tol: float):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", poise.PoiseWarning)
        return poise.region(c, method="numeric", tol=tol)


def equal_accuracy_tol(r) -> float:
    """The relative area gap an analytic region certifies, floored at the numeric route's floor;
    1e-6 where the region is empty (the gap is undefined; the numeric route proves emptiness)."""
    g = r.gap
    if not np.isfinite(g):
        return 1e-6
    return max(float(g), NUMERIC_FLOOR)


def bench_tripods(cfg, log) -> dict:
    rng_seed = cfg.seed
    cs = [random_wide_tripod(np.random.default_rng([rng_seed, 3, i])) for i in range(cfg.tripods)]
    compiled = _kernels.kernel() is not None  # load (or compile) the kernel before timing
    analytic_region(cs[0], tol=ANALYTIC_TOL)  # warm caches
    rows = []
    fallback_counts(reset=True)
    per_stance_fallbacks = []
    for i, c in enumerate(cs):
        before = fallback_counts()
        r, t_nb = best_of(lambda c=c: analytic_region(c, tol=ANALYTIC_TOL), cfg.repeat)
        after = fallback_counts()
        fb = {k: (after.get(k, 0) - before.get(k, 0)) // max(1, cfg.repeat) for k in after}
        per_stance_fallbacks.append({k: v for k, v in fb.items() if v})
        rows.append(
            {
                "i": i,
                "analytic_ms": t_nb,
                "points": int(len(r.inner)),
                "pieces": [p.type for p in r.pieces],
                "status": r.status,
                "gap": float(r.gap) if np.isfinite(r.gap) else None,
                "side_m": float(c.name.split("s=")[1].split()[0]),
                "fallbacks": per_stance_fallbacks[-1],
            }
        )
        if (i + 1) % 200 == 0:
            log(f"  tripods: analytic {i + 1}/{len(cs)}")
    counts_numba = fallback_counts(reset=True)
    with numpy_only():
        analytic_region(cs[0], tol=ANALYTIC_TOL)
        for row, c in zip(rows, cs):
            _, row["analytic_numpy_ms"] = best_of(lambda c=c: analytic_region(c, tol=ANALYTIC_TOL), cfg.repeat)
    counts_numpy = fallback_counts(reset=True)
    log("  tripods: numpy-only done")
    for row, c in zip(rows, cs):
        # (timed again right before the numeric region, so that the side-by-side ratio sees one
        # moment's load: the first pass above ran minutes earlier on a shared machine)
        r, row["analytic_adjacent_ms"] = best_of(lambda c=c: analytic_region(c, tol=ANALYTIC_TOL), cfg.repeat)
        tol_eq = equal_accuracy_tol(r)
        rn, row["numeric_eq_ms"] = best_of(lambda c=c, t=tol_eq: numeric(c, t), 1)
        row["ratio_adjacent"] = row["numeric_eq_ms"] / row["analytic_adjacent_ms"]
        row["numeric_eq_tol"] = tol_eq
        row["numeric_eq_gap"] = float(rn.gap) if np.isfinite(rn.gap) else None
        row["numeric_eq_solves"] = int(rn.n_solves)
        _, row["numeric_1e-6_ms"] = best_of(lambda c=c: numeric(c, 1e-6), 1)
        row["ratio"] = row["numeric_eq_ms"] / row["analytic_ms"]
        # the analytic answer lies between the numeric inner and outer polygons (a check, not a timing)
        if r.status == "ok" and rn.status == "ok":
            from poise import _polygon

            out = _polygon.distance_to_polygon(r.inner, rn.outer)
            row["analytic_outside_numeric_outer_m"] = float(np.max(out)) if len(out) else 0.0
        if (row["i"] + 1) % 200 == 0:
            log(f"  tripods: numeric {row['i'] + 1}/{len(cs)}")
    ratio = np.array([r_["ratio"] for r_ in rows])
    ratio_adj = np.array([r_["ratio_adjacent"] for r_ in rows])
    stances_with = {}
    for fb in per_stance_fallbacks:
        for k in fb:
            stances_with[k] = stances_with.get(k, 0) + 1
    slow = sorted(rows, key=lambda r_: -r_["analytic_ms"])[:10]
    return {
        "n": len(rows),
        "compiled_kernel": compiled,
        "analytic_numba_ms": stats([r_["analytic_ms"] for r_ in rows]) if compiled else None,
        "analytic_numpy_ms": stats([r_["analytic_numpy_ms"] for r_ in rows]),
        "numeric_equal_accuracy_ms": stats([r_["numeric_eq_ms"] for r_ in rows]),
        "numeric_1e-6_ms": stats([r_["numeric_1e-6_ms"] for r_ in rows]),
        "ratio_numeric_eq_over_analytic": {"median": float(np.median(ratio)), "min": float(ratio.min())},
        "ratio_side_by_side": {"median": float(np.median(ratio_adj)), "min": float(ratio_adj.min()),
                               "worst": sorted(((float(v), int(i)) for i, v in enumerate(ratio_adj)))[:5]},
        "boundary_points": stats([r_["points"] for r_ in rows]),
        "fallback_runs_numba": counts_numba,
        "fallback_runs_numpy": counts_numpy,
        "stances_with_fallback_numba": stances_with,
        "slowest": slow,
        "exponent_time_vs_points": fit_power([r_["points"] for r_ in rows], [r_["analytic_ms"] for r_ in rows]),
        "max_analytic_outside_numeric_outer_m": max(
            (r_.get("analytic_outside_numeric_outer_m", 0.0) for r_ in rows), default=0.0
        ),
        "rows": rows,
    }


def bench_stances(cfg, log) -> dict:
    out = {}
    for k in cfg.ks:
        cs = [random_wide_stance(np.random.default_rng([cfg.seed, k, i]), k) for i in range(cfg.stances)]
        numeric(cs[0], 1e-6)
        t6, t2 = [], []
        for c in cs:
            t6.append(best_of(lambda c=c: numeric(c, 1e-6), 1)[1])
            t2.append(best_of(lambda c=c: numeric(c, 1e-2), 1)[1])
        out[str(k)] = {"n": len(cs), "numeric_1e-6_ms": stats(t6), "numeric_1e-2_ms": stats(t2)}
        log(f"  k = {k}: numeric 1e-6 median {np.median(t6):.1f} ms, 1e-2 median {np.median(t2):.1f} ms")
    ks = [int(k) for k in out]
    out["exponent_numeric_1e-6_vs_k"] = fit_power(ks, [out[str(k)]["numeric_1e-6_ms"]["median"] for k in ks])
    out["exponent_numeric_1e-2_vs_k"] = fit_power(ks, [out[str(k)]["numeric_1e-2_ms"]["median"] for k in ks])
    return out


def bench_numeric(cfg, log) -> dict:
    """Numeric region only, at tol 1e-2 and 1e-6, per k (3: the wide tame tripods), with the
    closed-form start and / or the fixed one (``--start``), timed alternately per stance."""
    from poise import projection

    starts = {"both": ("closed-form", "fixed"), "closed-form": ("closed-form",), "fixed": ("fixed",)}[cfg.start]
    out = {}
    for k in cfg.ks:
        if k == 3:
            cs = [random_wide_tripod(np.random.default_rng([cfg.seed, 3, i])) for i in range(cfg.stances)]
        else:
            cs = [random_wide_stance(np.random.default_rng([cfg.seed, k, i]), k) for i in range(cfg.stances)]
        numeric(cs[0], 1e-2)
        row: dict = {"n": len(cs)}
        for tol in (1e-2, 1e-6):
            times = {s_: [] for s_ in starts}
            solves = {s_: [] for s_ in starts}
            for i, c in enumerate(cs):
                # alternate which start goes first: the first run of a stance also fills the
                # Contacts' cached properties
                for s_ in starts if i % 2 == 0 else starts[::-1]:
                    projection._USE_CLOSED_FORM_START = s_ == "closed-form"
                    r, t = best_of(lambda c=c, tol=tol: numeric(c, tol), 1)
                    times[s_].append(t)
                    solves[s_].append(r.n_solves)
            projection._USE_CLOSED_FORM_START = True
            for s_ in starts:
                row[f"{s_}_{tol:g}_ms"] = stats(times[s_])
                row[f"{s_}_{tol:g}_solves_median"] = float(np.median(solves[s_]))
            if len(starts) == 2:
                row[f"ratio_{tol:g}_median"] = row[f"closed-form_{tol:g}_ms"]["median"] / row[f"fixed_{tol:g}_ms"]["median"]
            msg = ", ".join(f"{s_} {np.median(times[s_]):.2f} ms ({np.median(solves[s_]):.0f} solves)" for s_ in starts)
            log(f"  k = {k}, tol {tol:g}: {msg}")
        out[str(k)] = row
    return out


_WORKER = """
import sys, time, warnings
import numpy as np
import poise
from poise.testing import random_wide_stance, random_wide_tripod
warnings.simplefilter("ignore")
if "load-kernels" in sys.argv[1:]:
    poise.load_kernels()  # (--load-kernels: compiled from the first stance, as a long-running process)
clock = time.process_time if "cpu-time" in sys.argv[1:] else time.perf_counter
for line in sys.stdin:
    seed, k, i, tol = line.split()
    seed, k, i, tol = int(seed), int(k), int(i), float(tol)
    rng = np.random.default_rng([seed, k, i])
    c = random_wide_tripod(rng) if k == 3 else random_wide_stance(rng, k)
    t0 = clock()
    r = poise.region(c, method="numeric", tol=tol)
    print((clock() - t0) * 1e3, r.n_solves, flush=True)
"""


def bench_against(cfg, log) -> dict:
    """Numeric region of this checkout against another source tree (``--against SRC``, e.g. an
    older commit's ``src``): two worker processes, one per tree, asked the same stance one after
    the other (which goes first alternates), so both see the same load. Per k and tol: medians,
    p90, p99, max of each, and the ratio of the medians (this / other)."""
    import subprocess

    trees = {"this": str(HERE.parent / "src"), "other": cfg.against}
    workers = {}
    for name, src in trees.items():
        env = dict(os.environ, PYTHONPATH=src)
        warm = (["load-kernels"] if getattr(cfg, "load_kernels", False) else []) + (
            ["cpu-time"] if getattr(cfg, "cpu_time", False) else [])
        workers[name] = subprocess.Popen([sys.executable, "-c", _WORKER, *warm], stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, text=True, env=env)

    def ask(name, k, i, tol):
        w = workers[name]
        w.stdin.write(f"{cfg.seed} {k} {i} {tol!r}\n")
        w.stdin.flush()
        t, n = w.stdout.readline().split()
        return float(t), int(n)

    out = {}
    try:
        for k in cfg.ks:
            row: dict = {"n": cfg.stances}
            for tol in (1e-2, 1e-6):
                for name in workers:
                    ask(name, k, 0, tol)  # imports and first-call costs
                times = {n_: [] for n_ in workers}
                solves = {n_: [] for n_ in workers}
                for i in range(cfg.stances):
                    best = {n_: np.inf for n_ in workers}
                    count = {}
                    for rep in range(max(1, cfg.ab_repeat)):
                        # (--ab-repeat: each tree asked the stance that many times, in turns, the
                        # least time kept: the noise of a shared machine mostly adds time)
                        for name in list(workers) if (i + rep) % 2 == 0 else list(workers)[::-1]:
                            t, count[name] = ask(name, k, i, tol)
                            best[name] = min(best[name], t)
                    for name in workers:
                        times[name].append(best[name])
                        solves[name].append(count[name])
                for name in workers:
                    row[f"{name}_{tol:g}_ms"] = stats(times[name])
                    row[f"{name}_{tol:g}_solves_median"] = float(np.median(solves[name]))
                row[f"ratio_{tol:g}_median"] = row[f"this_{tol:g}_ms"]["median"] / row[f"other_{tol:g}_ms"]["median"]
                log(f"  k = {k}, tol {tol:g}: this {np.median(times['this']):.2f} ms, other "
                    f"{np.median(times['other']):.2f} ms, ratio {row[f'ratio_{tol:g}_median']:.2f}")
            out[str(k)] = row
    finally:
        for w in workers.values():
            w.stdin.close()
            w.wait()
    return out


def numeric_markdown(res) -> str:
    lines = [
        "# Numeric region: closed-form start vs fixed directions (or this tree vs --against)",
        "",
        f"`{res['command']}` ({res['cpu_count']} cores, load {res['load_average']}); "
        + ("single runs" if res.get("ab_repeat", 1) <= 1 else f"least of {res['ab_repeat']} runs")
        + ", alternated per stance.",
        "",
        _speed_line(res),
        "",
        "| k | tol | start | median ms | p90 | p99 | max | median solves | ratio of medians |",
        "| ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for k, row in res["numeric"].items():
        for tol in (1e-2, 1e-6):
            for s_ in ("closed-form", "fixed", "this", "other"):
                st = row.get(f"{s_}_{tol:g}_ms")
                if not st:
                    continue
                ratio = row.get(f"ratio_{tol:g}_median")
                lines.append(
                    f"| {k} | {tol:g} | {s_} | {_f(st['median'])} | {_f(st['p90'])} | {_f(st['p99'])} | {_f(st['max'])} "
                    f"| {row[f'{s_}_{tol:g}_solves_median']:.0f} | {_f(ratio) if ratio is not None and s_ in ('closed-form', 'this') else ''} |"
                )
    return "\n".join(lines) + "\n"


def bench_scenes(cfg) -> dict:
    out = {}
    for name in poise.scenes.list_scenes():
        c = poise.scene(name)
        row = {"k": c.k, "tame": bool(c.is_tame)}
        if c.k == 3 and c.is_tame:
            analytic_region(c, tol=ANALYTIC_TOL)
            t = [best_of(lambda c=c: analytic_region(c, tol=ANALYTIC_TOL), 1)[1] for _ in range(cfg.scene_repeat)]
            row["analytic_numba_ms"] = stats(t)
            with numpy_only():
                t = [best_of(lambda c=c: analytic_region(c, tol=ANALYTIC_TOL), 1)[1] for _ in range(cfg.scene_repeat)]
            row["analytic_numpy_ms"] = stats(t)
        for tol in (1e-6, 1e-2):
            numeric(c, tol)
            t = [best_of(lambda c=c, tol=tol: numeric(c, tol), 1)[1] for _ in range(max(3, cfg.scene_repeat // 10))]
            row[f"numeric_{tol:g}_ms"] = stats(t)
        out[name] = row
    return out


def bench_growth(cfg, log) -> dict:
    n = min(cfg.sweep, cfg.tripods)
    cs = [random_wide_tripod(np.random.default_rng([cfg.seed, 3, i])) for i in range(n)]
    a_tols = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
    analytic = {}
    for tol in a_tols:
        t = [best_of(lambda c=c, tol=tol: analytic_region(c, tol=tol), cfg.repeat)[1] for c in cs]
        pts = [len(analytic_region(c, tol=tol).inner) for c in cs]
        analytic[f"{tol:g}"] = {"median_ms": float(np.median(t)), "median_points": float(np.median(pts))}
    n_tols = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6)  # (1e-7 on k = 6 took minutes per stance on a loaded machine)
    num3, num6 = {}, {}
    c6 = [random_wide_stance(np.random.default_rng([cfg.seed, 6, i]), 6) for i in range(n)]
    for tol in n_tols:
        num3[f"{tol:g}"] = {"median_ms": float(np.median([best_of(lambda c=c, tol=tol: numeric(c, tol), 1)[1] for c in cs]))}
        num6[f"{tol:g}"] = {"median_ms": float(np.median([best_of(lambda c=c, tol=tol: numeric(c, tol), 1)[1] for c in c6]))}
    log("  growth sweeps done")
    inv = lambda ts: [1.0 / float(t) for t in ts]  # noqa: E731
    return {
        "stances": n,
        "analytic_vs_tol": analytic,
        "exponent_analytic_vs_1_over_tol": fit_power(inv(a_tols), [analytic[f"{t:g}"]["median_ms"] for t in a_tols]),
        "exponent_points_vs_1_over_tol": fit_power(
            inv(a_tols), [analytic[f"{t:g}"]["median_points"] for t in a_tols]
        ),
        "numeric_tripods_vs_tol": num3,
        "exponent_numeric_tripods_vs_1_over_tol": fit_power(inv(n_tols), [num3[f"{t:g}"]["median_ms"] for t in n_tols]),
        "numeric_k6_vs_tol": num6,
        "exponent_numeric_k6_vs_1_over_tol": fit_power(inv(n_tols), [num6[f"{t:g}"]["median_ms"] for t in n_tols]),
    }


def _f(v, nd=2):
    return "" if v is None else f"{v:.{nd}f}"


def _side_by_side(tr) -> str:
    """The per-stance ratio with the analytic region timed again right before the numeric one."""
    sb = tr.get("ratio_side_by_side")
    if not sb:
        return ""
    worst = ", ".join(f"#{i} {v:.2f}" for v, i in sb["worst"])
    return (f"; timed side by side (the analytic region's least of the same runs right before the numeric"
            f" region, one moment's load): median {sb['median']:.1f}, minimum {sb['min']:.2f} (worst: {worst})")


def _speed_line(res) -> str:
    """The machine's speed at the start and the end of the run (``benchmarks/machine.py``)."""
    if "machine_speed" not in res:
        return ""
    line = describe(res["machine_speed"])
    end = res.get("machine_speed_end")
    if end:
        line += (f" At the end: {end['python_loop_ns']:.0f} ns, {end['numpy_call_ns']:.0f} ns"
                 + (f", {end['clarabel_solve_ms']:.3f} ms." if end.get("clarabel_solve_ms") is not None else "."))
    return line


def markdown(res) -> str:
    tr = res["tripods"]
    lines = [
        "# Wide distribution benchmark (issue 11)",
        "",
        f"`{res['command']}` on {res['machine']} ({res['cpu_count']} cores, load {res['load_average']}),"
        f" numba {res['numba']}; each analytic time is the least of {res['repeat']} runs, numeric ones single runs.",
        "",
        _speed_line(res),
        "",
        f"## {tr['n']} wide tame tripods",
        "",
        "| route | median ms | p90 ms | p99 ms | max ms | target |",
        "| --- | ---: | ---: | ---: | ---: | --- |",
    ]

    def row(label, s, target=""):
        if not s or not s.get("n"):
            return
        lines.append(
            f"| {label} | {_f(s['median'])} | {_f(s['p90'])} | {_f(s['p99'])} | {_f(s['max'])} | {target} |"
        )

    if tr["analytic_numba_ms"]:
        row("analytic, tol 1e-7, numba", tr["analytic_numba_ms"], "median <= 1, p99 <= 3, max <= 10")
    row("analytic, tol 1e-7, numpy only", tr["analytic_numpy_ms"], "median <= 2")
    row("numeric, equal accuracy", tr["numeric_equal_accuracy_ms"])
    row("numeric, tol 1e-6", tr["numeric_1e-6_ms"])
    rt = tr["ratio_numeric_eq_over_analytic"]
    lines += [
        "",
        f"Per stance, numeric (equal accuracy) / analytic: median {rt['median']:.1f}, minimum {rt['min']:.2f}"
        f" (targets 15 and 5)" + _side_by_side(tr) + f". Boundary points: median {tr['boundary_points']['median']:.0f},"
        f" max {tr['boundary_points']['max']:.0f}; time ~ points^{_f(tr['exponent_time_vs_points'])}.",
        "",
        "Fallback runs (numba route; stances where it ran): "
        + (
            ", ".join(
                f"{k} {v} ({tr['stances_with_fallback_numba'].get(k, 0)})"
                for k, v in sorted(tr["fallback_runs_numba"].items())
            )
            or "none"
        )
        + ". Numpy route: "
        + (", ".join(f"{k} {v}" for k, v in sorted(tr["fallback_runs_numpy"].items())) or "none")
        + f" (counts over {tr['n']} stances x {res['repeat']} runs).",
        "",
        "## k-contact stances, numeric region",
        "",
        "| k | n | tol 1e-6 median | p90 | p99 | max | tol 1e-2 median | p90 | p99 | max |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    st = res["stances"]
    for k in res["ks"]:
        a, b = st[str(k)]["numeric_1e-6_ms"], st[str(k)]["numeric_1e-2_ms"]
        lines.append(
            f"| {k} | {a['n']} | {_f(a['median'])} | {_f(a['p90'])} | {_f(a['p99'])} | {_f(a['max'])} "
            f"| {_f(b['median'])} | {_f(b['p90'])} | {_f(b['p99'])} | {_f(b['max'])} |"
        )
    lines += [
        "",
        f"Median time ~ k^{_f(st['exponent_numeric_1e-6_vs_k'])} at tol 1e-6, ~ k^{_f(st['exponent_numeric_1e-2_vs_k'])}"
        " at 1e-2.",
        "",
        "## Built-in scenes (median ms)",
        "",
        "| scene | k | analytic numba | analytic numpy | numeric 1e-6 | numeric 1e-2 |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name, r in res["scenes"].items():
        g = lambda key, r=r: _f(r[key]["median"], 3) if key in r else ""  # noqa: E731
        lines.append(
            f"| {name} | {r['k']} | {g('analytic_numba_ms')} | {g('analytic_numpy_ms')} "
            f"| {g('numeric_1e-06_ms')} | {g('numeric_0.01_ms')} |"
        )
    gr = res.get("growth")
    if gr:
        lines += [
            "",
            f"## How cost grows (medians over {gr['stances']} tripods / k = 6 stances)",
            "",
            "| tol | analytic ms | analytic points |",
            "| ---: | ---: | ---: |",
        ]
        for t, v in gr["analytic_vs_tol"].items():
            lines.append(f"| {t} | {_f(v['median_ms'], 3)} | {v['median_points']:.0f} |")
        lines += ["", "| tol | numeric tripods ms | numeric k = 6 ms |", "| ---: | ---: | ---: |"]
        for t in gr["numeric_tripods_vs_tol"]:
            lines.append(
                f"| {t} | {_f(gr['numeric_tripods_vs_tol'][t]['median_ms'])} | {_f(gr['numeric_k6_vs_tol'][t]['median_ms'])} |"
            )
        lines += [
            "",
            f"Fitted exponents: analytic time ~ (1/tol)^{_f(gr['exponent_analytic_vs_1_over_tol'])}, its points ~"
            f" (1/tol)^{_f(gr['exponent_points_vs_1_over_tol'])} (sqrt: the chord error decays quadratically);"
            f" numeric ~ (1/tol)^{_f(gr['exponent_numeric_tripods_vs_1_over_tol'])} (tripods),"
            f" (1/tol)^{_f(gr['exponent_numeric_k6_vs_1_over_tol'])} (k = 6); analytic time ~ points^"
            f"{_f(tr['exponent_time_vs_points'])} across stances.",
        ]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="60 tripods, 20 stances per k, short sweeps")
    ap.add_argument("--tripods", type=int, default=None, help="wide tame tripods (default 1000)")
    ap.add_argument("--stances", type=int, default=None, help="stances per k (default 200)")
    ap.add_argument("--ks", default="4,6,8,12")
    ap.add_argument("--repeat", type=int, default=3, help="runs per stance of the analytic route (least kept)")
    ap.add_argument("--scene-repeat", type=int, default=50)
    ap.add_argument("--sweep", type=int, default=None, help="stances in the tol sweeps (default 20)")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--only", default="tripods,stances,scenes,growth", help="comma-separated parts to run")
    ap.add_argument("--start", default="both", choices=("both", "closed-form", "fixed"),
                    help="numeric part only: which start(s) of the projection to time (default both)")
    ap.add_argument("--ab-repeat", type=int, default=1,
                    help="with --against: runs per stance and tree, in turns (least kept; default 1)")
    ap.add_argument("--against", default=None, metavar="SRC",
                    help="numeric part only: time this checkout against another source tree (e.g. an older commit's src)")
    ap.add_argument("--load-kernels", action="store_true",
                    help="with --against: the workers load the compiled kernels before the first stance "
                         "(without it they follow poise's lazy policy, numpy for their first 0.2 s of CPU)")
    ap.add_argument("--cpu-time", action="store_true",
                    help="with --against: time each region by the worker's CPU time (time.process_time) "
                         "instead of wall time: on a shared, loaded machine it leaves out the waits for a core")
    ap.add_argument("--out", default=None, help="JSON output (default results/wide.json, results/numeric.json for --only numeric)")
    cfg = ap.parse_args(argv)
    cfg.tripods = cfg.tripods or (60 if cfg.quick else 1000)
    cfg.stances = cfg.stances or (20 if cfg.quick else 200)
    cfg.sweep = cfg.sweep or (10 if cfg.quick else 20)
    if cfg.quick:
        cfg.scene_repeat = min(cfg.scene_repeat, 10)
    cfg.ks = [int(k) for k in cfg.ks.split(",")]
    parts = set(cfg.only.split(","))
    if cfg.out is None:
        cfg.out = str(HERE / "results" / ("numeric.json" if parts == {"numeric"} else "wide.json"))
    t_start = time.perf_counter()

    def log(msg):
        print(f"[{time.perf_counter() - t_start:7.1f} s] {msg}", flush=True)

    try:
        import numba

        nb = numba.__version__
    except ImportError:
        nb = None
    res = {
        "command": "python benchmarks/bench_wide.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": nb,
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "load_average": [round(v, 2) for v in os.getloadavg()] if hasattr(os, "getloadavg") else None,
        "seed": cfg.seed,
        "repeat": cfg.repeat,
        "ab_repeat": cfg.ab_repeat,
        "ks": cfg.ks,
        "targets": TARGETS,
        "machine_speed": machine_speed(),
    }
    if "tripods" in parts:
        log(f"tripods ({cfg.tripods})")
        res["tripods"] = bench_tripods(cfg, log)
    if "stances" in parts:
        log(f"stances ({cfg.stances} per k)")
        res["stances"] = bench_stances(cfg, log)
    if "numeric" in parts:
        log(f"numeric ({cfg.stances} per k, " + (f"against {cfg.against})" if cfg.against else f"start {cfg.start})"))
        res["numeric"] = bench_against(cfg, log) if cfg.against else bench_numeric(cfg, log)
    if "scenes" in parts:
        log("scenes")
        res["scenes"] = bench_scenes(cfg)
    if "growth" in parts:
        log(f"growth ({cfg.sweep} stances)")
        res["growth"] = bench_growth(cfg, log)
    res["machine_speed_end"] = machine_speed()
    res["wall_s"] = time.perf_counter() - t_start
    out = Path(cfg.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1))
    if {"tripods", "stances", "scenes"} <= parts:
        md = markdown(res)
        out.with_suffix(".md").write_text(md)
        print(md)
    elif "numeric" in parts:
        md = numeric_markdown(res)
        out.with_suffix(".md").write_text(md)
        print(md)
    else:
        tr = res.get("tripods")
        if tr:
            print(json.dumps({k: v for k, v in tr.items() if k not in ("rows", "slowest")}, indent=1))
    log(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
