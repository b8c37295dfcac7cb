"""The virtual experiment on a real quadruped: a URDF robot with locked joints on tilted plates.

What is simulated
-----------------
A published quadruped (default the Unitree Go2 of example-robot-data) stands on its four feet, or
on three (a crawl gait's support tripod, the fourth foot lifted), each foot on its own tilted
plate at its own height. A payload on a rigid boom moves the whole CoM outward along rays from the
centre of the predicted region, as the slider of the paper's tripod (Sec. 5) does.

The model (one rigid body with Pinocchio's composite inertia, the URDF's foot meshes) is in
:mod:`poise.sim.robot_model`, whose names this module re-exports.

Critical CoM: the stated bound
------------------------------
The simulated critical CoM along a ray is bracketed to ``refine_tol`` (0.1 mm). The prediction is
the inner polygon of the certified numeric region (four feet) or the analytic boundary (tame
tripods), both exact to well below 0.01 mm. The error budget of the comparison: bracket
(0.05 mm) + the soft-contact CoM shift at rest (measured, < 0.05 mm) + the detection delay (a body
just past the boundary needs a finite excess to move 1 mm within ``watch_time``: < 0.05 mm for
tipping, which grows exponentially, and for sliding at these accelerations) + the rolling contact
shift at the onset (0.1 mm, above). The bound used is therefore **1 mm**, the same as for point
feet, with the budget above a factor of four below it; rays beyond it are reported, not hidden.

Where simulator and prediction part (measured by ``examples/09_go2_experiment.py``)
-----------------------------------------------------------------------------------
Tip-overs agree to +0.03..+0.14 mm, always just outside. Slip onsets can start inside: the region
is where *some* balancing forces exist, and with four feet (or three and internal forces) the
forces are statically indeterminate; MuJoCo's compliant contacts choose their own distribution
(``RobotTrial.forces``, ``friction_use``), which near a slip boundary can put several feet at the
friction limit before the predicted boundary. How early depends on MuJoCo's contact impedance
(up to 2.3 mm at 0.99, up to 13 mm at 0.999), whereas tip-overs do not; see ``docs/robots.md``.

Protocol per ray (:func:`robot_experiment`)
-------------------------------------------
Trials at ``0.97`` and ``1.03`` of the predicted distance (expected: at rest, then moving; if not,
the bracket is widened so nothing relies on the prediction), then bisection to ``refine_tol``.
The onset motion is the one of the moving trial closest to the boundary. It is compared with the
prediction at the crossing: for numeric regions (four feet) the labels (``lift`` / ``slide`` /
``stick``, as ``SupportPoint`` labels them) of the witness forces at the crossing, interpolated
between the two support points (vertices) of the edge crossed; for analytic regions (tame tripods)
the motion of the piece hit. A crossing within ``junction_tol`` of a support point with other
labels, or of another piece, also accepts that neighbour's motion (``match_or_neighbour``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _polygon
from ..errors import InputError
from .predict import _edge_normal, _polyline_distance, _ray_polygon_distance, _twist_prediction
from .robot_model import (
    GO2_FEET,
    GO2_PLATES,
    SIM_DEFAULTS,
    LockedRobot,
    RobotStance,
    RobotTrial,
    bend_legs,
    build_robot_xml,
    foot_contact,
    locked_robot,
    payload_position,
    robot_stance,
    simulate_robot,
)

__all__ = [
    "GO2_FEET",
    "GO2_PLATES",
    "SIM_DEFAULTS",
    "LockedRobot",
    "RobotStance",
    "RobotTrial",
    "locked_robot",
    "bend_legs",
    "foot_contact",
    "robot_stance",
    "payload_position",
    "build_robot_xml",
    "simulate_robot",
    "RobotRay",
    "RobotExperiment",
    "predict_crossing",
    "robot_experiment",
    "go2_study",
]


# -- prediction -------------------------------------------------------------------------------


def _motion_of_piece(piece, k: int) -> dict:
    lift = sorted(int(i) for i in piece.motion.get("lift", []))
    slide = sorted(int(i) for i in piece.motion.get("slide", []))
    return {"lift": lift, "slide": slide, "stay": [i for i in range(k) if i not in lift and i not in slide]}


def _motion_of_vertex(v) -> dict:
    return {"lift": sorted(int(i) for i in v.lift), "slide": sorted(int(i) for i in v.slide), "stay": sorted(int(i) for i in v.stick)}


def _type_of(motion: dict, k: int) -> str:
    """A name by the numbers of contacts: ``"tip: 2 roll"`` (some lift, none slides), ``"slip: 1 roll 2 slide"``."""
    n_lift, n_slide = len(motion["lift"]), len(motion["slide"])
    n_roll = k - n_lift - n_slide
    if n_slide == 0:
        return f"{n_roll} roll"
    return f"{n_roll} roll {n_slide} slide"


def predict_crossing(region, start, direction, *, junction_tol: float = 1e-3, label_fraction: float | None = None) -> dict:
    """Where a ray from ``start`` leaves the predicted region, and the onset motion expected there.

    The motion is the analytic piece's (when the region has typed pieces), else the labels of the
    support point (vertex) nearest to the crossing.

    Returns
    -------
    dict
        ``distance`` [m], ``xy`` (2,), ``type`` (the piece's type, or for vertices e.g.
        ``"2 roll"`` / ``"1 roll 2 slide"``), ``motion`` (``{"lift", "slide", "stay"}``, 0-based),
        ``alternatives`` (motions of other pieces or vertices within ``junction_tol`` of the
        crossing: a junction, where either neighbour's onset is expected), and the onset twist's
        prediction as in :func:`poise.sim.predict_along_ray` (``twist``, ``twist_motion``,
        ``twist_seen_motion``: the zero-force feet moved as the twist moves them, labelled with the
        simulator's marker rule when ``label_fraction`` is given).
    """
    start = np.asarray(start, dtype=float)
    u = np.asarray(direction, dtype=float)
    k = region.contacts.k
    dist = _ray_polygon_distance(region.inner, start, u)
    hit = start + dist * u
    pieces = tuple(getattr(region, "pieces", ()) or ())
    if pieces:
        d = np.array([_polyline_distance(p.points, hit) for p in pieces])
        best = int(np.argmin(d))
        motion = _motion_of_piece(pieces[best], k)
        alts = [_motion_of_piece(pieces[i], k) for i in np.flatnonzero(d <= junction_tol) if i != best]
        kind = pieces[best].type
        twist_at, twist_kw = pieces[best], {"xy": hit}
    else:
        # the crossing lies on the inner polygon's edge between two support points; their witness
        # forces, interpolated, are a witness at the crossing (forces -> CoM is linear for unit
        # weight, eq. 5), labelled as the support points are
        from .._conic import label_forces
        from ..projection import LABEL_TOL_LIFT, LABEL_TOL_SLIDE

        verts = tuple(region.vertices)
        xy = np.array([v.xy for v in verts])
        best, arg = np.inf, (0, 0.0)
        for a in range(len(verts)):
            b = (a + 1) % len(verts)
            ab = xy[b] - xy[a]
            t = float(np.clip((hit - xy[a]) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0))
            dist_ab = float(np.linalg.norm(xy[a] + t * ab - hit))
            if dist_ab < best:
                best, arg = dist_ab, (a, t)
        a, t = arg
        b = (a + 1) % len(verts)
        forces = (1 - t) * np.asarray(verts[a].forces) + t * np.asarray(verts[b].forces)
        lift, slide, stick = label_forces(region.contacts, forces, tol_lift=LABEL_TOL_LIFT, tol_slide=LABEL_TOL_SLIDE)
        motion = {"lift": sorted(lift), "slide": sorted(slide), "stay": sorted(stick)}
        alts = [_motion_of_vertex(verts[i]) for i in (a, b) if np.linalg.norm(xy[i] - hit) <= junction_tol]
        kind = _type_of(motion, k)
        twist_at, twist_kw = forces, {"active": {"lift": sorted(lift), "slide": sorted(slide), "roll": sorted(stick)}}
    uniq = []
    for m in alts:
        if m != motion and m not in uniq:
            uniq.append(m)
    out = {"distance": dist, "xy": hit, "type": kind, "motion": motion, "alternatives": tuple(uniq),
           "sliding_directions": {}}
    _twist_prediction(out, region.contacts, twist_at, label_fraction, direction=_edge_normal(region.inner, hit),
                      **twist_kw)
    return out


def _sets(m: dict):
    return frozenset(m["lift"]), frozenset(m["slide"])


# -- the protocol -----------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RobotRay:
    """One ray: the prediction, the two acceptance trials, and the critical CoM found by bisection.

    Attributes
    ----------
    angle : float
        [rad], counter-clockwise from x.
    predicted_distance : float
        Start to the predicted boundary [m].
    predicted : dict
        :func:`predict_crossing`'s answer.
    rest_inside, moved_outside : RobotTrial
        Trials at ``bracket[0]`` and ``bracket[1]`` of the predicted distance.
    critical_distance, critical_width : float
        Midpoint and width of the final rest/moving bracket [m].
    onset : RobotTrial
        The moving trial nearest to the boundary; its motion is the one seen.
    n_trials : int
    """

    angle: float
    predicted_distance: float
    predicted: dict
    rest_inside: RobotTrial
    moved_outside: RobotTrial
    critical_distance: float
    critical_width: float
    onset: RobotTrial
    n_trials: int

    @property
    def error(self) -> float:
        """``critical_distance - predicted_distance`` [m]."""
        return self.critical_distance - self.predicted_distance

    @property
    def match(self) -> bool:
        """The feet seen lifting and sliding at the onset are the predicted ones."""
        return _sets(self.onset.motion) == _sets(self.predicted["motion"])

    @property
    def match_or_neighbour(self) -> bool:
        """``match``, or the crossing is at a junction and the motion is a neighbour's."""
        return self.match or any(_sets(self.onset.motion) == _sets(m) for m in self.predicted["alternatives"])

    @property
    def match_twist(self) -> bool:
        """The feet seen lifting and sliding are the predicted ones, the zero-force feet moved as
        the onset twist moves them and labelled with the simulator's marker rule (the active set's
        prediction where no twist applies); see :func:`poise.sim.predict_along_ray`."""
        seen = self.predicted.get("twist_seen_motion") or self.predicted["motion"]
        return _sets(self.onset.motion) == _sets(seen)

    def to_dict(self, feet=None) -> dict:
        def names(m):
            return {key: [feet[i] if feet else int(i) for i in val] for key, val in m.items()}

        def num(v):
            return float(v) if math.isfinite(v) else None

        return {
            "ray_deg": float(np.degrees(self.angle)),
            "predicted_distance": num(self.predicted_distance),
            "predicted_type": self.predicted["type"],
            "predicted_motion": names(self.predicted["motion"]),
            "alternatives": [names(m) for m in self.predicted["alternatives"]],
            "rest_inside": bool(self.rest_inside.at_rest),
            "moved_outside": bool(self.moved_outside.moved),
            "critical_distance": num(self.critical_distance),
            "critical_width": num(self.critical_width),
            "error": num(self.error),
            "seen_motion": names(self.onset.motion),
            "match": bool(self.match),
            "match_or_neighbour": bool(self.match_or_neighbour),
            "twist_status": None if self.predicted.get("twist") is None else self.predicted["twist"].status,
            "twist_seen_motion": None if self.predicted.get("twist_seen_motion") is None
            else names(self.predicted["twist_seen_motion"]),
            "match_twist": bool(self.match_twist),
            "com_shift_at_rest": float(np.linalg.norm(self.rest_inside.com_shift)),
            "rest_forces_per_weight": (np.asarray(self.rest_inside.forces) / self.rest_inside.weight).tolist(),
            "rest_friction_use": [num(v) for v in self.rest_inside.friction_use],
            "n_trials": int(self.n_trials),
        }


@dataclass(frozen=True, eq=False)
class RobotExperiment:
    """All rays of one stance.

    Attributes
    ----------
    stance : RobotStance
    region : Region
    start : ndarray, shape (2,)
    rays : tuple of RobotRay
    params : dict
    """

    stance: RobotStance
    region: object
    start: np.ndarray
    rays: tuple
    params: dict = field(default_factory=dict)

    @property
    def summary(self) -> dict:
        """Counts and critical-CoM error statistics (distances in metres)."""
        r = self.rays
        err = np.array([abs(x.error) for x in r]) if r else np.zeros(0)
        finite = err[np.isfinite(err)]
        bound = self.params.get("bound", 1e-3)
        return {
            "stance": self.stance.name,
            "region_method": getattr(self.region, "method", "?"),
            "rays": len(r),
            "rest_inside": int(sum(x.rest_inside.at_rest for x in r)),
            "moved_outside": int(sum(x.moved_outside.moved for x in r)),
            "median_abs_error": float(np.median(finite)) if len(finite) else float("nan"),
            "max_abs_error": float(err.max()) if len(err) else float("nan"),
            "within_bound": int(sum(e <= bound for e in err)),
            "bound": float(bound),
            "motion_match": int(sum(x.match for x in r)),
            "motion_match_or_neighbour": int(sum(x.match_or_neighbour for x in r)),
            "motion_match_twist": int(sum(x.match_twist for x in r)),
            "max_com_shift_at_rest": float(max((np.linalg.norm(x.rest_inside.com_shift) for x in r), default=float("nan"))),
            "trials": int(sum(x.n_trials for x in r)),
        }

    def to_dict(self) -> dict:
        c = self.stance.contacts
        return {
            "stance": self.stance.name,
            "feet": list(self.stance.feet),
            "contacts": {"points": c.points.tolist(), "normals": c.normals.tolist(), "mu": c.mu.tolist()},
            "robot_mass": self.stance.body.mass,
            "robot_com": self.stance.body.com.tolist(),
            "region": {"method": getattr(self.region, "method", "?"), "area": float(self.region.area), "inner": self.region.inner.tolist()},
            "start": self.start.tolist(),
            "summary": self.summary,
            "rays": [x.to_dict(self.stance.feet) for x in self.rays],
            "params": self.params,
        }


def robot_experiment(
    stance: RobotStance,
    *,
    rays: int = 8,
    first_angle: float = 0.0,
    region=None,
    bracket=(0.97, 1.03),
    refine_tol: float = 1e-4,
    bound: float = 1e-3,
    junction_tol: float = 1e-3,
    sim_options: dict | None = None,
    progress=None,
) -> RobotExperiment:
    """Move the payload along rays from the region's centroid; compare the critical CoM and onset with the prediction.

    Parameters
    ----------
    stance : RobotStance
    rays : int
        Evenly spaced rays.
    first_angle : float
        [rad].
    region : Region, optional
        Default ``poise.region(stance.contacts)`` (analytic for tame tripods, numeric otherwise).
    bracket : (float, float)
        Fractions of the predicted distance simulated first (expected at rest, then moving).
    refine_tol : float
        Width of the final bracket [m].
    bound : float
        The stated critical-CoM bound [m] (see the module docstring), counted in the summary.
    junction_tol : float
        See :func:`predict_crossing` [m].
    sim_options : dict, optional
        For :func:`simulate_robot`.
    progress : callable, optional
        ``progress(index, rays, ray)`` after each ray.

    Returns
    -------
    RobotExperiment
    """
    import poise

    if int(rays) != rays or rays < 1:
        raise InputError(f"rays must be a positive integer, got {rays!r}")
    lo_frac, hi_frac = (float(v) for v in bracket)
    if not 0 < lo_frac < 1 < hi_frac:
        raise InputError(f"bracket must be (a, b) with 0 < a < 1 < b, got {bracket!r}")
    if region is None:
        region = poise.region(stance.contacts)
    if region.status != "bounded":
        raise InputError(f"the predicted region is {region.status}: the experiment needs a bounded region")
    start = _polygon.centroid(region.inner)
    opts = dict(sim_options or {})
    out = []
    for index in range(int(rays)):
        angle = first_angle + 2 * np.pi * index / rays
        u = np.array([np.cos(angle), np.sin(angle)])
        pred = predict_crossing(region, start, u, junction_tol=junction_tol,
                                label_fraction={**SIM_DEFAULTS, **opts}["label_fraction"])
        rho = pred["distance"]
        n = 0

        def run(s, u=u):
            nonlocal n
            n += 1
            return simulate_robot(stance, start + s * u, **opts)

        inside, outside = run(lo_frac * rho), run(hi_frac * rho)
        lo, lo_t, hi, hi_t = lo_frac * rho, inside, hi_frac * rho, outside
        while lo_t.moved and lo > 0.05 * rho:  # moved already inside: widen inward
            hi, hi_t = lo, lo_t
            lo = lo - 0.1 * rho
            lo_t = run(lo)
        while hi_t.at_rest and hi < 2.0 * rho:  # still at rest beyond: widen outward
            lo, lo_t = hi, hi_t
            hi = hi + 0.1 * rho
            hi_t = run(hi)
        if lo_t.moved or hi_t.at_rest:
            crit, width, onset = float("nan"), float("inf"), hi_t
        else:
            onset = hi_t
            while hi - lo > refine_tol:
                m = 0.5 * (lo + hi)
                t = run(m)
                if t.at_rest:
                    lo = m
                else:
                    hi, onset = m, t
            crit, width = 0.5 * (lo + hi), hi - lo
        ray = RobotRay(float(angle), float(rho), pred, inside, outside, float(crit), float(width), onset, n)
        out.append(ray)
        if progress is not None:
            progress(index, int(rays), ray)
    params = {
        "rays": int(rays),
        "first_angle": float(first_angle),
        "bracket": [lo_frac, hi_frac],
        "refine_tol": float(refine_tol),
        "bound": float(bound),
        "junction_tol": float(junction_tol),
        "sim": {**SIM_DEFAULTS, **opts},
    }
    return RobotExperiment(stance, region, start, tuple(out), params)


def go2_study(*, rays: int = 8, sim_options: dict | None = None, progress=None, stances=None) -> list:
    """The Go2 study: the four-foot stance and each crawl tripod (one foot lifted), on :data:`GO2_PLATES`.

    Parameters
    ----------
    rays : int
        Rays per stance.
    stances : sequence of (str or None), optional
        Which feet to lift (``None``: four feet); default ``[None, *GO2_FEET]``.

    Returns
    -------
    list of RobotExperiment
    """
    lifts = [None, *GO2_FEET] if stances is None else list(stances)
    results = []
    for lift in lifts:
        st = robot_stance("go2", "standing", GO2_PLATES, lift=lift)
        results.append(robot_experiment(st, rays=rays, sim_options=sim_options, progress=progress))
    return results
