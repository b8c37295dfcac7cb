"""Speed, and every answer's kind, beyond the wide distribution: the fuzzing distribution's stances.

    python benchmarks/bench_extreme.py              # 1000 stances (about 1-2 min)
    python benchmarks/bench_extreme.py --n 200      # a shorter run

``benchmarks/bench_wide.py`` times issue 11's wide distribution (mu 0.08-0.9, normals up to 45
degrees, 5 cm to 3 m, up to 3 m from the origin). This benchmark draws from
``benchmarks/fuzz.py``'s far wider one (:func:`fuzz.random_stance`):

- k = 1..12 contacts; tame tripods, general, empty, degenerate (collinear) and unbounded
  (squeezed between walls) stances in equal shares;
- mu from 0.01 to 2 (log-uniform), normals up to 80 degrees from vertical;
- scale 1 cm to 100 m (log-uniform), up to 1e6 m from the origin (four in five moved).

Stance ``i`` is drawn from ``numpy.random.default_rng([seed, i])`` (``--seed``, default 7), so
every row can be reproduced alone. In one process, with the compiled kernels loaded, each stance
is timed (least of ``--repeat`` runs, default 2) with

- ``poise.region(c, tol=1e-6)`` (the default route: analytic for tame tripods, numeric otherwise);
- ``poise.region(c, method="numeric", tol=1e-6)`` and ``tol=1e-2``;
- ``poise.region(c, method="analytic", tol=1e-7)`` on the tame tripods.

and the statuses the routes return are compared stance by stance (the routes answer the same
question; a disagreement is listed).

It reports median, p90, p99 and max per route and per kind of stance, the statuses returned, and
every exception by type (an :class:`poise.InputError` is an answer: the stance is refused with a
reason; anything else is a defect). Writes ``benchmarks/results/extreme.json`` and ``extreme.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
import warnings
from collections import Counter, defaultdict
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import fuzz  # noqa: E402
from bench_wide import stats  # noqa: E402
from machine import describe, machine_speed  # noqa: E402

import poise  # noqa: E402

ROUTES = {
    "region, tol 1e-6 (default route)": dict(tol=1e-6),
    "numeric, tol 1e-6": dict(method="numeric", tol=1e-6),
    "numeric, tol 1e-2": dict(method="numeric", tol=1e-2),
    "analytic, tol 1e-7": dict(method="analytic", tol=1e-7),
}


def _timed(c, kwargs, repeat):
    """``(least seconds, region or None, exception name or None)`` of ``repeat`` runs."""
    best, reg, err = np.inf, None, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                reg = poise.region(c, **kwargs)
        except poise.InputError:
            return time.perf_counter() - t0, None, "InputError"
        except Exception as exc:  # a defect: recorded, the run goes on
            return time.perf_counter() - t0, None, f"{type(exc).__name__}: {exc}"[:200]
        best = min(best, time.perf_counter() - t0)
    return best, reg, err


def run(n: int, seed: int, repeat: int) -> dict:
    times = defaultdict(list)  # (route, kind) -> ms
    statuses = defaultdict(Counter)
    errors = defaultdict(Counter)
    slowest = defaultdict(list)
    refused = Counter()
    disagree = []
    for i in range(n):
        rng = np.random.default_rng([seed, i])
        kind, pts, nrm, mu = fuzz.random_stance(rng)
        try:
            c = poise.Contacts(pts, nrm, mu)
        except poise.InputError:
            refused[kind] += 1
            continue
        tame3 = c.k == 3 and c.is_tame
        seen = {}
        for route, kwargs in ROUTES.items():
            if route.startswith("analytic") and not tame3:
                continue
            t, reg, err = _timed(c, kwargs, repeat)
            if err is not None:
                errors[route][err] += 1
                continue
            ms = 1e3 * t
            times[(route, kind)].append(ms)
            times[(route, "all")].append(ms)
            statuses[route][reg.status] += 1
            seen[route] = reg.status
            slowest[route].append((ms, i, kind, int(c.k), reg.status))
        if len(set(seen.values())) > 1:  # the routes disagree on what the region is
            disagree.append({"stance": i, "kind": kind, "k": int(c.k), **seen})
    out = {"n": n, "seed": seed, "repeat": repeat, "refused_by_contacts": dict(refused), "routes": {},
           "status_disagreements": disagree}
    for route in ROUTES:
        kinds = {kind: stats(times[(route, kind)]) for kind in ("all",) + fuzz.KINDS if times[(route, kind)]}
        top = sorted(slowest[route], reverse=True)[:5]
        out["routes"][route] = {
            "times_ms": kinds,
            "statuses": dict(statuses[route]),
            "errors": dict(errors[route]),
            "slowest": [dict(ms=ms, stance=i, kind=kind, k=k, status=s) for ms, i, kind, k, s in top],
        }
    return out


def write_markdown(res: dict, path: Path) -> None:
    L = [
        "# Beyond the wide distribution: the fuzzing distribution's stances\n",
        f"`{res['command']}` on {res['machine']} (load {res['load']}), numba {res['numba']}; each time is the "
        f"least of {res['repeat']} runs. {res['n']} stances of `benchmarks/fuzz.py`'s `random_stance` (seed "
        f"{res['seed']}): k = 1..12, mu 0.01-2, normals up to 80 degrees, 1 cm to 100 m, up to 1e6 m from the "
        "origin; tame tripods, general, empty, degenerate and unbounded stances in equal shares. "
        f"Refused by `Contacts` (an `InputError` with a reason): {res['refused_by_contacts'] or 'none'}.\n",
        (describe(res["machine_speed"]) + "\n") if "machine_speed" in res else "",
        "| route | stances | median ms | p90 | p99 | max | statuses | exceptions |",
        "| --- | ---: | ---: | ---: | ---: | ---: | --- | --- |",
    ]
    for route, r in res["routes"].items():
        a = r["times_ms"].get("all")
        if not a:
            continue
        st = ", ".join(f"{k} {v}" for k, v in sorted(r["statuses"].items()))
        er = ", ".join(f"{k} {v}" for k, v in sorted(r["errors"].items())) or "none"
        L.append(f"| {route} | {a['n']} | {a['median']:.2f} | {a['p90']:.2f} | {a['p99']:.2f} | {a['max']:.2f} | {st} | {er} |")
    L += ["", "Per kind of stance (median / p99 / max ms):", "",
          "| route | " + " | ".join(fuzz.KINDS) + " |", "| --- |" + " ---: |" * len(fuzz.KINDS)]
    for route, r in res["routes"].items():
        cells = []
        for kind in fuzz.KINDS:
            s = r["times_ms"].get(kind)
            cells.append(f"{s['median']:.2f} / {s['p99']:.2f} / {s['max']:.2f}" if s else "")
        L.append(f"| {route} | " + " | ".join(cells) + " |")
    dis = res["status_disagreements"]
    L += ["", f"Stances whose routes disagree on the region's status: {len(dis)}"
          + (": " + "; ".join(f"#{d['stance']} {d['kind']} k={d['k']} " + ", ".join(f"{r} {v}" for r, v in d.items()
                                                                              if r not in ("stance", "kind", "k"))
                              for d in dis[:10]) if dis else "") + "."]
    L += ["", "Slowest stances (stance index for `numpy.random.default_rng([seed, i])`):", ""]
    for route, r in res["routes"].items():
        L.append(f"- {route}: " + "; ".join(f"#{s['stance']} {s['kind']} k={s['k']} {s['status']} {s['ms']:.1f} ms"
                                            for s in r["slowest"]))
    path.write_text("\n".join(L) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000, help="stances (default 1000)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--repeat", type=int, default=2, help="runs per stance and route (least kept)")
    ap.add_argument("--out", default=str(HERE / "results" / "extreme.json"))
    args = ap.parse_args(argv)
    poise.load_kernels()
    import numba

    load = [round(x, 2) for x in os.getloadavg()]
    speed = machine_speed()
    t0 = time.perf_counter()
    res = run(args.n, args.seed, args.repeat)
    res.update(
        command="python benchmarks/bench_extreme.py" + ("" if args.n == 1000 else f" --n {args.n}")
        + ("" if args.seed == 7 else f" --seed {args.seed}"),
        machine=f"{platform.machine()} ({os.cpu_count()} cores)", load=load, numba=numba.__version__,
        wall_s=time.perf_counter() - t0, machine_speed=speed,
    )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1))
    write_markdown(res, out.with_suffix(".md"))
    print(out.with_suffix(".md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
