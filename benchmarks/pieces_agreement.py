"""Numeric typed pieces (poise.pieces) against the analytic route (Theorem 1) on random tame tripods.

    PYTHONPATH=src python benchmarks/pieces_agreement.py --n 40

Prints how many bounded tripods have the same cyclic sequence of (type, contacts) and the largest
distance between corresponding piece ends, relative to the stance size.
"""

import argparse

import numpy as np

from poise.boundary import analytic_region
from poise.pieces import trace_pieces
from poise.testing import random_tame_tripod


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--seed", type=int, default=20261214)
    ap.add_argument("--tol", type=float, default=1e-6)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    n_bounded = n_match = 0
    errs = []
    for _ in range(args.n):
        c = random_tame_tripod(rng)
        ar = analytic_region(c)
        if ar.status != "bounded":
            continue
        n_bounded += 1
        tr = trace_pieces(c, tol=args.tol)
        a = [(p.type, tuple(p.contacts)) for p in ar.pieces]
        b = [(p.type, tuple(p.contacts)) for p in tr.pieces]
        for r in range(len(b)):
            if len(a) == len(b) and b[r:] + b[:r] == a:
                n_match += 1
                got = tr.pieces[r:] + tr.pieces[:r]
                errs.append(max(max(np.abs(p.points[0] - q.points[0]).max(), np.abs(p.points[-1] - q.points[-1]).max())
                                for p, q in zip(got, ar.pieces)) / c.scale)
                break
        else:
            print("differ:", a, b)
    e = np.array(errs)
    print(f"bounded tripods {n_bounded}, same pieces {n_match}; junction error / stance size: "
          f"median {np.median(e):.2e}, max {e.max():.2e}")


if __name__ == "__main__":
    main()
