"""Far CoMs on a squeezing stance: no overflow warnings from right answers (round 14 audit).

On ``poise.scenes`` chimney the region is unbounded (the walls squeeze without limit), so a CoM
1e150..1e305 m up is feasible with forces of that size. The friction-reserve program's forces on
the scaled load (``_general._PointTester.reserve_answer``) are about 2e8 times the least-norm ones
and, scaled back, left double range (``RuntimeWarning: overflow``), and the witness polish squared
forces of 1e150 (``np.linalg.norm``). The answers were right; the warnings were not.
"""

import warnings

import numpy as np
import pytest

import poise
import poise.scenes
from poise._witness import polish_witness


@pytest.mark.parametrize("y", [1e150, 1e300, 1e305])
def test_required_friction_far_chimney_no_warning(y):
    c = poise.scenes.scene("chimney")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mu = poise.required_friction(c, [0.0, y])
    # the required friction tends to a limit along the unbounded direction: the value 1e12 m out
    ref = poise.required_friction(c, [0.0, 1e12])
    assert mu == pytest.approx(ref, rel=1e-6)


def test_polish_huge_forces_no_warning():
    c = poise.scenes.scene("chimney")
    f = np.ones((c.k, 3)) * 1e160
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = polish_witness(c, f, [0.0, 0.0])
    assert out is None or np.isfinite(out).all()
