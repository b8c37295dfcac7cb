"""Region under disturbances: ``converged`` means what its docstring says, ``gap <= tol`` (round 14).

The region is the intersection of the disturbance vertices' regions (``loads.intersect_regions``);
each reached its ``tol``, but the intersection is smaller than each, so its relative area gap can
be larger. It was reported ``converged=True`` with ``gap`` 10 times ``tol`` (1.08e-2 at tol 1e-3
on this stance, a draw of ``random_wide_stance``).
"""

import numpy as np

import poise

POINTS = [[2.019530633107255, 0.3087910242868731, 0.18952976313781078],
          [1.8407420581562348, 0.14849435024498264, 0.06370288127999922],
          [2.2643106271907, 0.35624696781301624, 0.09170809342820564],
          [1.8207977409765317, 0.04492524702796198, 0.1602609687696798],
          [1.9053628971865275, 0.36527440726649574, 0.005938924048121958]]
NORMALS = [[0.1591711032517998, -0.6349752723745334, 0.7559569851271247],
           [0.0492986103156473, 0.6024779896478613, 0.7966115232726786],
           [-0.041859917818621736, -0.22371246181050924, 0.9737558635052728],
           [0.05856208870230154, -0.27972265480053665, 0.9582931274710069],
           [0.20487318341216487, 0.4718860613871428, 0.8575258152307109]]
MU = [0.6500218034268905, 0.5292807790583706, 0.6781038206055612, 0.633170012677848, 0.7273840776120465]
PUSHES = [[-0.12358354676608455, 0.045371755191277854, 0.03288602613857932],
          [-0.17758201447107924, -0.5126556929612522, 0.19941850597557068]]


def test_disturbance_region_converged_means_gap_within_tol():
    c = poise.Contacts(POINTS, NORMALS, MU)
    tol = 1e-3
    r = poise.region(c, tol=tol, disturbances=PUSHES, com_height=0.6022281261327634)
    assert r.status == "bounded"
    # the gap from the polygons themselves (not Region.gap)
    from poise._polygon import area

    gap = (area(r.outer) - area(r.inner)) / area(r.inner)
    assert r.converged == (gap <= tol)
    # each vertex's region on its own converged
    for d in PUSHES:
        assert poise.region(c, tol=tol, disturbances=[d], com_height=0.6022281261327634).converged


def test_outer_intersection_keeps_what_both_outer_polygons_hold_far_from_the_origin():
    # an outer polygon 8.9 km out whose left side carries an edge 3e-12 m long (as dense outer
    # polygons do): the line through its rounded end points is turned by up to 2 eps |a| / 3e-12
    # rad and cut a corner off the intersection (3e-8 m off a 1.5 mm region of two pushes, seen on
    # the numpy route); points 1e-12 m inside both polygons must stay in their outer intersection
    from poise._polygon import distance_to_polygon
    from poise.loads import intersect_convex

    cx, cy, size, tilt = 8909.123456, -3.5, 1e-3, 1e-7
    left = [(cx + tilt * y, cy + y) for y in (size, 0.5 * size + 3e-12, 0.5 * size, 0.0)]
    q = np.array(left + [(cx + size, cy), (cx + size, cy + size)])
    p = np.array([(cx - size, cy + 0.25 * size), (cx + 2 * size, cy + 0.25 * size),
                  (cx + 2 * size, cy + 0.75 * size), (cx - size, cy + 0.75 * size)])
    e = 1e-9 * size
    inside_both = np.array([(cx + tilt * 0.25 * size + e, cy + 0.25 * size + e), (cx + size - e, cy + 0.25 * size + e),
                            (cx + size - e, cy + 0.75 * size - e), (cx + tilt * 0.75 * size + e, cy + 0.75 * size - e)])
    assert distance_to_polygon(q, inside_both).max() == 0 and distance_to_polygon(p, inside_both).max() == 0
    out = intersect_convex(p, q, outer=True)
    assert distance_to_polygon(out, inside_both).max() == 0
    # and it is still the intersection, to the rounding: no larger than p and q by more than a few
    # tens of units in the last place of the coordinates (1.8e-12 m here)
    assert distance_to_polygon(q, out).max() <= 1e-10 and distance_to_polygon(p, out).max() <= 1e-10
