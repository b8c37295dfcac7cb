"""Census of typed boundary pieces over random tame 4- and 6-contact stances (issue 15, item 3).

Stances: feet around a square (k = 4) or a regular hexagon (k = 6) of unit size, each foot moved by
up to 0.15 in x and y, heights uniform in [-0.15, 0.15], normals tilted up to 40 deg from vertical
(uniform tilt and azimuth), mu uniform in [0.2, 0.9]; only tame stances (``Contacts.is_tame``) are
kept. Each stance's boundary is typed by :func:`poise.pieces.trace_pieces`.

    PYTHONPATH=src nohup python benchmarks/census.py --n 500 --k 4 --seed 0 --out benchmarks/results/census4.jsonl &
    PYTHONPATH=src nohup python benchmarks/census.py --n 500 --k 6 --seed 1 --out benchmarks/results/census6.jsonl &
    PYTHONPATH=src python benchmarks/census.py --summary benchmarks/results/census4.jsonl \
        benchmarks/results/census6.jsonl > docs/census.md

One JSON line per stance (appended as it goes, so a partial run is usable).
"""

from __future__ import annotations

import argparse
import collections
import json
import time

import numpy as np

import poise
from poise.pieces import trace_pieces

#: What counting the dual equations predicts (docs/conventions.md, "Typed pieces for any k").
GENERIC = {"two-contact": "segment", "SSI": "segment", "R0S5": "segment", "SSS": "curve", "R0S4": "curve"}


def stance(rng, k):
    ang = 2 * np.pi * np.arange(k) / k + (np.pi / 4 if k == 4 else 0.0)
    xy = 0.5 * np.column_stack([np.cos(ang), np.sin(ang)]) + rng.uniform(-0.15, 0.15, size=(k, 2))
    z = rng.uniform(-0.15, 0.15, size=k)
    tilt = rng.uniform(0, np.deg2rad(40), size=k)
    az = rng.uniform(0, 2 * np.pi, size=k)
    n = np.column_stack([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])
    mu = rng.uniform(0.2, 0.9, size=k)
    return poise.Contacts(np.column_stack([xy, z]), n, mu)


def run(args):
    rng = np.random.default_rng(args.seed)
    with open(args.out, "a") as fh:
        for k in args.k:
            done = tried = 0
            while done < args.n:
                c = stance(rng, k)
                tried += 1
                if not c.is_tame:
                    continue
                t0 = time.perf_counter()
                tr = trace_pieces(c, tol=args.tol)
                dt = time.perf_counter() - t0
                rec = {
                    "k": k,
                    "seed": args.seed,
                    "index": tried,
                    "types": [p.type for p in tr.pieces],
                    "contacts": [list(p.contacts) for p in tr.pieces],
                    "linear": list(tr.linear),
                    "closed_form": list(tr.closed_form),
                    "exact": list(tr.exact),
                    "n_solves": tr.n_solves,
                    "n_newton": tr.n_newton,
                    "seconds": dt,
                }
                fh.write(json.dumps(rec) + "\n")
                fh.flush()
                done += 1


def summary(paths):
    recs = [json.loads(line) for path in paths for line in open(path)]
    out = ["# Census of boundary piece types, 4 and 6 contacts", ""]
    out.append("Produced by (see the docstring of `benchmarks/census.py` for the stance distribution):")
    out.append("")
    out.append("```")
    out.append("nohup env PYTHONPATH=src python benchmarks/census.py --n 500 --k 4 --seed 0 --out benchmarks/results/census4.jsonl &")
    out.append("nohup env PYTHONPATH=src python benchmarks/census.py --n 500 --k 6 --seed 1 --out benchmarks/results/census6.jsonl &")
    out.append("PYTHONPATH=src python benchmarks/census.py --summary benchmarks/results/census4.jsonl "
               "benchmarks/results/census6.jsonl > docs/census.md")
    out.append("```")
    out.append("")
    for k in sorted({r["k"] for r in recs}):
        rs = [r for r in recs if r["k"] == k]
        bounded = [r for r in rs if r["types"]]
        out.append(f"## k = {k}: {len(rs)} tame stances, {len(bounded)} with a bounded region")
        out.append("")
        occ = collections.Counter()
        cnt = collections.Counter()
        lin = collections.defaultdict(collections.Counter)
        cf = collections.Counter()
        ex = collections.Counter()
        for r in bounded:
            for t in set(r["types"]):
                occ[t] += 1
            for t, li, c in zip(r["types"], r["linear"], r["closed_form"]):
                cnt[t] += 1
                lin[t]["linear" if li else "curved"] += 1
                cf[t] += bool(c)
            for t, e in zip(r["types"], r["exact"]):
                ex[t] += bool(e)
        out.append("| type | generic kind (conventions) | stances where it occurs | pieces | linear | curved | "
                   "closed-form ends | exact |")
        out.append("|---|---|---|---|---|---|---|---|")
        for t, n in sorted(cnt.items(), key=lambda kv: -kv[1]):
            out.append(f"| {t} | {GENERIC.get(t, 'not generic')} | {occ[t]} ({100 * occ[t] / max(len(bounded), 1):.1f} %) | "
                       f"{n} | {lin[t]['linear']} | {lin[t]['curved']} | {cf[t]} | {ex[t]} |")
        npcs = np.array([len(r["types"]) for r in bounded])
        if len(npcs):
            q = np.percentile(npcs, [0, 25, 50, 75, 100])
            out.append("")
            out.append(f"Pieces per boundary: min {q[0]:.0f}, quartiles {q[1]:.0f} / {q[2]:.0f} / {q[3]:.0f}, max {q[4]:.0f}, "
                       f"mean {npcs.mean():.2f}.")
            hist = collections.Counter(npcs.tolist())
            out.append("")
            out.append("| pieces | stances |")
            out.append("|---|---|")
            for n, m in sorted(hist.items()):
                out.append(f"| {n} | {m} |")
        sec = np.array([r["seconds"] for r in rs])
        sol = np.array([r["n_solves"] for r in rs])
        nwt = np.array([r["n_newton"] for r in rs])
        out.append("")
        out.append(f"Time per stance: median {np.median(sec):.2f} s, 90th percentile {np.percentile(sec, 90):.2f} s, "
                   f"99th {np.percentile(sec, 99):.2f} s, max {sec.max():.2f} s (shared 2-core machine). "
                   f"Clarabel solves per stance: median {np.median(sol):.0f}, 90th percentile "
                   f"{np.percentile(sol, 90):.0f}, 99th {np.percentile(sol, 99):.0f}, max {sol.max()}; "
                   f"Newton solves: median {np.median(nwt):.0f}, max {nwt.max()}.")
        out.append("")
    out.extend(_experiment_section())
    print("\n".join(out))


def _experiment_section():
    """The simulator check of the typed pieces, from the `poise experiment` JSON files."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
    runs = [("quadruped-rough", "", "experiment_quadruped.json"),
            ("quadruped-rough", "--mu 0.3", "experiment_quadruped_mu0.3.json"),
            ("hexapod-rough", "", "experiment_hexapod.json")]
    rows = []
    for scene, opt, name in runs:
        f = root / name
        if not f.exists():
            continue
        d = json.loads(f.read_text())
        s = d["summary"]
        types = collections.Counter(r["predicted_type"] for r in d["rays"])
        rows.append(f"| `{scene}` {opt} | {s['rays']} | {s['rest_inside']} | {s['moved_outside']} | "
                    f"{s['max_abs_error'] * 1e3:.3f} / {s['median_abs_error'] * 1e3:.3f} | {s['within_1mm']} | "
                    f"{s['motion_match']} | {s.get('motion_match_twist', '-')} | "
                    f"{', '.join(f'{t} {n}' for t, n in types.most_common())} |")
    if not rows:
        return []
    out = ["## The pieces in the simulator (point feet, rigid body, tilted plates)", ""]
    out.append("`poise experiment --scene SCENE [--mu MU] --rays 12 --json benchmarks/results/experiment_*.json` "
               "(the region and its pieces from `poise.region` + `poise.pieces.typed_pieces`; the body, masses and "
               "contact model of the tripod experiment, one point foot per contact).")
    out.append("")
    out.append("| scene | rays | at rest at 0.97 | moving at 1.03 | abs. error max / median [mm] | within 1 mm | "
               "motion matches (active set) | motion matches (onset twist) | pieces crossed |")
    out.append("|---|---|---|---|---|---|---|---|---|")
    out.extend(rows)
    out.append("")
    out.append("The active set alone misses where a foot the piece lifts (zero force at the boundary) is seen "
               "sliding. With the onset twist (`poise.onset_twist`; the zero-force feet move as the body's onset "
               "twist moves them, and both the predicted and the seen motions are read with the simulator's "
               "marker rule, a lift being a rise above 0.2 of the travel) those feet do leave their plates, at a "
               "shallow angle (0.1-0.2 of the fastest foot's speed on quadruped-rough at mu 0.3) that the markers "
               "read as sliding. The hexapod's one miss, 180 deg, is a foot the twist lifts at 0.25 of the top "
               "speed and the simulator at 0.18, against the 0.2 threshold. Picture: "
               "`docs/images/pieces.png` (`benchmarks/pieces_figure.py`).")
    out.append("")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=500, help="tame stances per k")
    ap.add_argument("--k", type=int, nargs="+", default=[4, 6])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tol", type=float, default=1e-5)
    ap.add_argument("--out", default="benchmarks/results/census.jsonl")
    ap.add_argument("--summary", nargs="+", default=None, help="summarize JSONL files to markdown on stdout")
    args = ap.parse_args()
    if args.summary:
        summary(args.summary)
    else:
        run(args)


if __name__ == "__main__":
    main()
