"""The fast path's lean glue (poise._coarse) against the general code it stands in for: the
trusted region assembly gives the same region, field by field, as projection._assemble on the same
answers (with the refinement's labels and with the caller's own)."""

import warnings

import numpy as np
import pytest

import poise
from poise import _coarse, _coarse_kernel, projection
from poise.testing import random_wide_stance

needs_kernel = pytest.mark.skipif(_coarse_kernel.kernel() is None, reason="numba missing or disabled")


def _same_region(fast, ref):
    assert fast.__dict__.keys() == ref.__dict__.keys()
    for key, a in fast.__dict__.items():
        b = ref.__dict__[key]
        if key == "vertices":
            for name in ("xy", "direction", "upper", "forces", "state"):
                x, y = getattr(a, name), getattr(b, name)
                assert x.dtype == y.dtype and x.shape == y.shape, name
                assert np.array_equal(x, y), name
                assert not x.flags.writeable, name
        elif isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b), key
            assert not a.flags.writeable, key
        else:
            assert a == b, (key, a, b)


@needs_kernel
@pytest.mark.parametrize("labels", [None, (1e-6, 1e-3)])
def test_trusted_assembly_is_projection_assemble(monkeypatch, labels):
    seen = []
    orig = _coarse._assemble_trusted

    def spy(contacts, support, norm, inner_n, outer_n, n_solves, tol, lab, certified):
        got = orig(contacts, support, norm, inner_n, outer_n, n_solves, tol, lab, certified)
        ref = projection._assemble(contacts, support, norm, "bounded", True, "numeric", n_solves, tol, lab,
                                   certified=certified)
        seen.append((got, ref))
        return got

    monkeypatch.setattr(_coarse, "_assemble_trusted", spy)
    kw = {} if labels is None else {"tol_lift": labels[0], "tol_slide": labels[1]}
    for k in (3, 4, 6, 8, 12):
        for i in range(3):
            c = random_wide_stance(np.random.default_rng([23, k, i]), k=k)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = poise.region(c, method="numeric", tol=1e-2, **kw)
            if seen and seen[-1][0] is r:
                # the region returned is the one compared, and its labels are the caller's
                _same_region(*seen[-1])
    assert len(seen) >= 10
