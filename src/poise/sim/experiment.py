"""The paper's experiment (Sec. 5), run in the simulator and compared ray by ray with the theory.

Protocol (the paper's, with the search made efficient)
------------------------------------------------------
The CoM starts at a point well inside the predicted region (the centroid of its inner polygon) and
is moved outward along rays ``360 / rays`` degrees apart. On the prototype the 4.2 kg slider was
pushed out in 1 mm steps until a foot marker moved. Each :func:`~poise.sim.simulate` trial starts
afresh from rest, so the trial at the ``n``-th step does not depend on the earlier ones, and the
first moving step can be found by bisection over the 1 mm grid instead of walking it:

1. simulate at ``0.97`` and ``1.03`` of the predicted distance (the acceptance test: at rest
   inside, moving outside); if either answer is not the expected one, the bracket is widened by
   doubling until it holds, so the result never relies on the prediction;
2. bisect over the grid ``n * step`` for the first moving step (the paper's measurement, and the
   motion seen there is the paper's "critical event");
3. bisect on between the last resting and the first moving step to ``refine_tol`` (the critical
   CoM reported).

About 12 trials per ray instead of ~70.

Prediction
----------
The predicted boundary is ``poise.region(contacts)``: the distance along the ray to its inner
polygon, and the boundary piece hit. With the analytic method (``region.pieces``, tame tripods) the
piece's ``motion`` gives the expected onset (two-contact: tip-over, the third contact lifts, the
two others roll; SSI: the interior contact rolls, the two others slide; SSS: all three slide). A
bounded numeric region (any number of contacts) is typed first by :func:`poise.pieces.typed_pieces`
(``R0S4``: four contacts slide, and so on), and its pieces are used the same way; only a region
without pieces falls back to the support points' labels (``lift``/``slide``/``stick``) nearest to
the hit. "Roll" and "stick" are both seen as a foot that stays in place. With more than three feet,
a foot the piece lifts (zero force) may stay on its plate and be dragged along by the sliding body:
:attr:`~poise.sim.results.RayResult.dragged` lists those carrying at most 5 % of the load, and
``match_loaded`` counts them as lifted.

The onset twist decides the zero-force feet (:func:`poise.onset_twist`, docs/conventions.md "The onset
twist"): at the hit the rigid twist that keeps rolling feet fixed, sliding feet on their plates
(against their friction where possible) and zero-force feet out of their plates says whether each
zero-force foot lifts, is dragged along its plate or stays; the loaded feet move as the active set
says. That motion is read with the simulator's own marker rule
(:func:`poise.sim.predict.marker_motion`), and ``RayResult.match_twist`` compares it with the motion
seen (``match``, the active set's comparison, is kept beside it). Measured on quadruped-rough at
mu 0.3 (12 rays): every former miss is a zero-force foot that the twist *lifts*, at a shallow angle
(normal speed 0.11-0.18 of the largest displacement rate), and the simulator's foot indeed leaves
its plate, by 0.08-0.18 mm when the fastest foot has moved 1 mm, below the 0.2 mm lift label: it
was never dragged, it was labelled "slide". With the twist 12 of 12 rays match (active set: 8).

Sliding directions at SSS onsets (``benchmarks/onset_directions.py``): no rigid twist slides the
three feet against the static friction forces (status ``inconsistent``), and the rigid-body onset
from rest (:func:`sliding_onsets_all3`) slides them within a few degrees of those directions; the
simulated feet differ from both by up to 40 degrees because the simulator's own friction force does
not oppose its slip: on the feet more than 15 degrees off the prediction, the simulator's mean
friction force is a median 32 degrees off the simulated slip but only 11 degrees off the predicted
friction direction (the feet chatter: zero normal force at about half of the checks).

Where simulator and theory part: SSI pieces on tilted plates
-----------------------------------------------------------
The region is the set of CoM positions for which *some* balancing forces exist (weak stability).
Coulomb friction also requires a *sliding* contact's friction to oppose its slip, and rigid-body
dynamics with Coulomb friction need not have a unique solution (the paper says so in Sec. 4.3).
At an SSI piece the theory expects contact ``k`` to roll in place and ``i, j`` to slide. With
``x_k`` fixed the body can only turn about an axis through ``x_k``, so contact ``i`` slips along
``n_i x (x_i - x_k)``; the friction the statics put at the SSI boundary (eq. 7: the cone's tangent
plane through ``x_k``) has a tangential part that opposes that slip only if
``n_i . (x_i - x_k) = 0`` (for example a horizontal plate level with ``x_k``). When a sliding
contact's plate is tilted that way, a sliding onset that *is* consistent with Coulomb's law can
balance already slightly inside the region: there, staying at rest and starting to slide are both
solutions of the rigid-body problem. MuJoCo's soft contacts always creep a little and often pick
the sliding one, so the simulated critical CoM lies inside the predicted boundary on such rays.
:func:`sliding_onset_distance` computes, independently of MuJoCo (friction locked against the
rigid-body slip of each SSI mode, Newton-Euler from rest), where that sliding solution first
exists; the table prints it beside the simulated distance, and on the paper's scene the two agree
to about 0.04 mm (the sliding solution existing does not force the simulator to take it: on other
stances it sometimes holds on longer). On some such rays the simulated body also slides at ``x_k``
(at a third to a half of the other contacts' rate): the motion seen is then "all three slide",
not the predicted "x_k rolls". :func:`sliding_onsets_all3` searches the onsets in which all three
contacts slide; on the paper's SSS curve they begin exactly at the predicted boundary, as the
simulated ones do.

Not explained yet: on random tripods some SSI and SSS rays start moving up to about 3 mm inside
the predicted boundary where neither rigid-body onset search finds a consistent sliding onset.
The offset does not change with the NoSlip post-processor (so it is not creep) but does change
with the contact impedance (one ray: 45.4 mm at d = 0.99, 43.6 mm at d = 0.999), which points to
MuJoCo's contact model rather than to rigid-body mechanics: on those rays the sliding body
chatters (a contact's normal force drops to zero at a third or more of the checks, often on a foot
carrying only 1-3 % of the weight) and on one of them it slides at a steady ~0.9 mm/s instead of
accelerating. The numbers are in ``benchmarks/results/experiment.json``.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _polygon
from ..contacts import Contacts
from ..errors import InputError
from .mujoco_model import SimResult, simulate

__all__ = [
    "experiment",
    "ExperimentResult",
    "RayResult",
    "format_table",
    "write_csv",
    "predict_along_ray",
    "sliding_onset",
    "sliding_onsets_all3",
    "sliding_onset_distance",
    "motion_type",
]

from .onset import (  # noqa: F401  (re-exported: the module's names before the split)
    _fibonacci_sphere,
    _mode_generators,
    _skew,
    _ssi_modes,
    sliding_onset,
    sliding_onset_distance,
    sliding_onsets_all3,
)
from .predict import (  # noqa: F401
    _nearest_forces,
    _polyline_distance,
    _ray_polygon_distance,
    _slide_directions,
    _vertex_type,
    predict_along_ray,
)
from .results import (  # noqa: F401
    CSV_COLUMNS,
    ExperimentResult,
    RayResult,
    _predicted_seen_form,
    _seen_sets,
    format_table,
    motion_type,
    write_csv,
)


def _signed_boundary_distance(poly: np.ndarray, p: np.ndarray) -> float:
    """Distance from ``p`` to the polygon's boundary, positive outside, negative inside [m]."""
    inside = bool(_polygon.contains(poly, p[None])[0])
    if inside:
        return -float(_polygon.boundary_distance(poly, p[None])[0])
    return float(_polygon.distance_to_polygon(poly, p[None])[0])


# -- the protocol ---------------------------------------------------------------------------------


def experiment(
    contacts: Contacts | None = None,
    *,
    rays: int = 24,
    step: float = 0.001,
    first_angle: float = 0.0,
    start=None,
    region=None,
    bracket=(0.97, 1.03),
    refine_tol: float = 2e-5,
    junction_tol: float = 1e-3,
    max_distance: float | None = None,
    sim_options: dict | None = None,
    progress=None,
) -> ExperimentResult:
    """Run the paper's Sec. 5 protocol in the simulator and compare it with the predicted region.

    Parameters
    ----------
    contacts : Contacts, optional
        The stance; default ``poise.scene("paper-experiment")`` (the prototype's plates, mu 0.26).
    rays : int
        Number of rays, evenly spaced (24: the paper's 15 degrees).
    step : float
        The slider's step [m] (1 mm in the paper).
    first_angle : float
        Direction of the first ray [rad], counter-clockwise from the x axis.
    start : array_like, shape (2,), optional
        Where the rays start [m]; default the centroid of the predicted region's inner polygon.
    region : Region, optional
        The prediction; default ``poise.region(contacts)``.
    bracket : (float, float)
        Fractions of the predicted distance simulated first (expected: at rest, then moving).
    refine_tol : float
        Width of the final bracket around the critical CoM [m]. Default 0.02 mm.
    junction_tol : float
        See :func:`predict_along_ray` [m].
    max_distance : float, optional
        Give up widening a bracket outward beyond this distance [m]; default 3 stance sizes.
    sim_options : dict, optional
        Keyword arguments for :func:`~poise.sim.simulate` (masses, CoM height, contact parameters,
        thresholds). The defaults model the paper's prototype.
    progress : callable, optional
        Called as ``progress(index, rays, ray_result)`` after each ray (for a progress display).

    Returns
    -------
    ExperimentResult

    Raises
    ------
    InputError
        ``rays < 1``, ``step <= 0``, a bracket not like ``0 < a < 1 < b``, a start outside the region,
        or an empty region.
    MissingExtraError
        MuJoCo is not installed (``pip install poise[sim]``).
    """
    import poise

    if contacts is None:
        contacts = poise.scene("paper-experiment")
    if not isinstance(contacts, Contacts):
        raise InputError(f"contacts must be a poise.Contacts, got {type(contacts).__name__}")
    if int(rays) != rays or rays < 1:
        raise InputError(f"rays must be a positive integer, got {rays!r}")
    if not (np.isfinite(step) and step > 0):
        raise InputError(f"step must be a positive length [m], got {step!r}")
    lo_frac, hi_frac = (float(v) for v in bracket)
    if not 0 < lo_frac < 1 < hi_frac:
        raise InputError(f"bracket must be (a, b) with 0 < a < 1 < b, got {bracket!r}")
    if region is None:
        region = poise.region(contacts)
    if region.status == "bounded" and not region.pieces:
        # numeric regions (k != 3, or not tame): type their boundary, so that every ray is compared
        # with the active set of the piece it crosses (issue 15)
        from dataclasses import replace

        from ..pieces import typed_pieces

        region = replace(region, pieces=typed_pieces(region))
    if region.status == "empty" or len(region.inner) < 3:
        raise InputError(f"the predicted region is {region.status}: no experiment can start inside it")
    start = _polygon.centroid(region.inner) if start is None else np.asarray(start, dtype=float)
    if start.shape != (2,) or not bool(region.contains(start[None])[0]):
        raise InputError(f"start must be a point inside the predicted region, got {start!r}")
    if max_distance is None:
        max_distance = 3.0 * contacts.scale
    if region.status == "unbounded" or contacts.is_tame is False:
        import warnings

        from ..errors import PoiseWarning

        warnings.warn(
            f"the stance is {'unbounded' if region.status == 'unbounded' else 'not tame'}: its equilibria may need "
            "internal (squeezing) contact forces, which a body set down unloaded in the simulator does not have, "
            "so the simulated critical positions can fall far inside the predicted region",
            PoiseWarning,
            stacklevel=2,
        )
    opts = dict(sim_options or {})
    from .mujoco_model import DEFAULTS

    label_fraction = float(opts.get("label_fraction", DEFAULTS["label_fraction"]))
    trials = 0

    def run(s: float, u: np.ndarray) -> SimResult:
        nonlocal trials
        trials += 1
        return simulate(contacts, start + s * u, **opts)

    results = []
    for index in range(int(rays)):
        trials = 0
        angle = first_angle + 2 * np.pi * index / rays
        u = np.array([np.cos(angle), np.sin(angle)])
        pred = predict_along_ray(region, start, u, junction_tol=junction_tol, label_fraction=label_fraction)
        rho = pred["distance"]
        inside = run(lo_frac * rho, u)
        outside = run(hi_frac * rho, u)
        known: dict[int, SimResult] = {}  # grid index -> trial
        # bracket on the grid: lo at rest, hi moving (monotone along the ray: R~ is convex)
        lo_s, hi_s = lo_frac * rho, hi_frac * rho
        lo_trial, hi_trial = inside, outside
        while lo_trial.moved and lo_s > step:  # moved already inside: widen inward
            lo_s = lo_s / 2
            lo_trial = run(lo_s, u)
            if lo_trial.moved:
                hi_s, hi_trial = lo_s, lo_trial
        if lo_trial.moved:
            lo_s, lo_trial = 0.0, run(0.0, u)
        while hi_trial.at_rest and hi_s < max_distance:  # at rest beyond: widen outward
            lo_s, lo_trial = hi_s, hi_trial
            hi_s = min(2 * hi_s, max_distance)
            hi_trial = run(hi_s, u)
        if hi_trial.at_rest:
            grid_s, grid_trial = float("inf"), hi_trial
            crit, width, crit_trial = float("inf"), float("inf"), hi_trial
        else:
            # the first moving step of the 1 mm grid, by bisection over the step index: every trial
            # starts afresh from rest, so it does not matter in which order the steps are tried
            n_lo = int(math.floor(lo_s / step + 1e-9))  # at rest (<= lo_s, which rested)
            n_hi = max(int(math.ceil(hi_s / step - 1e-9)), n_lo + 1)  # moving (>= hi_s, which moved)
            while n_hi - n_lo > 1:
                mid = (n_lo + n_hi) // 2
                r = run(mid * step, u)
                known[mid] = r
                if r.at_rest:
                    n_lo = mid
                else:
                    n_hi = mid
            if n_hi not in known:
                known[n_hi] = run(n_hi * step, u)
            grid_s, grid_trial = n_hi * step, known[n_hi]
            if grid_trial.at_rest:  # not monotone at this grid point: fall back to the bracket's end
                grid_s, grid_trial = hi_s, hi_trial
            a = max(n_lo * step, lo_s)
            b = grid_s
            crit_trial = grid_trial
            while b - a > refine_tol:
                m = 0.5 * (a + b)
                r = run(m, u)
                if r.at_rest:
                    a = m
                else:
                    b, crit_trial = m, r
            crit, width = 0.5 * (a + b), b - a
        sc = sliding_onset_distance(contacts, start, u, sim_options=opts) if contacts.k == 3 else float("inf")
        sc = sc if sc < rho * (1 + 1e-6) else float("nan")
        crit_xy = start + crit * u if math.isfinite(crit) else np.full(2, np.nan)
        ray = RayResult(
            angle=float(angle),
            direction=u,
            start=start,
            predicted_distance=float(rho),
            predicted_xy=pred["xy"],
            predicted_type=pred["type"],
            predicted_motion=pred["motion"],
            predicted_sliding_directions=pred["sliding_directions"],
            near_junction=pred["near_junction"],
            alternative_motions=pred["alternatives"],
            rest_inside=inside,
            moved_outside=outside,
            grid_distance=float(grid_s),
            grid_trial=grid_trial,
            critical_distance=float(crit),
            critical_width=float(width),
            critical_trial=crit_trial,
            sliding_onset_distance=float(sc),
            n_trials=trials,
            boundary_distance=_signed_boundary_distance(region.inner, crit_xy) if math.isfinite(crit) else float("nan"),
            twist_status=pred["twist"].status if pred.get("twist") is not None else "",
            twist_motion=pred.get("twist_motion"),
            twist_sliding_directions=pred.get("twist_sliding_directions", {}),
            twist_seen_motion=pred.get("twist_seen_motion"),
        )
        results.append(ray)
        if progress is not None:
            progress(index, int(rays), ray)
    params = {
        "rays": int(rays),
        "step": float(step),
        "first_angle": float(first_angle),
        "bracket": (lo_frac, hi_frac),
        "refine_tol": float(refine_tol),
        "junction_tol": float(junction_tol),
        "region_method": getattr(region, "method", "?"),
        "sim": results[0].rest_inside.params if results else dict(opts),
    }
    return ExperimentResult(contacts=contacts, region=region, start=start, rays=tuple(results), params=params)
