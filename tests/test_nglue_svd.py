"""The force model's direct SVD (:func:`poise._conic._svd`) against ``np.linalg.svd``, and the
pseudo-inverse built from it against an independent one (the normal equations)."""

import warnings

import numpy as np
import pytest

from poise import _conic
from poise._conic import ForceModel
from poise.testing import random_wide_stance


def test_svd_is_numpys_bit_for_bit():
    rng = np.random.default_rng(3)
    for shape in [(4, 9), (4, 12), (4, 36), (3, 3), (4, 4)]:
        for _ in range(20):
            a = rng.standard_normal(shape) * 10.0 ** rng.uniform(-6, 6)
            if rng.random() < 0.3:
                a[-1] = a[0] * 0.5  # rank deficient
            got = _conic._svd(a)
            want = np.linalg.svd(a, full_matrices=False)
            for g, w in zip(got, want):
                assert g.dtype == w.dtype and g.shape == w.shape
                np.testing.assert_array_equal(g, w)


def test_svd_of_nonfinite_raises_as_numpy():
    a = np.ones((4, 9))
    a[1, 2] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(np.linalg.LinAlgError):
            np.linalg.svd(a, full_matrices=False)
        with pytest.raises(np.linalg.LinAlgError):
            _conic._svd(a)


@pytest.mark.parametrize("k", [3, 4, 8, 12])
def test_balance_pinv_is_a_pseudo_inverse(k):
    """``B pinv = I`` and ``pinv = B^T (B B^T)^-1`` (full-rank rows), within rounding."""
    for i in range(5):
        c = random_wide_stance(np.random.default_rng([17, k, i]), k)
        m = ForceModel(c, "exact")
        b = m.balance
        p = m.balance_pinv
        np.testing.assert_allclose(b @ p, np.eye(m.n_balance), atol=1e-10)
        np.testing.assert_allclose(p, b.T @ np.linalg.inv(b @ b.T), rtol=1e-8, atol=1e-10)
