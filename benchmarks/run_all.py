"""Run every benchmark of poise against its peers, in one process, and write the results.

    python benchmarks/run_all.py            # full run (about 32 min on 2 quiet cores)
    python benchmarks/run_all.py --quick    # smoke test: a few scenes, few repeats (about 1 min)
    python benchmarks/run_all.py --references refs.pkl   # keep the tol 1e-8 references in refs.pkl,
                                                         # reuse them next time (then about 12 min)

Writes ``benchmarks/results/results.md`` (tables), ``results.json`` (every number) and
``accuracy_vs_time.png``. Peers come from the ``bench`` extra (``bash benchmarks/setup.sh``);
a peer that is not installed is skipped and the skip is reported.

What is measured (see ``benchmarks/README.md`` for the definitions):

- wall time per region: median of repeated runs in this process (``time.perf_counter``);
- area error ``(area(P) - area(R)) / area(R)`` and Hausdorff distance between a method's polygon
  ``P`` and poise's certified exact region ``R`` (numeric, ``tol = 1e-8``; its own inner/outer
  Hausdorff gap is reported and is far below every error compared against it);
- ``outside``: the largest distance of a method's vertices outside ``R``'s *outer* polygon (a
  positive value means the method claims infeasible CoM positions are feasible);
- number of solves (conic or linear programs; hpp's polytope projection is one cddlib call);
- point tests per second; scaling with tolerance and with k; memory for 10,000 arrangements.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import time
import traceback
import tracemalloc
from pathlib import Path

# "One core": keep numpy's BLAS and OpenMP users single-threaded (the machine is shared, and the
# point-test target is per core). Must happen before numpy is imported.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import peers  # noqa: E402
import scenes as S  # noqa: E402

import poise  # noqa: E402

REF_TOL = 1e-8
#: poise numeric is run at each of these; the decades 1e-2 .. 1e-8 give the scaling fit, the looser
#: and half-decade ones let "equal accuracy" match a peer's error without favouring poise.
TOL_SWEEP = (1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)
SCALING_TOLS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)
SIDES = (4, 8, 16, 32, 64)
#: poise analytic (tame tripods) is also swept over its curve tolerance: the accuracy-time plot then
#: shows poise's fastest route at every accuracy level (issue 11), not only the numeric one.
ANALYTIC_TOLS = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-7)


def hpp_sides(k: int):
    """hpp's cddlib projection grows fast with generators and contacts: cap m so a region stays ~1 s."""
    if k <= 3:
        return SIDES
    if k <= 6:
        return (4, 8, 16, 32)
    return (4, 8, 16)


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


WALL = {}  # total wall time per label, for the log (where does a slow scene spend its time?)


def measure(fn, repeats: int, label: str = ""):
    """Median wall time [s] of ``repeats`` runs of ``fn()`` (fewer for slow ones) and the last result."""
    t_enter = time.perf_counter()
    try:
        return _measure(fn, repeats)
    finally:
        WALL[label] = WALL.get(label, 0.0) + time.perf_counter() - t_enter


def _measure(fn, repeats: int):
    t0 = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t0
    times = [first]
    n = 1 if first > 1.0 else (min(repeats, 3) if first > 0.2 else repeats)
    for _ in range(n - 1):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out, len(times)


# ---------------------------------------------------------------------------------------------------
# availability of optional pieces
# ---------------------------------------------------------------------------------------------------


def availability():
    av = {}
    try:
        import pypoman

        av["pypoman"] = getattr(pypoman, "__version__", "?")
    except Exception as exc:
        av["pypoman"] = None
        av["pypoman_error"] = repr(exc)
    try:
        hpp = peers.import_hpp()
        from importlib.metadata import version

        av["hpp"] = version("hpp-centroidal-dynamics")
        del hpp
    except Exception as exc:
        av["hpp"] = None
        av["hpp_error"] = repr(exc)
    try:
        import cvxpy

        av["cvxpy"] = cvxpy.__version__
    except Exception as exc:
        av["cvxpy"] = None
        av["cvxpy_error"] = repr(exc)
    # the analytic boundary (issue 3): present when poise.region(..., method="analytic") works
    try:
        c = S.handmade_paper_tripod()
        r = poise.region(c, method="analytic")
        av["analytic"] = r.status == "bounded" and len(r.inner) >= 3
    except Exception as exc:
        av["analytic"] = False
        av["analytic_error"] = f"{type(exc).__name__}: {exc}"
    return av


# ---------------------------------------------------------------------------------------------------
# per-scene comparison
# ---------------------------------------------------------------------------------------------------


def compare(P, ref, t, n_solves, reps, extra=None):
    """Metrics of a polygon ``P`` against the reference region."""
    A = ref.area
    row = {
        "time": t,
        "reps": reps,
        "n_solves": n_solves,
        "n_vertices": int(len(P)),
    }
    if len(P) >= 3:
        a = peers.polygon_area(P)
        row["area"] = a
        row["area_err"] = (a - A) / A
        row["hausdorff"] = peers.hausdorff(P, ref.inner)
        row["outside"] = float(peers.dist_to_polygon(ref.outer, P).max())
    else:
        row.update(area=0.0, area_err=-1.0, hausdorff=float("nan"), outside=float("nan"))
    if extra:
        row.update(extra)
    return row


#: ``--references FILE``: reference regions kept from an earlier run (see :func:`reference_region`).
REFERENCES: dict = {}


def _reference_key(c) -> str:
    """What a reference depends on: the stance's arrays, bit for bit, and ``REF_TOL``."""
    import hashlib

    h = hashlib.sha256(repr(REF_TOL).encode())
    for a in (c.points, c.normals, c.mu):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return h.hexdigest()


def load_references(path: Path) -> None:
    """Read the references an earlier run kept in ``path`` (nothing if it does not exist yet)."""
    import pickle

    if path.is_file():
        with path.open("rb") as fh:
            REFERENCES.update(pickle.load(fh))
        log(f"{len(REFERENCES)} reference regions read from {path}")


def save_references(path: Path) -> None:
    """Keep every reference of this run in ``path`` (written to a temporary file, then renamed)."""
    import pickle

    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as fh:
        pickle.dump(REFERENCES, fh, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, path)


def reference_region(c):
    """poise's certified exact region at ``REF_TOL``; if that run does not converge (solve limit), the
    tightest converged of 1e-7, 1e-6 (reported per scene: a finding for the core, not hidden).

    With ``--references FILE`` a stance whose reference an earlier run kept (same arrays, same
    ``REF_TOL``) reuses it, with that run's time: a certified region at 1e-8 is the same region to
    1e-8 whatever version of poise computed it, and the references are most of a full run's time.
    Returns ``(region, tol, notes, seconds or None)``; ``None`` when computed here."""
    key = _reference_key(c)
    if key in REFERENCES:
        r, tol, notes, seconds = REFERENCES[key]
        if not (np.array_equal(r.contacts.points, c.points) and np.array_equal(r.contacts.normals, c.normals)
                and np.array_equal(r.contacts.mu, c.mu)):  # pragma: no cover (a hash collision)
            raise RuntimeError("a kept reference belongs to another stance")
        return r, tol, notes + ["reference reused from --references"], seconds
    t0 = time.perf_counter()
    r, tol, notes = _compute_reference(c)
    REFERENCES[key] = (r, tol, notes, time.perf_counter() - t0)
    return r, tol, notes, None


def _compute_reference(c):
    import warnings

    notes = []
    best = None
    for tol in (REF_TOL, 1e-7, 1e-6):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = poise.region(c, tol=tol, method="numeric")
        if r.status != "bounded" or r.converged:
            return r, tol, notes
        notes.append(f"tol={tol:g} did not converge (gap {r.gap:.2e}, {r.n_solves} solves)")
        if best is None or r.gap < best[0].gap:
            best = (r, tol)
    return best[0], best[1], notes


def run_scene(sc, cfg, av):
    c = sc.contacts
    out = {
        "name": sc.name,
        "group": sc.group,
        "note": sc.note,
        "k": c.k,
        "tame": c.is_tame,
        "quasi_flat": [bool(q) for q in c.quasi_flat],
        "mu": [float(m) for m in c.mu],
        "extent": S.extent(c),
        "methods": {},
        "errors": {},
    }
    t0 = time.perf_counter()
    ref, ref_tol, ref_notes, kept_seconds = reference_region(c)
    out["ref"] = {
        "status": ref.status,
        "area": ref.area,
        "gap": ref.gap,
        "hausdorff": ref.hausdorff,
        "n_solves": ref.n_solves,
        "converged": bool(ref.converged),
        "time": time.perf_counter() - t0 if kept_seconds is None else kept_seconds,
        "reused": kept_seconds is not None,
        "tol": ref_tol,
        "notes": ref_notes,
        "support_polygon_area": peers.polygon_area(c.support_polygon),
    }
    M = out["methods"]
    if ref.status != "bounded":
        # What do the peers make of an unbounded (or empty/degenerate) region? Run each once.
        if ref.status == "unbounded" and av.get("pypoman"):
            try:
                pp = peers.PypomanBretl(16)
                P = pp.region(c)
                M["pypoman m=16 (as shipped)"] = {
                    "status_seen": "returned a polygon",
                    "area": peers.polygon_area(P),
                    "max_radius": float(np.linalg.norm(P, axis=1).max()),
                    "n_solves": pp.n_solves,
                }
            except Exception as exc:
                out["errors"]["pypoman m=16 (as shipped)"] = f"{type(exc).__name__}: {exc}"
        if ref.status == "unbounded" and av.get("hpp") and np.ptp(c.mu) <= 1e-12 * c.mu.max():
            try:
                P = peers.HppPolytope(16).region(c)
                M["hpp PP m=16"] = {
                    "status_seen": "polygon" if len(P) else "empty/unbounded set",
                    "area": peers.polygon_area(P),
                }
            except Exception as exc:
                out["errors"]["hpp PP m=16"] = f"{type(exc).__name__}: {exc}"
        t, r, n = measure(lambda: poise.region(c, tol=1e-6, method="numeric"), cfg.repeats)
        M["poise numeric tol=1e-06"] = {
            "time": t,
            "reps": n,
            "status_seen": r.status,
            "n_solves": r.n_solves,
            "unbounded_directions": np.asarray(r.unbounded_directions).tolist(),
        }
        return out

    R = cfg.repeats
    # poise numeric across tolerances (at REF_TOL the reference run itself is reused: one timing)
    for tol in cfg.tols:
        try:
            extra = {"tol": tol}
            if tol == out["ref"]["tol"] == REF_TOL:
                # the reference itself: one timing, zero error by construction
                t, r, n = out["ref"]["time"], ref, 1
                M[f"poise numeric tol={tol:.0e}"] = {
                    "time": t,
                    "reps": 1,
                    "n_solves": r.n_solves,
                    "n_vertices": int(len(r.inner)),
                    "area": r.area,
                    "area_err": 0.0,
                    "hausdorff": 0.0,
                    "outside": 0.0,
                    "gap": r.gap,
                    "converged": bool(r.converged),
                    "tol": tol,
                }
                continue
            t, r, n = measure(lambda tol=tol: poise.region(c, tol=tol, method="numeric"), R, f"numeric {tol:.0e}")
            extra.update(gap=r.gap, converged=bool(r.converged))
            M[f"poise numeric tol={tol:.0e}"] = compare(r.inner, ref, t, r.n_solves, n, extra)
        except Exception as exc:
            out["errors"][f"poise numeric tol={tol:.0e}"] = f"{type(exc).__name__}: {exc}"
    # poise analytic (tame tripods)
    if av.get("analytic") and c.k == 3 and c.is_tame:
        try:
            t, r, n = measure(lambda: poise.region(c, method="analytic"), R, "analytic")
            M["poise analytic"] = compare(r.inner, ref, t, r.n_solves, n, {"pieces": len(r.pieces), "tol": 1e-6})
        except Exception as exc:
            out["errors"]["poise analytic"] = f"{type(exc).__name__}: {exc}"
        for tol in cfg.analytic_tols:
            name = f"poise analytic tol={tol:.0e}"
            try:
                t, r, n = measure(lambda tol=tol: poise.region(c, method="analytic", tol=tol), R, name)
                M[name] = compare(r.inner, ref, t, r.n_solves, n, {"pieces": len(r.pieces), "tol": tol})
            except Exception as exc:
                out["errors"][name] = f"{type(exc).__name__}: {exc}"
    # pypoman, as shipped and with the scene scaled to ~100 m
    if av.get("pypoman"):
        for m in cfg.sides:
            for label, scale in (("as shipped", 1.0), ("scaled", 100.0 / out["extent"])):
                name = f"pypoman m={m} ({label})"
                try:
                    pp = peers.PypomanBretl(m, scale)
                    t, P, n = measure(lambda pp=pp: pp.region(c), R, name)
                    M[name] = compare(P, ref, t, pp.n_solves, n, {"scale": scale})
                except Exception as exc:
                    out["errors"][name] = f"{type(exc).__name__}: {exc}"
    # hpp-centroidal-dynamics polytope projection (one mu for all contacts only)
    uniform_mu = bool(np.ptp(c.mu) <= 1e-12 * c.mu.max())
    if av.get("hpp") and not uniform_mu:
        out["not_applicable"] = {"hpp": "several mu; hpp-centroidal-dynamics takes one"}
    if av.get("hpp") and uniform_mu:
        for m in hpp_sides(c.k):
            if m not in cfg.hpp_sides:
                continue
            name = f"hpp PP m={m}"
            try:
                hp = peers.HppPolytope(m)
                times = []

                def run(hp=hp, times=times):
                    P = hp.region(c)
                    times.append(hp.t_project)
                    return P

                t, P, n = measure(run, R, name)
                # hpp's own time (Equilibrium + cddlib + getPolytopeInequalities); our conversion of
                # its half-planes to a polygon is excluded (a planner would use the inequalities).
                M[name] = compare(P, ref, float(np.median(times)), 1, n, {"n_rows": hp.n_rows, "time_with_polygon": t})
            except Exception as exc:
                out["errors"][name] = f"{type(exc).__name__}: {exc}"
    # cvxpy exact-cone Bretl-Lall and our direct-Clarabel Bretl-Lall (independent exact check)
    if sc.name in cfg.exact_peer_scenes:
        if av.get("cvxpy"):
            try:
                cv = peers.CvxpyBretl(1e-6)
                t, P, n = measure(lambda: cv.region(c), 1, "cvxpy")
                M["cvxpy exact tol=1e-06"] = compare(P, ref, t, cv.n_solves, n)
            except Exception as exc:
                out["errors"]["cvxpy exact tol=1e-06"] = f"{type(exc).__name__}: {exc}"
    return out


# ---------------------------------------------------------------------------------------------------
# grid ground truth, point tests, scaling, memory
# ---------------------------------------------------------------------------------------------------


def grid_check(sc, n: int):
    """Brute-force grid of exact point tests (``poise.equilibrium``) against poise's region."""
    c = sc.contacts
    ref = poise.region(c, tol=1e-6, method="numeric")
    lo, hi = ref.outer.min(axis=0), ref.outer.max(axis=0)
    pad = 0.05 * (hi - lo)
    xs = np.linspace(lo[0] - pad[0], hi[0] + pad[0], n)
    ys = np.linspace(lo[1] - pad[1], hi[1] + pad[1], n)
    G = np.array([[x, y] for x in xs for y in ys])
    t0 = time.perf_counter()
    feas = np.asarray(poise.equilibrium(c, G).feasible)
    t_eq = time.perf_counter() - t0
    own = peers.SocpPointTest(c)
    feas_own = np.array([own(p) for p in G])
    inner = ref.contains(G, polygon="inner")
    outer = ref.contains(G, polygon="outer")
    cell = (xs[1] - xs[0]) * (ys[1] - ys[0])
    # the peers, checked against the same exact point tests: grid points a peer's polygon calls
    # feasible that are not (a peer's inscribed pyramids should never do that)
    peer_wrong = {}
    for label, make in (
        ("pypoman m=64 (scaled)", lambda: peers.PypomanBretl(64, 100.0 / S.extent(c)).region(c)),
        ("hpp PP m=16", lambda: peers.HppPolytope(16).region(c)),
    ):
        try:
            P = make()
            peer_wrong[label] = int((peers.inside_convex(P, G) & ~feas).sum())
        except Exception as exc:
            peer_wrong[label] = f"{type(exc).__name__}: {exc}"
    return {
        "peer_points_wrongly_feasible": peer_wrong,
        "scene": sc.name,
        "points": int(len(G)),
        "feasible": int(feas.sum()),
        "grid_area": float(feas.sum() * cell),
        "region_area": ref.area,
        "cell_area": float(cell),
        "feasible_outside_outer": int((feas & ~outer).sum()),
        "infeasible_inside_inner": int((~feas & inner).sum()),
        "boundary_band": int((outer & ~inner).sum()),
        "equilibrium_vs_own_clarabel_disagree": int((feas != feas_own).sum()),
        "time_per_test_batch": t_eq / len(G),
    }


def point_tests(sc, cfg, av):
    c = sc.contacts
    rng = np.random.default_rng(1)
    ref = poise.region(c, tol=1e-6, method="numeric")
    lo, hi = c.support_polygon.min(axis=0), c.support_polygon.max(axis=0)
    out = {"scene": sc.name}

    def pts(n):
        return lo + (hi - lo) * rng.random((n, 2))

    P = pts(cfg.n_single)
    t0 = time.perf_counter()
    for p in P:
        poise.equilibrium(c, p)
    out["poise.equilibrium single (per call)"] = len(P) / (time.perf_counter() - t0)
    P = pts(cfg.n_batch)
    t0 = time.perf_counter()
    poise.equilibrium(c, P)
    out["poise.equilibrium batch"] = len(P) / (time.perf_counter() - t0)
    P = pts(1_000_000)
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        ref.contains(P)
        times.append(time.perf_counter() - t0)
    out["Region.contains (1e6 points)"] = len(P) / float(np.median(times))
    out["region_vertices"] = int(len(ref.inner))
    if av.get("hpp"):
        for m in (16, 64):
            try:
                test = peers.HppPointTest(c, m)
                P = pts(cfg.n_batch if m <= 16 else cfg.n_single)
                t0 = time.perf_counter()
                for p in P:
                    test(p)
                out[f"hpp LP computeEquilibriumRobustness m={m}"] = len(P) / (time.perf_counter() - t0)
            except Exception as exc:
                out[f"hpp LP m={m} error"] = repr(exc)
    own = peers.SocpPointTest(c)
    P = pts(cfg.n_single)
    t0 = time.perf_counter()
    for p in P:
        own(p)
    out["own Clarabel SOCP (new solver per point)"] = len(P) / (time.perf_counter() - t0)
    return out


def fit_power(x, y):
    """Least-squares exponent b of ``y ~ a x^b`` (log-log)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = (x > 0) & (y > 0) & np.isfinite(y)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def scaling_k(cfg, av):
    rows = []
    for k in cfg.ks:
        n_bounded = 0
        for sc in S.stances(k, 4 * cfg.n_per_k, seed=11):
            if n_bounded >= cfg.n_per_k:
                break
            c = sc.contacts
            r = poise.region(c, tol=1e-6, method="numeric")
            if r.status != "bounded":  # time bounded regions only; draw the next stance
                continue
            n_bounded += 1
            row = {"k": k, "scene": sc.name}
            t, r, _ = measure(lambda c=c: poise.region(c, tol=1e-6, method="numeric"), cfg.repeats)
            row.update(poise_time=t, poise_solves=r.n_solves, status=r.status)
            if av.get("pypoman") and r.status == "bounded":
                try:
                    pp = peers.PypomanBretl(16, 100.0 / S.extent(c))
                    t, _, _ = measure(lambda pp=pp, c=c: pp.region(c), cfg.repeats)
                    row.update(pypoman16_scaled_time=t, pypoman16_solves=pp.n_solves)
                except Exception as exc:
                    row["pypoman16_error"] = f"{type(exc).__name__}: {exc}"
            rows.append(row)
    ks = sorted({r["k"] for r in rows})
    med = {
        k: float(np.median([r["poise_time"] for r in rows if r["k"] == k and r["status"] == "bounded"] or [np.nan]))
        for k in ks
    }
    med_ps = {
        k: float(
            np.median(
                [
                    r["poise_time"] / r["poise_solves"]
                    for r in rows
                    if r["k"] == k and r["status"] == "bounded" and r["poise_solves"]
                ]
                or [np.nan]
            )
        )
        for k in ks
    }
    med_s = {
        k: float(np.median([r["poise_solves"] for r in rows if r["k"] == k and r["status"] == "bounded"] or [np.nan]))
        for k in ks
    }
    out = {
        "rows": rows,
        "median_time_by_k": med,
        "exponent_poise": fit_power(list(med), list(med.values())),
        "median_time_per_solve_by_k": med_ps,
        "median_solves_by_k": med_s,
        "exponent_poise_per_solve": fit_power(list(med_ps), list(med_ps.values())),
    }
    if av.get("pypoman"):
        medp = {
            k: float(
                np.median(
                    [r["pypoman16_scaled_time"] for r in rows if r["k"] == k and "pypoman16_scaled_time" in r]
                    or [np.nan]
                )
            )
            for k in ks
        }
        out["median_pypoman16_scaled_by_k"] = medp
        out["exponent_pypoman16_scaled"] = fit_power(list(medp), list(medp.values()))
    return out


def memory(cfg):
    """Memory of a batch of arrangements: Contacts for n_contacts, Regions for n_regions.

    Measured with tracemalloc as the bytes still allocated after building and keeping the batch
    (Python objects and numpy arrays; not the interpreter or the libraries), and the process's peak
    RSS for reference.
    """
    rng = np.random.default_rng(3)
    out = {}
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    batch = [S.random_stance(rng, 4, size=0.6) for _ in range(cfg.n_mem_contacts)]
    cur, peak = tracemalloc.get_traced_memory()
    out["contacts"] = {"n": len(batch), "k": 4, "bytes": cur - base, "bytes_each": (cur - base) / len(batch)}
    del batch
    tracemalloc.stop()
    # regions (computing them under tracemalloc would slow them; build the arrangements first)
    rng = np.random.default_rng(4)
    arr = [S.random_tame_tripod(rng, size=S.TRIPOD_SIZE) for _ in range(cfg.n_mem_regions)]
    t0 = time.perf_counter()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    regs = [poise.region(c, tol=1e-6, method="numeric") for c in arr]
    cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    dt = time.perf_counter() - t0
    nv = float(np.mean([len(r.vertices) for r in regs]))
    out["regions"] = {
        "n": len(regs),
        "tol": 1e-6,
        "bytes": cur - base,
        "bytes_each": (cur - base) / len(regs),
        "peak_bytes_during": peak - base,
        "mean_support_points": nv,
        "extrapolated_10000_MB": (cur - base) / len(regs) * 10_000 / 1e6,
        "time_under_tracemalloc_s": dt,
    }
    del regs
    out["peak_rss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


# ---------------------------------------------------------------------------------------------------
# summaries and targets
# ---------------------------------------------------------------------------------------------------


def summarize(scene_rows, groups):
    """Per method: median time, median |area error|, median Hausdorff, solves, failures, over groups."""
    rows = [r for r in scene_rows if r["group"] in groups and r["ref"]["status"] == "bounded"]
    methods = []
    for r in rows:
        for m in r["methods"]:
            if m not in methods:
                methods.append(m)
        for m in r["errors"]:
            if m not in methods:
                methods.append(m)
    out = {}
    for m in methods:
        vals = [r["methods"][m] for r in rows if m in r["methods"]]
        fails = [r["errors"][m] for r in rows if m in r["errors"]]
        if not vals:
            out[m] = {"n": 0, "failures": len(fails), "failure_examples": fails[:2]}
            continue

        def med(key, f=lambda v: v, vals=vals):
            xs = [f(v[key]) for v in vals if key in v and v[key] is not None and np.isfinite(v[key])]
            return float(np.median(xs)) if xs else float("nan")

        out[m] = {
            "n": len(vals),
            "failures": len(fails),
            "failure_examples": fails[:2],
            "time": med("time"),
            "abs_area_err": med("area_err", abs),
            "max_abs_area_err": float(np.max([abs(v["area_err"]) for v in vals])),
            "hausdorff": med("hausdorff"),
            "n_solves": med("n_solves"),
            # a vertex more than 1e-6 stance sizes outside R's outer polygon: well above LP/SOCP noise
            "outside_count": int(
                sum(1 for r in rows if m in r["methods"] and r["methods"][m].get("outside", 0) > 1e-6 * r["extent"])
            ),
            "not_converged": int(sum(1 for v in vals if v.get("converged") is False)),
            "max_outside": float(np.nanmax([v.get("outside", np.nan) for v in vals])),
        }
    return out


def _poise_candidates(methods, tols, analytic: bool):
    """poise's runs of one scene that a peer may be matched against: the numeric tolerance sweep and,
    with ``analytic``, the analytic boundary at each of its curve tolerances."""
    out = [f"poise numeric tol={tol:.0e}" for tol in tols]
    if analytic:
        out += ["poise analytic"] + [m for m in methods if m.startswith("poise analytic tol=")]
    return [m for m in out if m in methods]


def equal_accuracy_ratio(scene_rows, groups, peer, tols, analytic: bool = False):
    """Per scene: peer time / the time of poise's fastest run whose |area error| and Hausdorff distance
    are no larger than the peer's. Candidates: poise numeric at the swept tolerances and, with
    ``analytic``, the analytic boundary at its swept tolerances too. Median and minimum over scenes."""
    ratios, used = [], []
    for r in scene_rows:
        if r["group"] not in groups or peer not in r["methods"]:
            continue
        p = r["methods"][peer]
        best = None
        for m in _poise_candidates(r["methods"], tols, analytic):
            q = r["methods"][m]
            if m == peer or not (abs(q["area_err"]) <= abs(p["area_err"]) and q["hausdorff"] <= p["hausdorff"]):
                continue
            if best is None or q["time"] < best[1]["time"]:
                best = (m, q)
        if best is not None:
            ratios.append(p["time"] / best[1]["time"])
            used.append(best[1].get("tol", np.nan))
    if not ratios:
        return None
    return {
        "median_ratio": float(np.median(ratios)),
        "min_ratio": float(np.min(ratios)),
        "n": len(ratios),
        "median_matching_tol": float(np.nanmedian(used)) if np.isfinite(used).any() else float("nan"),
    }


def time_ratio(summary, slow, fast):
    if slow in summary and fast in summary and summary[slow].get("n") and summary[fast].get("n"):
        return summary[slow]["time"] / summary[fast]["time"]
    return None


def targets(res, av):
    T = []
    sm = res["summary_tame"]
    rows = res["scenes"]
    g = ("tame3", "paper")
    p6 = "poise numeric tol=1e-06"

    def add(name, ratio, goal, detail, why_missed=""):
        met = None if ratio is None else bool(ratio >= goal)
        T.append({"target": name, "ratio": ratio, "goal": goal, "met": met, "detail": detail, "why": why_missed})

    def per_solve(m):
        s = sm[m]
        if s.get("n_solves") and s["n_solves"] > 1:
            return f"{s['n_solves']:.0f} solves, {s['time'] / s['n_solves'] * 1e3:.2f} ms each"
        return "one cddlib call" if m.startswith("hpp") else ""

    def vs(fast, slow):
        return (
            f"{fast}: {sm[fast]['time'] * 1e3:.2f} ms, |area err| {sm[fast]['abs_area_err']:.1e}, {per_solve(fast)}; "
            f"{slow}: {sm[slow]['time'] * 1e3:.2f} ms, |area err| {sm[slow]['abs_area_err']:.1e}, {per_solve(slow)}"
        )

    for variant in ("as shipped", "scaled"):
        peer = f"pypoman m=64 ({variant})"
        r = time_ratio(sm, peer, p6)
        add(f"poise exact tol 1e-6 faster than {peer}", r, 1.0, vs(p6, peer) if r is not None else "")
    for peer in (
        [f"pypoman m={m} (as shipped)" for m in SIDES]
        + [f"pypoman m={m} (scaled)" for m in SIDES]
        + [f"hpp PP m={m}" for m in SIDES]
    ):
        # issue 11: faster than every peer at every accuracy level (5x against pypoman m=64 scaled),
        # with poise's fastest route at that accuracy; the numeric route alone is given beside it
        er = equal_accuracy_ratio(rows, g, peer, res["config"]["tols"], analytic=bool(av.get("analytic")))
        en = equal_accuracy_ratio(rows, g, peer, res["config"]["tols"])
        if er is None:
            continue
        goal = 5.0 if peer == "pypoman m=64 (scaled)" else 1.0
        numeric_only = (
            f"; numeric route alone: median {en['median_ratio']:.2f}, min {en['min_ratio']:.2f}" if en else ""
        )
        add(
            f"faster than {peer} at equal accuracy" + (" (5x)" if goal > 1 else ""),
            er["median_ratio"],
            goal,
            f"median over {er['n']} scenes of its time / poise's fastest route (analytic or numeric) at no "
            f"larger error; min ratio {er['min_ratio']:.2f}{numeric_only}",
        )
    if av.get("analytic"):
        for variant in ("as shipped", "scaled"):
            peer = f"pypoman m=16 ({variant})"
            r = time_ratio(sm, peer, "poise analytic")
            add(f"analytic faster than {peer}", r, 1.0, vs("poise analytic", peer) if r is not None else "")
        er = equal_accuracy_ratio(rows, g, "poise analytic", res["config"]["tols"])
        # numeric time at the analytic's accuracy / analytic time
        if er is not None:
            add(
                "analytic >=10x faster than poise numeric at equal accuracy",
                1.0 / er["median_ratio"] if er["median_ratio"] else None,
                10.0,
                f"numeric matched at tol ~{er['median_matching_tol']:.0e} over {er['n']} scenes",
            )
    else:
        T.append(
            {
                "target": "analytic targets",
                "ratio": None,
                "goal": None,
                "met": None,
                "detail": "skipped: " + av.get("analytic_error", "analytic boundary not available"),
                "why": "",
            }
        )
    pt = res["point_tests"]
    rate = pt.get("Region.contains (1e6 points)")
    add(
        "Region.contains >= 1e6 points/s (one core)",
        None if rate is None else rate / 1e6,
        1.0,
        f"{rate:,.0f} points/s on a {pt.get('region_vertices')}-vertex region" if rate else "",
    )
    return T


# ---------------------------------------------------------------------------------------------------
# output
# ---------------------------------------------------------------------------------------------------


def fmt_t(t):
    if t is None or not np.isfinite(t):
        return "-"
    return f"{t * 1e3:.3g} ms" if t < 1 else f"{t:.3g} s"


def fmt_e(e):
    if e is None or not np.isfinite(e):
        return "-"
    return f"{e:.1e}"


def method_table(summary, order_hint=None):
    lines = [
        "| method | scenes | median time | median abs area error | max abs area error | median Hausdorff [m] | median solves | failures | not converged | scenes with vertices outside R |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for m, s in summary.items():
        if m == f"poise numeric tol={REF_TOL:.0e}":
            m = m + " (the reference itself where it converged)"
        if not s.get("n"):
            lines.append(f"| {m} | 0 | - | - | - | - | - | {s['failures']} | - | - |")
            continue
        lines.append(
            f"| {m} | {s['n']} | {fmt_t(s['time'])} | {fmt_e(s['abs_area_err'])} | {fmt_e(s['max_abs_area_err'])} | "
            f"{fmt_e(s['hausdorff'])} | {s['n_solves']:.0f} | {s['failures']} | {s['not_converged'] if m.startswith('poise numeric') else '-'} | {s['outside_count']} |"
        )
    return "\n".join(lines)


def write_markdown(res, path):
    L = []
    meta = res["meta"]
    L.append("# poise benchmark results\n")
    L.append(
        f"Command: `{meta['command']}` ({'quick' if meta['quick'] else 'full'} run), {meta['date']}, "
        f"{meta['machine']}, Python {meta['python']}, numpy {meta['numpy']}, poise {meta['poise']}; "
        f"peers: pypoman {meta['av'].get('pypoman')}, hpp-centroidal-dynamics {meta['av'].get('hpp')}, "
        f"cvxpy {meta['av'].get('cvxpy')}. Total wall time {meta['wall_time_s']:.0f} s"
        + (f"; {meta['references_reused']} reference regions reused from an earlier run with `--references` "
           "(their tol 1e-08 times are that run's)" if meta.get("references_reused") else "")
        + ".\n"
    )
    L.append(
        "All times are medians of repeated runs in this one process on a shared 2-core machine, so compare "
        "*ratios* within this file, not absolute times across runs. poise's compiled kernels are loaded "
        "before the first scene (`poise.load_kernels()`), as in a long-running process. The reference `R` is poise's certified "
        f"exact region at tol {REF_TOL:g}. *As shipped*: pypoman on the scene in metres. *Scaled*: the "
        "scene scaled so its horizontal extent is 100 m (pypoman's absolute thresholds then become "
        "relatively small), the polygon scaled back. hpp time is its own (Equilibrium setup, cddlib, "
        "getPolytopeInequalities), without our conversion of its inequalities to a polygon.\n"
    )
    if res.get("skipped"):
        L.append("Skipped: " + "; ".join(res["skipped"]) + "\n")
    L.append("## Targets\n")
    L.append("| target | measured | goal | met |\n|---|---:|---:|:---:|")
    for t in res["targets"]:
        ratio = "-" if t["ratio"] is None else f"{t['ratio']:.3g}x"
        goal = "-" if t["goal"] is None else f"{t['goal']:g}x"
        met = {True: "yes", False: "**no**", None: "n/a"}[t["met"]]
        L.append(f"| {t['target']} ({t['detail']}) | {ratio} | {goal} | {met} |")
    L.append("")
    L.append(f"## Non-trivial tame tripods and the paper's experiment ({res['n_tame_scenes']} scenes)\n")
    L.append(method_table(res["summary_tame"]))
    L.append("")
    for grp, title in (
        ("paper", "The paper's experiment (mu = 0.26 (1 -+ 0.13))"),
        ("motivational", "The motivational example"),
        ("builtin", "poise's other built-in scenes (bounded ones)"),
        ("k4", "k = 4 stances"),
        ("k6", "k = 6 stances"),
        ("k8", "k = 8 stances"),
        ("nontame3", "Non-tame tripods (bounded ones)"),
    ):
        sm = res["summaries"].get(grp)
        if sm:
            L.append(f"### {title}\n")
            L.append(method_table(sm))
            L.append("")
    # failures, non-converged references
    fl = []
    for r in res["scenes"]:
        for note in r["ref"].get("notes", []) or []:
            fl.append(f"- {r['name']}: reference {note}; used tol={r['ref'].get('tol'):g}")
        for m, e in r["errors"].items():
            fl.append(f"- {r['name']}: {m} failed: {e[:160]}")
        for m, v in r["methods"].items():
            if m.startswith("poise numeric") and v.get("converged") is False:
                fl.append(
                    f"- {r['name']}: {m} did not converge (gap {v.get('gap', float('nan')):.2e}, {v.get('n_solves')} solves)"
                )
    if fl:
        L.append("### Failures, and runs that did not converge\n")
        L.extend(fl)
        L.append("")
    # paper scene detail
    L.append("### Per scene: the paper's experiment\n")
    L.append("| scene | method | time | area error | Hausdorff [m] | solves |\n|---|---|---:|---:|---:|---:|")
    for r in res["scenes"]:
        if r["group"] != "paper":
            continue
        for m, v in r["methods"].items():
            if "area_err" in v:
                L.append(
                    f"| {r['name']} | {m} | {fmt_t(v['time'])} | {v['area_err']:+.2e} | {fmt_e(v['hausdorff'])} | {v['n_solves']} |"
                )
    L.append("")
    ub = [r for r in res["scenes"] if r["ref"]["status"] != "bounded"]
    if ub:
        L.append("### Scenes whose region is not bounded\n")
        L.append("| scene | poise status | poise time | what the peers returned |\n|---|---|---:|---|")
        for r in ub:
            pr = r["methods"].get("poise numeric tol=1e-06", {})
            seen = []
            for m, v in r["methods"].items():
                if m.startswith("poise"):
                    continue
                desc = v.get("status_seen", "")
                if "area" in v:
                    desc += f", area {v['area']:.3g} m^2"
                if "max_radius" in v:
                    desc += f", reaching {v['max_radius']:.3g} m from the origin"
                seen.append(f"{m}: {desc}")
            for m, e in r["errors"].items():
                seen.append(f"{m}: error {e[:80]}")
            L.append(f"| {r['name']} | {r['ref']['status']} | {fmt_t(pr.get('time'))} | {'; '.join(seen) or '-'} |")
        L.append("")
    L.append("## Ground truth: brute-force grids of exact point tests\n")
    L.append(
        "Each grid point is tested with `poise.equilibrium` (exact cones) and with our own Clarabel test. "
        "poise's region is right when no feasible point lies outside its outer polygon and no infeasible point "
        "inside its inner one; the peers' polygons are checked against the same tests.\n"
    )
    L.append(
        "| scene | grid points | feasible | grid area | region area | feasible outside outer | infeasible inside inner | in the inner-outer band | poise.equilibrium vs own Clarabel test disagree | peer polygons' infeasible grid points |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"
    )
    for gck in res["grid"]:
        pw = "; ".join(f"{k}: {v}" for k, v in gck.get("peer_points_wrongly_feasible", {}).items())
        L.append(
            f"| {gck['scene']} | {gck['points']} | {gck['feasible']} | {gck['grid_area']:.5g} | {gck['region_area']:.5g} | "
            f"{gck['feasible_outside_outer']} | {gck['infeasible_inside_inner']} | {gck['boundary_band']} | {gck['equilibrium_vs_own_clarabel_disagree']} | {pw} |"
        )
    L.append("")
    L.append("## Point tests per second (one core)\n")
    pt = res["point_tests"]
    L.append(f"Scene: {pt['scene']}; the region has {pt.get('region_vertices')} vertices at tol 1e-6.\n")
    L.append("| test | per second |\n|---|---:|")
    for key, v in pt.items():
        if isinstance(v, float):
            L.append(f"| {key} | {v:,.0f} |")
    L.append("")
    L.append("## Scaling\n")
    ts = res["scaling_tol"]
    L.append(
        f"Tolerance (poise numeric, median over {ts['n_scenes']} tame-tripod and paper scenes): time ~ tol^-{ts['exponent_time']:.3f}, "
        f"solves ~ tol^-{ts['exponent_solves']:.3f} (least-squares fit in log-log over tol = 1e-2 .. 1e-8).\n"
    )
    L.append(
        "| tol | median time | median solves | median abs area error | median Hausdorff [m] |\n|---|---:|---:|---:|---:|"
    )
    for row in ts["rows"]:
        L.append(
            f"| {row['tol']:.0e} | {fmt_t(row['time'])} | {row['n_solves']:.0f} | {fmt_e(row['abs_area_err'])} | {fmt_e(row['hausdorff'])} |"
        )
    L.append("")
    sk = res["scaling_k"]
    L.append(
        f"Number of contacts (random stances, {res['config']['n_per_k']} per k, tol 1e-6): poise time ~ k^{sk['exponent_poise']:.2f}, "
        f"poise time per solve ~ k^{sk['exponent_poise_per_solve']:.2f}"
        + (
            f"; pypoman m=16 (scaled) ~ k^{sk['exponent_pypoman16_scaled']:.2f}"
            if "exponent_pypoman16_scaled" in sk
            else ""
        )
        + ". The number of solves depends on the region's shape (how much of its boundary is curved) more than on k, "
        "so the time per solve is the cleaner measure of the cost of k.\n"
    )
    L.append(
        "| k | poise median time | median solves | median time per solve | pypoman m=16 (scaled) median time |\n|---|---:|---:|---:|---:|"
    )
    for k, t in sk["median_time_by_k"].items():
        tp = sk.get("median_pypoman16_scaled_by_k", {}).get(k)
        L.append(
            f"| {k} | {fmt_t(t)} | {sk['median_solves_by_k'][k]:.0f} | {fmt_t(sk['median_time_per_solve_by_k'][k])} | {fmt_t(tp)} |"
        )
    L.append("")
    mem = res["memory"]
    L.append("## Memory\n")
    L.append(
        f"- {mem['contacts']['n']:,} `Contacts` (k = 4), kept in a list: {mem['contacts']['bytes'] / 1e6:.2f} MB "
        f"({mem['contacts']['bytes_each']:.0f} B each; tracemalloc, bytes still allocated)."
    )
    rg = mem["regions"]
    L.append(
        f"- {rg['n']:,} `Region`s of tame tripods at tol 1e-6 (mean {rg['mean_support_points']:.0f} support points "
        f"with witness forces each), kept: {rg['bytes'] / 1e6:.2f} MB ({rg['bytes_each'] / 1e3:.1f} kB each), "
        f"so {rg['extrapolated_10000_MB']:.0f} MB for 10,000"
        + (" (measured)" if rg["n"] >= 10_000 else f" (extrapolated from {rg['n']:,})")
        + f"; peak while computing {rg['peak_bytes_during'] / 1e6:.1f} MB above that."
    )
    L.append(f"- Peak RSS of the whole benchmark process: {mem['peak_rss_MB']:.0f} MB.\n")
    L.append("![accuracy against time](accuracy_vs_time.png)\n")
    Path(path).write_text("\n".join(L))


def plot(res, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sm = res["summary_tame"]
    fig, ax = plt.subplots(figsize=(7.5, 5.5))

    def series(prefix, keyfn, label, style):
        pts = []
        for m, s in sm.items():
            if m == f"poise numeric tol={REF_TOL:.0e}":  # the reference itself: zero error by construction
                continue
            if m.startswith(prefix) and s.get("n") and np.isfinite(s["abs_area_err"]):
                pts.append((keyfn(m), s["time"], max(s["abs_area_err"], 1e-12), m))
        pts.sort()
        if not pts:
            return
        ax.plot([p[1] for p in pts], [p[2] for p in pts], style, label=label)
        for _, t, e, m in pts:
            tag = m.split("=")[1].split(" ")[0]
            ax.annotate(tag, (t, e), fontsize=7, xytext=(3, 3), textcoords="offset points")

    def num(m):
        return float(m.split("=")[1].split(" ")[0])

    series("poise numeric", lambda m: -num(m), "poise numeric, certified (label: tol)", "o-")
    for variant, style in (("as shipped", "s--"), ("scaled", "s-")):
        pts = [
            (num(m), s["time"], max(s["abs_area_err"], 1e-12), m)
            for m, s in sm.items()
            if m.startswith("pypoman") and variant in m and s.get("n")
        ]
        pts.sort()
        if pts:
            ax.plot([p[1] for p in pts], [p[2] for p in pts], style, label=f"pypoman Bretl, {variant} (label: m)")
            for p in pts:
                ax.annotate(f"{p[0]:.0f}", (p[1], p[2]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    series("hpp PP", num, "hpp-centroidal-dynamics PP (label: m)", "^-")
    pts = sorted(
        (-(num(m) if "=" in m else 1e-6), sm[m]["time"], max(sm[m]["abs_area_err"], 1e-12), m)
        for m in sm
        if m.startswith("poise analytic") and sm[m].get("n") and np.isfinite(sm[m]["abs_area_err"])
    )
    if pts:
        ax.plot([p[1] for p in pts], [p[2] for p in pts], "*-", markersize=9, label="poise analytic (label: tol)")
        for p in pts:
            ax.annotate(f"{-p[0]:.0e}", (p[1], p[2]), fontsize=7, xytext=(3, -9), textcoords="offset points")
    for m, mk in (("cvxpy exact tol=1e-06", "D"),):
        s = sm.get(m)
        if s and s.get("n"):
            ax.plot([s["time"]], [max(s["abs_area_err"], 1e-12)], mk, markersize=12, label=m)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("median wall time per region [s]")
    ax.set_ylabel("median |area error| vs certified exact region")
    ax.set_title(f"Accuracy against time: {res['n_tame_scenes']} scenes (tame tripods, paper's experiment)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------------
# main
# ---------------------------------------------------------------------------------------------------


class Config:
    def __init__(self, quick: bool):
        self.quick = quick
        if quick:
            self.repeats = 3
            self.n_tame = 4
            self.n_nontame = 1
            self.n_stance = 1
            self.stance_ks = (4, 6)
            self.tols = (1e-1, 1e-2, 1e-3, 1e-4, 1e-6, 1e-8)
            self.analytic_tols = (1e-1, 1e-3)
            self.sides = (4, 16, 64)
            self.hpp_sides = (4, 16)
            self.grid_n = 31
            self.n_single = 100
            self.n_batch = 500
            self.ks = (3, 5, 8)
            self.n_per_k = 1
            self.n_mem_contacts = 2_000
            self.n_mem_regions = 30
        else:
            self.repeats = 5
            self.n_tame = 50
            self.n_nontame = 10
            self.n_stance = 8
            self.stance_ks = (4, 6, 8)
            self.tols = TOL_SWEEP
            self.analytic_tols = ANALYTIC_TOLS
            self.sides = SIDES
            self.hpp_sides = SIDES
            self.grid_n = 61
            self.n_single = 300
            self.n_batch = 2000
            self.ks = tuple(range(3, 13))
            self.n_per_k = 4
            self.n_mem_contacts = 10_000
            self.n_mem_regions = 300
        self.exact_peer_scenes = set()

    def to_dict(self):
        return {k: (sorted(v) if isinstance(v, set) else v) for k, v in self.__dict__.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a few scenes and repeats (1-2 min smoke test)")
    ap.add_argument("--out", default=str(HERE / "results"), help="output folder (default benchmarks/results)")
    ap.add_argument("--references", metavar="FILE", type=Path, default=None,
                    help="keep the tol 1e-8 reference regions in FILE and reuse those it already holds (the "
                         "references are most of a full run's time; a reused one keeps its first run's time)")
    args = ap.parse_args(argv)
    cfg = Config(args.quick)
    import warnings

    # Non-convergence is recorded per run (Region.converged) and reported; keep the log readable.
    warnings.simplefilter("ignore", poise.PoiseWarning)
    warnings.simplefilter("ignore", RuntimeWarning)
    t_start = time.perf_counter()
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)

    # The compiled kernels from the first scene on, as in a long-running process (otherwise the first
    # scenes run on numpy until the lazy policy of poise._jit has loaded them).
    t_kernels = time.perf_counter()
    poise.load_kernels()
    log(f"kernels loaded in {time.perf_counter() - t_kernels:.1f} s")
    av = availability()
    log(f"peers: pypoman={av.get('pypoman')} hpp={av.get('hpp')} cvxpy={av.get('cvxpy')} analytic={av.get('analytic')}")
    skipped = []
    for key in ("pypoman", "hpp", "cvxpy"):
        if not av.get(key):
            skipped.append(f"{key}: {av.get(key + '_error', 'not installed')} (run `bash benchmarks/setup.sh`)")
    if not av.get("analytic"):
        skipped.append(f"poise analytic: {av.get('analytic_error', 'not available')}")

    scene_list = S.paper_scenes()
    mot, why = S.motivational_scenes()
    if why:
        skipped.append(f"motivational example: {why}")
    scene_list += mot
    scene_list += S.tame_tripods(cfg.n_tame)
    builtin = S.builtin_scenes()
    scene_list += S.nontame_tripods(cfg.n_nontame)
    if not any(s.name == "builtin chimney" for s in builtin):
        scene_list.append(S.chimney())  # an unbounded region, built by hand while poise has none
    scene_list += builtin
    for k in cfg.stance_ks:
        scene_list += S.stances(k, cfg.n_stance)
    cfg.exact_peer_scenes = {s.name for s in scene_list if s.group == "paper"} | {
        s.name for s in scene_list if s.group == "tame3"
    }.intersection({f"tame3 #{i}" for i in range(0 if cfg.quick else 5)})
    if cfg.quick:
        cfg.exact_peer_scenes = {f"paper mu={S.PAPER_MU:.4g}"}

    if args.references is not None:
        load_references(args.references)
    rows = []
    for i, sc in enumerate(scene_list):
        t0 = time.perf_counter()
        try:
            rows.append(run_scene(sc, cfg, av))
        except Exception as exc:
            rows.append(
                {
                    "name": sc.name,
                    "group": sc.group,
                    "k": sc.contacts.k,
                    "ref": {"status": "error"},
                    "methods": {},
                    "errors": {"reference": f"{type(exc).__name__}: {exc}"},
                }
            )
            traceback.print_exc()
        if args.references is not None and not rows[-1]["ref"].get("reused", True):
            save_references(args.references)  # after each new one: an interrupted run keeps its work
        slow = sorted(WALL.items(), key=lambda kv: -kv[1])[:3]
        WALL.clear()
        log(
            f"scene {i + 1}/{len(scene_list)} {sc.name}: {rows[-1]['ref'].get('status')} in {time.perf_counter() - t0:.1f} s "
            f"(ref {rows[-1]['ref'].get('time', 0):.1f} s; slowest: "
            + ", ".join(f"{k} {v:.1f} s" for k, v in slow)
            + ")"
        )

    res = {"meta": {}, "config": cfg.to_dict(), "scenes": rows, "skipped": skipped}
    res["summary_tame"] = summarize(rows, ("tame3", "paper"))
    res["n_tame_scenes"] = sum(1 for r in rows if r["group"] in ("tame3", "paper") and r["ref"]["status"] == "bounded")
    res["summaries"] = {
        g: summarize(rows, (g,)) for g in ("paper", "motivational", "builtin", "tame3", "nontame3", "k4", "k6", "k8")
    }

    log("grid ground truth")
    grid_scenes = [s for s in scene_list if s.group == "paper"][: 1 if cfg.quick else 3] + [
        s for s in scene_list if s.group == "tame3"
    ][: 1 if cfg.quick else 3]
    res["grid"] = []
    for sc in grid_scenes:
        try:
            res["grid"].append(grid_check(sc, cfg.grid_n))
        except Exception as exc:
            skipped.append(f"grid {sc.name}: {type(exc).__name__}: {exc}")

    log("point tests")
    paper = [s for s in scene_list if s.name == f"paper mu={S.PAPER_MU:.4g}"][0]
    res["point_tests"] = point_tests(paper, cfg, av)

    log("scaling with tolerance")
    trows = []
    tame_rows = [r for r in rows if r["group"] in ("tame3", "paper") and r["ref"]["status"] == "bounded"]
    for tol in [t for t in cfg.tols if t in SCALING_TOLS]:
        key = f"poise numeric tol={tol:.0e}"
        vals = [r["methods"][key] for r in tame_rows if key in r["methods"]]
        if vals:
            trows.append(
                {
                    "tol": tol,
                    "time": float(np.median([v["time"] for v in vals])),
                    "n_solves": float(np.median([v["n_solves"] for v in vals])),
                    "abs_area_err": float(np.median([abs(v["area_err"]) for v in vals])),
                    "hausdorff": float(np.median([v["hausdorff"] for v in vals])),
                }
            )
    res["scaling_tol"] = {
        "rows": trows,
        "n_scenes": len(tame_rows),
        "exponent_time": -fit_power([r["tol"] for r in trows], [r["time"] for r in trows]),
        "exponent_solves": -fit_power([r["tol"] for r in trows], [r["n_solves"] for r in trows]),
    }
    log("scaling with k")
    res["scaling_k"] = scaling_k(cfg, av)
    log("memory")
    res["memory"] = memory(cfg)
    res["targets"] = targets(res, av)

    import numpy

    res["meta"] = {
        "command": "python benchmarks/run_all.py" + (" --quick" if cfg.quick else "")
        + (" --references FILE" if args.references is not None else ""),
        "references_reused": sum(1 for r in rows if r["ref"].get("reused")),
        "quick": cfg.quick,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": f"{platform.machine()} {os.cpu_count()} cpu ({platform.processor() or platform.platform()})",
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "poise": poise.__version__,
        "av": av,
        "wall_time_s": time.perf_counter() - t_start,
    }
    (out_dir / "results.json").write_text(json.dumps(res, indent=1, default=_json_default))
    write_markdown(res, out_dir / "results.md")
    try:
        plot(res, out_dir / "accuracy_vs_time.png")
    except Exception as exc:
        log(f"plot failed: {exc!r}")
    log(f"wrote {out_dir}/results.md, results.json, accuracy_vs_time.png in {time.perf_counter() - t_start:.0f} s")
    for t in res["targets"]:
        ratio = "-" if t["ratio"] is None else f"{t['ratio']:.3g}x"
        log(f"target: {t['target']}: {ratio} (goal {t['goal']}) met={t['met']} {t['detail']}")
    return 0


def _json_default(o):
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


if __name__ == "__main__":
    sys.exit(main())
