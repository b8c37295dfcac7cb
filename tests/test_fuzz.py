"""A seeded slice of the fuzz benchmark (benchmarks/fuzz.py): 500 random stances of every kind,
scale and placement, each region's certificates checked independently."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import fuzz  # noqa: E402

pytestmark = pytest.mark.slow


def test_fuzz_slice_has_no_exception_and_no_false_certificate():
    out = fuzz.run(500, seed=20261217, tol=1e-3)
    s = out["summary"]
    bad = [r for r in out["records"] if r["status"] == "exception" or r.get("failures")]
    assert s["exceptions"] == 0 and s["certificate_failures"] == 0, bad[:3]
    # the slice covers what it claims to
    kinds = {r["kind"] for r in out["records"]}
    statuses = {r["status"] for r in out["records"]}
    assert kinds == set(fuzz.KINDS)
    assert {"bounded", "empty", "degenerate", "unbounded"} <= statuses
    ks = {r["k"] for r in out["records"] if "k" in r}
    assert ks >= set(range(1, 13))
    # a region that stops short says so, with the stance's figures
    for r in out["records"]:
        if r.get("converged") is False:
            assert any("stance: k=" in w for w in r["warnings"]), r


def test_generator_is_seeded():
    import numpy as np

    a = [fuzz.random_stance(np.random.default_rng(5))[1] for _ in range(2)]
    assert np.array_equal(a[0], a[1])
