"""Audit (round 2): poise.region on stances outside the usual draws; failures in files the audit
does not own are strict xfails with the reason."""

import warnings

import numpy as np

import poise

# Three contacts of a 1.3 cm stance, two of them stacked vertically 4.9 mm apart (the same xy to
# 2e-9 m; a seeded draw of the audit's generator, "a duplicate a hair apart").
STACKED_POINTS = [[0.006136599775458618, -0.0012610430596412738, 0.00047550941074422275],
                  [0.006136598816335496, -0.0012610449684885567, 0.005376159614075389],
                  [-0.006852332679150632, -0.002491905350976179, 0.0035274507086621295]]
STACKED_NORMALS = [[-0.005576051668164422, 0.10011427054103562, 0.9949603210590011],
                   [-0.36204700096821557, 0.7371349732040183, 0.5705733961283441],
                   [-0.16099668947147017, 0.915920737541602, 0.367653734539002]]
STACKED_MU = [0.7871298709195191, 0.8681883167147687, 1.230113957864903]


def test_region_of_a_vertically_stacked_pair_is_computed_and_certified():
    # (the third contact carries no force in any equilibrium, so the stance has no friction reserve;
    # the pair's 2e-9 m horizontal offset makes the exact region a segment, which rounding widens to a
    # strip about 1e-10 of the stance wide. This raised a bare ValueError out of project(): support
    # points a hair outside their cones, and a dual bound's rounding cutting a point far in angle.
    # See tests/test_idle_contacts.py.)
    c = poise.Contacts(STACKED_POINTS, STACKED_NORMALS, STACKED_MU)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", poise.PoiseWarning)
        r = poise.region(c, method="numeric")
    # what a fix must give: the inner vertices (a hair inside) balance by the point test, and the
    # outer vertices (a hair outside) do not
    centre = r.inner.mean(axis=0)
    inner = r.inner + 1e-6 * (centre - r.inner)
    outer = r.outer + 1e-3 * (r.outer - centre)
    assert np.asarray(poise.equilibrium(c, inner).feasible).all()
    assert not np.asarray(poise.equilibrium(c, outer).feasible).any()


def _square_with_half_its_pieces():
    """The unit square's region with typed pieces along its bottom and right sides only (a traced
    boundary can leave a stretch without a piece: 1.4 cm of a 5 cm numeric region was seen)."""
    from poise.region import BoundaryPiece

    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 0, 1]] * 4, 0.5)
    poly = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    t = np.linspace(0, 1, 11)[:, None]
    pieces = []
    for a, b, lift in (([0, 0], [1, 0], [2, 3]), ([1, 0], [1, 1], [0, 3])):
        pts = np.array(a) + t * (np.array(b) - np.array(a))
        roll = [i for i in range(4) if i not in lift]
        pieces.append(BoundaryPiece("two-contact", tuple(roll), {"lift": lift, "roll": roll, "slide": []}, {},
                                    pts, np.zeros((len(pts), 4, 3))))
    return poise.Region("bounded", poly, poly, c, pieces=tuple(pieces))


def test_nearest_is_on_the_boundary_where_the_pieces_do_not_reach():
    r = _square_with_half_its_pieces()
    for p, q in (([0.3, 0.6], [0.0, 0.6]), ([-0.5, 0.5], [0.0, 0.5]), ([0.5, 1.2], [0.5, 1.0]), ([0.5, 0.1], [0.5, 0.0])):
        n = r.nearest(p)
        # the nearest boundary point, at the distance the margin says
        assert np.allclose(n.point, q, atol=1e-12), (p, n.point)
        assert abs(abs(n.margin) - np.linalg.norm(n.point - np.array(p))) <= 1e-12
    # where a piece is nearest, its type and motion are reported as before
    n = r.nearest([0.5, 0.1])
    assert n.type == "two-contact" and n.piece == 0 and n.motion["lift"] == [2, 3]
