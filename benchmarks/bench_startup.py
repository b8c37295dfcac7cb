"""Start-up time (issue 11, item 5): ``import poise`` and the quickstart's command, each in a new process.

    python benchmarks/bench_startup.py                      # this checkout (or the installed poise)
    python benchmarks/bench_startup.py --against OLD/src    # and another source tree, in turns

Each run is a new Python process timed from outside (wall, ``time.perf_counter`` around
``subprocess.run``), after one warm-up run per tree so that the bytecode caches exist, as they do
after ``pip install`` (``PYTHONDONTWRITEBYTECODE`` is unset in the children: where it is set, every
run compiles poise's sources again, about 0.15 s more). The command is ``poise region
paper-experiment`` run as ``python -c "from poise.cli import main; main()"``, so that ``--against``
can point it at another tree; the console script adds only its own small launcher. Also reported:
whether the command imported scipy, numba or Clarabel, and the machine's speed
(``benchmarks/machine.py``). Targets: ``import poise`` <= 0.3 s, the command <= 1 s after its first run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from machine import describe, machine_speed  # noqa: E402

IMPORT = "import poise"
COMMAND = ("import sys; from poise.cli import main; sys.argv = ['poise', 'region', 'paper-experiment']; "
           "code = main(); import json; "
           "print(json.dumps(sorted(m for m in ('scipy', 'numba', 'clarabel') if m in sys.modules)), "
           "file=sys.stderr); sys.exit(code)")


def _env(src: str | None) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    if src:
        env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "") if env.get("PYTHONPATH") else src
    return env


def _run(code: str, src: str | None) -> tuple[float, str]:
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], env=_env(src), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        raise SystemExit(f"bench_startup: {code!r} failed ({out.returncode}):\n{out.stderr}")
    return wall, out.stderr.strip().splitlines()[-1] if out.stderr.strip() else ""


def _stats(xs: list[float]) -> dict:
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs), "runs": len(xs)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=15, help="timed runs of each (default 15)")
    ap.add_argument("--against", metavar="SRC", help="another source tree, timed in turns with this one")
    ap.add_argument("--src", metavar="SRC", help="this tree's src (default: the poise that Python imports)")
    ap.add_argument("--out", default=str(HERE / "results" / "startup.json"))
    args = ap.parse_args(argv)
    trees = {"this": args.src}
    if args.against:
        trees["against"] = str(Path(args.against).resolve())
    speed = machine_speed()
    print(describe(speed))
    times = {name: {"import": [], "command": []} for name in trees}
    loaded = {}
    for name, src in trees.items():  # warm-up: bytecode caches, numba's cache index, the OS's file cache
        _run(IMPORT, src)
        loaded[name] = _run(COMMAND, src)[1]
    for _ in range(args.runs):
        for name, src in trees.items():
            times[name]["import"].append(_run(IMPORT, src)[0])
            times[name]["command"].append(_run(COMMAND, src)[0])
    res = {"command": "python benchmarks/bench_startup.py" + (f" --against {args.against}" if args.against else ""),
           "load": os.getloadavg()[0], "machine_speed": speed, "trees": {}}
    for name in trees:
        res["trees"][name] = {"src": trees[name], "import_s": _stats(times[name]["import"]),
                              "command_s": _stats(times[name]["command"]), "command_imported": loaded[name]}
        r = res["trees"][name]
        print(f"{name:8s} import poise: median {r['import_s']['median']:.3f} s (min {r['import_s']['min']:.3f}, "
              f"max {r['import_s']['max']:.3f}); poise region paper-experiment: median "
              f"{r['command_s']['median']:.3f} s (min {r['command_s']['min']:.3f}, max {r['command_s']['max']:.3f}); "
              f"the command imported {loaded[name]}")
    if args.against:
        a, b = res["trees"]["this"], res["trees"]["against"]
        print(f"ratio this/against (medians): import {a['import_s']['median'] / b['import_s']['median']:.2f}, "
              f"command {a['command_s']['median'] / b['command_s']['median']:.2f}")
    Path(args.out).write_text(json.dumps(res, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
