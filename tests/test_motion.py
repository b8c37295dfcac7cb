"""The onset twist (poise.motion, issue 15 item 5) against independent constructions."""

import numpy as np
import pytest

import poise
from poise.errors import InputError
from poise.motion import onset_twist

E = np.array([0.0, 0.0, 1.0])


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def velocities(tw, points, nearest=False):
    return tw.velocity_at(points, nearest=nearest)


def same_ray(a, b, tol=1e-9):
    """Equal up to a positive factor."""
    a, b = unit(a), unit(b)
    return np.linalg.norm(a - b) <= tol


def tilted_tripod():
    """A tame tripod on three differently tilted plates (normals within 25 degrees of vertical)."""
    pts = [[0.0, 0.0, 0.0], [0.4, 0.05, 0.03], [0.1, 0.35, -0.02]]
    nrm = [unit([0.2, -0.1, 1.0]), unit([-0.25, 0.1, 1.0]), unit([0.05, -0.3, 1.0])]
    return poise.Contacts(pts, nrm, 0.5)


# -- tip-over: the rotation about the edge ----------------------------------------------------


def test_tip_over_is_rotation_about_the_edge_paper_scene():
    c = poise.scene("paper-experiment")
    r = poise.region(c)
    checked = 0
    for piece in r.pieces:
        if piece.type != "two-contact":
            continue
        a, b = piece.motion["roll"]
        (lifted,) = piece.motion["lift"]
        e = piece.points[-1] - piece.points[0]
        d = unit([e[1], -e[0]])  # counter-clockwise boundary: outward is to the right
        for w in (0.25, 0.5, 0.75):
            xy = (1 - w) * piece.points[0] + w * piece.points[-1]
            tw = onset_twist(c, piece, xy=xy)
            assert tw.status == "unique"
            axis = c.points[b] - c.points[a]
            omega = tw.twist[3:]
            # rotation about the line through x_a and x_b: both points at rest, omega along the edge
            assert np.linalg.norm(np.cross(unit(omega), unit(axis))) <= 1e-9
            vel = velocities(tw, c.points)
            speed = np.linalg.norm(vel, axis=1).max()
            assert np.linalg.norm(vel[a]) <= 1e-9 * speed and np.linalg.norm(vel[b]) <= 1e-9 * speed
            # the third contact leaves its plate; the sense is the dual certificate's, omega.(e x d) > 0
            assert vel[lifted] @ c.normals[lifted] > 0.1 * speed
            assert omega @ np.cross(E, [d[0], d[1], 0.0]) > 0
            assert tw.motion == {"lift": [lifted], "slide": [], "stay": sorted([a, b])}
            checked += 1
    assert checked == 6


@pytest.mark.parametrize("edge", range(4))
def test_flat_quadruped_tips_about_each_edge(edge):
    """A flat rectangle of four feet: at the middle of an edge the two edge feet carry the weight,
    the body turns about that edge and the two other feet lift."""
    pts = np.array([[0, 0, 0], [0.5, 0, 0], [0.5, 0.3, 0], [0, 0.3, 0]], dtype=float)
    c = poise.Contacts(pts, [[0, 0, 1]] * 4, 0.4)
    a, b = edge, (edge + 1) % 4
    f = np.zeros((4, 3))
    f[a, 2] = f[b, 2] = 0.5
    e = pts[b] - pts[a]
    d = unit([e[1], -e[0]])
    tw = onset_twist(c, forces=f, direction=d)
    assert tw.status == "unique"
    # expected twist, built directly: omega along the edge, oriented so that the CoM beyond it falls
    omega = unit(e) if np.cross(E, [d[0], d[1], 0]) @ unit(e) > 0 else -unit(e)
    v_ref = np.cross(omega, tw.reference - pts[a])
    assert same_ray(tw.twist, np.concatenate([v_ref, omega]))
    others = sorted(set(range(4)) - {a, b})
    assert tw.motion == {"lift": others, "slide": [], "stay": sorted([a, b])}


def test_zero_force_contact_on_a_wall_is_dragged():
    """Tipping about x0 x1 moves the point x2 straight up; on a plate whose normal is horizontal
    that is a tangential motion: the unloaded contact stays on its plate and slides."""
    pts = [[0, 0, 0], [1, 0, 0], [0.5, 1, 0]]
    nrm = [[0, 0, 1], [0, 0, 1], [1, 0, 0]]
    c = poise.Contacts(pts, nrm, 0.5)
    f = np.array([[0, 0, 0.5], [0, 0, 0.5], [0, 0, 0]])
    tw = onset_twist(c, forces=f, active={"roll": [0, 1], "lift": [2]}, direction=[0, -1])
    assert tw.status == "unique"
    vel = velocities(tw, c.points)
    assert abs(vel[2] @ c.normals[2]) <= 1e-12 and vel[2][2] > 0
    assert tw.motion == {"lift": [], "slide": [2], "stay": [0, 1]}


# -- sliding: exact where a consistent twist exists -----------------------------------------


def on_plate_twists(c):
    """Basis (6, 3) of the twists (v at the centroid, omega) keeping the three contacts on their
    plates, from the 3 x 6 normal-velocity rows (built here, not with poise)."""
    ref = c.points.mean(axis=0)
    rows = np.array([np.concatenate([n, np.cross(p - ref, n)]) for p, n in zip(c.points, c.normals)])
    return np.linalg.svd(rows)[2][3:].T, ref


def test_sss_exact_when_friction_opposes_a_rigid_slip():
    """Pick a twist that keeps the three contacts on their plates, put each force on its cone's
    boundary against the slip: the onset twist must be that twist (any force magnitudes)."""
    c = tilted_tripod()
    basis, ref = on_plate_twists(c)
    xi = basis @ np.array([0.3, -0.8, 0.5])
    slip = xi[:3] + np.cross(xi[3:], c.points - ref)
    f = np.array([a * (n - 0.5 * unit(s)) for a, n, s in zip([0.2, 0.5, 0.3], c.normals, slip)])
    tw = onset_twist(c, forces=f, active={"slide": [0, 1, 2]})
    assert tw.status == "unique"
    assert same_ray(tw.twist, xi, tol=1e-8)
    assert tw.motion == {"lift": [], "slide": [0, 1, 2], "stay": []}
    assert max(tw.misalignment.values()) <= 1e-7
    # friction turned the other way: the body slips the other way (the sense is the friction's)
    f_rev = np.array([a * (n + 0.5 * unit(s)) for a, n, s in zip([0.2, 0.5, 0.3], c.normals, slip)])
    tw2 = onset_twist(c, forces=f_rev, active={"slide": [0, 1, 2]})
    assert tw2.status == "unique" and same_ray(tw2.twist, -xi, tol=1e-8)


def test_sss_inconsistent_when_one_force_turns():
    """Turn one friction force by 10 degrees about its normal: the 6 x 6 direction system (built
    here) becomes regular, no twist slides all three against their forces."""
    c = tilted_tripod()
    basis, ref = on_plate_twists(c)
    xi = basis @ np.array([0.3, -0.8, 0.5])
    slip = xi[:3] + np.cross(xi[3:], c.points - ref)
    t = [-unit(s) for s in slip]
    n0 = c.normals[0]
    ang = np.radians(10.0)
    t[0] = np.cos(ang) * t[0] + np.sin(ang) * np.cross(n0, t[0])  # Rodrigues, t0 . n0 = 0
    f = np.array([a * (n + 0.5 * ti) for a, n, ti in zip([0.2, 0.5, 0.3], c.normals, t)])
    rows = []
    for i in range(3):
        for a in (c.normals[i], np.cross(c.normals[i], t[i])):
            rows.append(np.concatenate([a, np.cross(c.points[i] - ref, a)]))
    s = np.linalg.svd(np.array(rows), compute_uv=False)
    assert s[-1] / s[0] > 1e-4  # independent: only the zero twist solves the system
    tw = onset_twist(c, forces=f, active={"slide": [0, 1, 2]})
    assert tw.status == "inconsistent" and tw.twist is None and tw.motion is None
    near = velocities(tw, c.points, nearest=True)
    for i in range(3):  # the nearest twist keeps every contact on its plate ...
        assert abs(near[i] @ c.normals[i]) <= 1e-9 * np.linalg.norm(near, axis=1).max()
        # ... and its reported misalignment is the angle between its slip and -t_i
        angle = np.arccos(np.clip(near[i] @ (-t[i]) / np.linalg.norm(near[i]), -1, 1))
        assert tw.misalignment[i] == pytest.approx(angle, abs=1e-9)
    assert max(tw.misalignment.values()) > np.radians(0.5)


def test_sss_on_the_paper_tripod():
    """At points of the paper's SSS curve the direction system (built here from the witness forces)
    is regular: no kinematically consistent twist, and the result says so."""
    c = poise.scene("paper-experiment")
    r = poise.region(c)
    (piece,) = [p for p in r.pieces if p.type == "SSS"]
    ref = c.points.mean(axis=0)
    L = c.scale
    for j in (len(piece.points) // 4, len(piece.points) // 2, 3 * len(piece.points) // 4):
        f = piece.forces[j]
        rows = []
        for i in range(3):
            n = c.normals[i]
            t = unit(f[i] - (f[i] @ n) * n)
            for a in (n, np.cross(n, t)):
                rows.append(np.concatenate([a, np.cross((c.points[i] - ref) / L, a)]))
        s = np.linalg.svd(np.array(rows), compute_uv=False)
        tw = onset_twist(c, piece, xy=piece.points[j])
        assert (tw.status == "inconsistent") == (s[-1] / s[0] > 1e-6)
        assert tw.status == "inconsistent"
        near = velocities(tw, c.points, nearest=True)
        scale = np.linalg.norm(near, axis=1).max()
        for i in range(3):
            assert abs(near[i] @ c.normals[i]) <= 1e-9 * scale
            t = f[i] - (f[i] @ c.normals[i]) * c.normals[i]
            assert near[i] @ t <= 1e-9 * scale * np.linalg.norm(t)  # never along the friction force


def test_ssi_on_level_horizontal_plates_is_consistent():
    """SSI with horizontal plates level with the rolling contact: the slip of the turn about the
    vertical through x_k is opposed by friction, so the twist is exact (MATH.md / the experiment
    docs: consistent iff n_i . (x_i - x_k) = 0)."""
    pts = np.array([[0, 0, 0], [0.4, 0, 0], [0, 0.3, 0]], dtype=float)
    c = poise.Contacts(pts, [[0, 0, 1]] * 3, 0.5)
    omega = np.array([0, 0, 1.0])  # turning about the vertical through x0
    f = np.zeros((3, 3))
    f[0] = [0.0, 0.0, 0.4]
    for i, a in ((1, 0.3), (2, 0.3)):
        slip = np.cross(omega, pts[i] - pts[0])
        f[i] = a * (np.array([0, 0, 1.0]) - 0.5 * unit(slip))
    tw = onset_twist(c, forces=f, active={"roll": [0], "slide": [1, 2]})
    assert tw.status == "unique"
    assert same_ray(tw.twist[3:], omega)
    vel = velocities(tw, c.points)
    assert np.linalg.norm(vel[0]) <= 1e-12
    assert tw.motion == {"lift": [], "slide": [1, 2], "stay": [0]}


# -- statuses and input ---------------------------------------------------------------------


def test_three_rolling_contacts_lock_the_body():
    c = tilted_tripod()
    f = np.tile([0.0, 0.0, 1 / 3], (3, 1))
    tw = onset_twist(c, forces=f, active={"roll": [0, 1, 2]})
    assert tw.status == "none" and tw.twist is None and tw.nearest is None


def test_sense_left_open_is_ambiguous():
    c = poise.Contacts([[0, 0, 0], [1, 0, 0]], [[0, 0, 1]] * 2, 0.5)
    f = np.array([[0, 0, 0.5], [0, 0, 0.5]])
    assert onset_twist(c, forces=f, active={"roll": [0, 1]}).status == "ambiguous"
    tw = onset_twist(c, forces=f, active={"roll": [0, 1]}, direction=[0, 1])
    assert tw.status == "unique" and tw.twist[3] < 0  # omega . (e x d) = -omega_x > 0


def test_support_point_input_and_labels():
    """A support point's own labels and direction give the same twist as the explicit form."""
    c = poise.scene("paper-experiment")
    r = poise.project(c)
    for v in r.vertices[:5]:
        a = onset_twist(c, v)
        b = onset_twist(
            c, forces=v.forces, active={"lift": v.lift, "roll": v.stick, "slide": v.slide}, direction=v.direction
        )
        assert a.status == b.status
        if a.twist is not None:
            assert np.allclose(a.twist, b.twist)


def test_bad_input():
    c = tilted_tripod()
    with pytest.raises(InputError, match="shape"):
        onset_twist(c, forces=np.zeros((2, 3)))
    with pytest.raises(InputError, match="exactly once"):
        onset_twist(c, forces=np.zeros((3, 3)), active={"roll": [0, 1]})
    r = poise.region(poise.scene("paper-experiment"))
    with pytest.raises(InputError, match="xy"):
        onset_twist(r.contacts, r.pieces[0])
    with pytest.raises(InputError, match="direction"):
        onset_twist(c, forces=np.zeros((3, 3)), active={"lift": [0, 1, 2]}, direction=[0, 0])
    with pytest.raises(InputError, match="Contacts"):
        onset_twist("not contacts", forces=np.zeros((3, 3)))


def test_marker_motion_reads_shallow_lifts_as_slides():
    """The simulator's rule on the twist's displacement: a foot leaving its plate at a shallow angle
    (normal speed 0.15 of the largest displacement rate, threshold 0.2) is seen sliding."""
    from poise.sim.predict import marker_motion

    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, 0.5)
    vel = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.6, 0.0, 0.15]])
    assert marker_motion(c, vel, 0.2) == {"lift": [], "slide": [1, 2], "stay": [0]}
    assert marker_motion(c, vel, 0.1) == {"lift": [2], "slide": [1], "stay": [0]}


def test_pressed_into_its_plate_is_none_with_the_least_violating_twist():
    """Tipping about x0 x1 moves x2 straight up; under a ceiling (normal down) that presses it in:
    no rigid twist, and the nearest one (the tip-over itself) breaks the condition at x2's speed."""
    pts = [[0, 0, 0], [1, 0, 0], [0.5, 1, 0]]
    nrm = [[0, 0, 1], [0, 0, 1], [0, 0, -1]]
    c = poise.Contacts(pts, nrm, 0.5)
    f = np.array([[0, 0, 0.5], [0, 0, 0.5], [0, 0, 0]])
    tw = onset_twist(c, forces=f, active={"roll": [0, 1], "lift": [2]}, direction=[0, -1])
    assert tw.status == "none" and tw.twist is None
    vel = velocities(tw, c.points, nearest=True)
    assert vel[2] @ c.normals[2] < 0  # pressed into the ceiling
    assert np.linalg.norm(np.cross(unit(tw.nearest[3:]), [1.0, 0, 0])) <= 1e-9
    assert tw.violation > 0


def test_one_rolling_contact_leaves_several_twists():
    """One rolling contact, the two others unloaded: every small turn about x0 that lifts both is
    allowed, a cone of twists, not one."""
    c = tilted_tripod()
    f = np.zeros((3, 3))
    f[0] = [0, 0, 1.0]
    assert onset_twist(c, forces=f, active={"roll": [0], "lift": [1, 2]}).status == "ambiguous"


@pytest.mark.parametrize("seed", range(6))
def test_random_tripods_every_returned_twist_meets_its_conditions(seed):
    """On random tame tripods, at points of every analytic piece: the statuses are the documented
    ones, and every twist returned as unique meets the conditions, checked here from its velocities:
    rolling contacts at rest, sliding ones on their plates against their friction force, zero-force
    ones not entering their plates, and the CoM just beyond the boundary not rising."""
    from poise.testing import random_tame_tripod

    c = random_tame_tripod(np.random.default_rng(seed))
    r = poise.region(c)
    seen = set()
    for piece in r.pieces:
        idx = sorted({0, len(piece.points) // 3, len(piece.points) // 2, (2 * len(piece.points)) // 3})
        for j in idx:
            tw = onset_twist(c, piece, xy=piece.points[j])
            seen.add((piece.type, tw.status))
            assert tw.status in ("unique", "ambiguous", "inconsistent", "none")
            if piece.type == "two-contact":
                assert tw.status == "unique"
            if tw.status != "unique":
                assert tw.twist is None and tw.motion is None
                continue
            vel = velocities(tw, c.points)
            top = np.linalg.norm(vel, axis=1).max()
            f = piece.forces[j]
            for i in piece.motion["roll"]:
                assert np.linalg.norm(vel[i]) <= 1e-8 * top
            for i in piece.motion["slide"]:
                n = c.normals[i]
                t = f[i] - (f[i] @ n) * n
                assert abs(vel[i] @ n) <= 1e-8 * top
                if np.linalg.norm(t) > 1e-9:
                    assert np.linalg.norm(np.cross(vel[i], t)) <= 1e-6 * top * np.linalg.norm(t)
                    assert vel[i] @ t <= 1e-9 * top * np.linalg.norm(t)
            for i in piece.motion["lift"]:
                assert vel[i] @ c.normals[i] >= -1e-8 * top
            # the CoM (any height) just outside the piece descends or stays level
            e = piece.points[min(j + 1, len(piece.points) - 1)] - piece.points[max(j - 1, 0)]
            d = unit([e[1], -e[0]])
            com = np.array([*(piece.points[j] + 1e-3 * c.scale * d), 0.3])
            assert tw.velocity_at(com)[2] <= 1e-8 * top
    assert any(t == "two-contact" for t, _ in seen)
