"""Results of the virtual experiment: per-ray and whole-run records, CSV and table output."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field

import numpy as np

from ..contacts import Contacts
from .mujoco_model import SimResult, motion_text

CSV_COLUMNS = (
    "x",
    "y",
    "mode",
    "ray_deg",
    "critical_distance",
    "predicted_distance",
    "error",
    "boundary_distance",
    "grid_distance",
    "grid_x",
    "grid_y",
    "predicted_x",
    "predicted_y",
    "predicted_type",
    "predicted_motion",
    "seen_motion",
    "match",
    "direction_error_deg",
    "near_junction",
    "rest_inside",
    "moved_outside",
    "sliding_onset_distance",
    "creep_inside",
    "n_trials",
    "twist_status",
    "twist_motion",
    "match_twist",
    "direction_error_twist_deg",
)


def motion_type(motion: dict) -> str:
    """The boundary type a motion belongs to: a lift is a tip-over (``"two-contact"``), two sliding
    feet an ``"SSI"`` onset, three an ``"SSS"`` one; ``"rest"`` when nothing moved, else ``"other"``."""
    lift = len(motion.get("lift", []))
    slide = len(motion.get("slide", []))
    if lift and not slide:
        return "two-contact"
    if not lift and slide == 3:
        return "SSS"
    if not lift and slide == 2:
        return "SSI"
    if not lift and not slide:
        return "rest"
    return "other"


def _seen_sets(motion: dict):
    return (frozenset(motion.get("lift", [])), frozenset(motion.get("slide", [])))


def _predicted_seen_form(motion: dict, k: int) -> dict:
    """Piece motion ``{"lift", "roll", "slide"}`` -> what a foot marker shows ``{"lift", "slide", "stay"}``."""
    lift = sorted(int(i) for i in motion.get("lift", []))
    slide = sorted(int(i) for i in motion.get("slide", []))
    stay = sorted(i for i in range(k) if i not in lift and i not in slide)
    return {"lift": lift, "slide": slide, "stay": stay}


#: A foot predicted to lift that slides while carrying at most this fraction of the feet's total
#: force at the onset is an unloaded foot dragged along (see :attr:`RayResult.dragged`).
DRAG_LOAD = 0.05


@dataclass(frozen=True, eq=False)
class RayResult:
    """One ray of the experiment.

    Attributes
    ----------
    angle : float
        Ray direction [rad], counter-clockwise from the x axis.
    direction : ndarray, shape (2,)
    predicted_distance : float
        Distance from the start to the predicted boundary (inner polygon) along the ray [m].
    predicted_xy : ndarray, shape (2,)
    predicted_type : str
        Type of the boundary piece hit (``"two-contact"``, ``"SSI"``, ``"SSS"``) or ``"?"``.
    predicted_motion : dict
        ``{"lift": [...], "slide": [...], "stay": [...]}`` expected at the onset (0-based).
    predicted_sliding_directions : dict
        Contact -> unit direction (3,) it is predicted to slide in (analytic pieces only).
    near_junction : bool
        The predicted hit is within ``junction_tol`` of the end of its boundary piece, where the
        onset motion of either neighbouring piece is expected.
    alternative_motions : tuple of dict
        The motions of the neighbouring pieces, when ``near_junction``.
    rest_inside, moved_outside : SimResult
        The trials at ``bracket[0]`` and ``bracket[1]`` times the predicted distance.
    grid_distance : float
        The first step ``n * step`` at which a foot moved (the paper's measurement) [m].
    grid_trial : SimResult
        The trial at that step; its motion is the motion seen.
    critical_distance : float
        Midpoint of the final bracket between resting and moving trials [m].
    critical_width : float
        Width of that bracket [m].
    critical_trial : SimResult
        The moving trial closest to the boundary.
    sliding_onset_distance : float
        Where a rigid-body SSI sliding onset consistent with Coulomb friction first becomes possible
        along the ray (:func:`sliding_onset_distance`; an independent rigid-body computation, not
        the simulator), when that is before the predicted boundary; ``nan`` otherwise [m].
    n_trials : int
        Simulations run for this ray.
    boundary_distance : float
        Signed distance of the critical CoM to the predicted boundary [m] (positive outside).
    twist_status : str
        Status of the onset twist at the predicted hit (:func:`poise.onset_twist`), ``""`` if none
        was computed.
    twist_motion : dict or None
        ``{"lift", "slide", "stay"}`` the onset twist predicts: of the unique consistent twist, or
        of the nearest kinematic twist when the status is ``"inconsistent"``; None without a twist.
        A zero-force foot that twist drags along its plate is predicted to slide.
    twist_sliding_directions : dict
        Contact -> unit slip direction (3,) of that twist.
    twist_seen_motion : dict or None
        :attr:`twist_motion` as the simulator's foot markers label it (:func:`poise.sim.predict.marker_motion`:
        the twist's normal and tangential displacement against the simulator's own
        ``label_fraction``): a foot that leaves its plate at a shallow angle is seen sliding.
    """

    angle: float
    direction: np.ndarray
    start: np.ndarray
    predicted_distance: float
    predicted_xy: np.ndarray
    predicted_type: str
    predicted_motion: dict
    predicted_sliding_directions: dict
    near_junction: bool
    alternative_motions: tuple
    rest_inside: SimResult
    moved_outside: SimResult
    grid_distance: float
    grid_trial: SimResult
    critical_distance: float
    critical_width: float
    critical_trial: SimResult
    sliding_onset_distance: float
    n_trials: int
    boundary_distance: float = float("nan")
    twist_status: str = ""
    twist_motion: dict | None = None
    twist_sliding_directions: dict = field(default_factory=dict)
    twist_seen_motion: dict | None = None

    @property
    def critical_xy(self) -> np.ndarray:
        """The critical CoM [m], shape (2,)."""
        return self.start + self.critical_distance * self.direction

    @property
    def grid_xy(self) -> np.ndarray:
        return self.start + self.grid_distance * self.direction

    @property
    def error(self) -> float:
        """``critical_distance - predicted_distance`` [m] (positive: the body held beyond the prediction)."""
        return self.critical_distance - self.predicted_distance

    @property
    def seen_motion(self) -> dict:
        """The motion at the first moving 1 mm step (the paper's critical event)."""
        return self.grid_trial.motion

    @property
    def seen_type(self) -> str:
        return motion_type(self.seen_motion)

    @property
    def match(self) -> bool:
        """The motion seen is the predicted one (lifting and sliding feet both agree)."""
        return _seen_sets(self.seen_motion) == _seen_sets(self.predicted_motion)

    @property
    def twist_predicted_motion(self) -> dict:
        """The motion the comparison uses: :attr:`twist_seen_motion`, else :attr:`twist_motion`, else
        the active set's."""
        for m in (self.twist_seen_motion, self.twist_motion):
            if m is not None:
                return m
        return self.predicted_motion

    @property
    def match_twist(self) -> bool:
        """The motion seen is :attr:`twist_predicted_motion` (lifting and sliding feet both agree)."""
        return _seen_sets(self.seen_motion) == _seen_sets(self.twist_predicted_motion)

    @property
    def match_twist_kinematic(self) -> bool:
        """The motion seen is :attr:`twist_motion` (a foot with any positive normal speed lifts)."""
        m = self.twist_motion if self.twist_motion is not None else self.predicted_motion
        return _seen_sets(self.seen_motion) == _seen_sets(m)

    @property
    def direction_errors_twist(self) -> dict:
        """Contact -> angle [rad] between the seen slip direction and the twist's, for the
        contacts that both slid and slide under the twist."""
        return self._angles_to(self.twist_sliding_directions)

    def _angles_to(self, directions: dict) -> dict:
        """Contact -> angle [rad] between the seen slip direction and ``directions[contact]``, for
        the contacts seen sliding."""
        out = {}
        for i, d in directions.items():
            foot = self.grid_trial.feet[int(i)]
            if foot.motion == "slide":
                out[int(i)] = float(np.arccos(np.clip(foot.direction @ d, -1.0, 1.0)))
        return out

    @property
    def dragged(self) -> tuple:
        """Feet predicted to lift (zero force at the boundary) that are seen sliding while carrying at
        most :data:`DRAG_LOAD` of the feet's total force at the onset: unloaded feet dragged along
        by the sliding body instead of separating. Whether a zero-force foot separates or stays on
        its plate depends on the body's onset twist, which the active set does not fix: see
        :attr:`match_twist` (on the scenes measured these feet do leave their plates, at a shallow
        angle the foot markers label "slide")."""
        feet = self.grid_trial.feet
        total = sum(float(np.linalg.norm(f.force)) for f in feet) or 1.0
        lift = set(self.predicted_motion.get("lift", []))
        return tuple(
            int(i) for i in self.seen_motion.get("slide", [])
            if int(i) in lift and float(np.linalg.norm(feet[int(i)].force)) <= DRAG_LOAD * total
        )

    @property
    def match_loaded(self) -> bool:
        """``match`` once the :attr:`dragged` feet count as lifted: the feet that carry load move as
        the piece's active set says."""
        if self.match:
            return True
        drag = set(self.dragged)
        if not drag:
            return False
        seen = {key: [i for i in val if not (key == "slide" and i in drag)] for key, val in self.seen_motion.items()}
        seen["lift"] = sorted(set(seen.get("lift", [])) | drag)
        return _seen_sets(seen) == _seen_sets(self.predicted_motion)

    @property
    def direction_errors(self) -> dict:
        """Contact -> angle [rad] between the seen and the predicted sliding direction, for the
        contacts that both slid and were predicted to slide."""
        return self._angles_to(self.predicted_sliding_directions)

    @property
    def match_or_neighbour(self) -> bool:
        """``match``, or the ray hits near a piece junction and the motion is a neighbouring piece's."""
        if self.match:
            return True
        return self.near_junction and any(
            _seen_sets(self.seen_motion) == _seen_sets(m) for m in self.alternative_motions
        )

    def to_dict(self) -> dict:
        def num(v):
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "ray_deg": float(np.degrees(self.angle)),
            "predicted_distance": num(self.predicted_distance),
            "predicted_xy": [float(v) for v in self.predicted_xy],
            "predicted_type": self.predicted_type,
            "predicted_motion": self.predicted_motion,
            "near_junction": bool(self.near_junction),
            "rest_inside": bool(self.rest_inside.at_rest),
            "moved_outside": bool(self.moved_outside.moved),
            "creep_inside": float(self.rest_inside.creep),
            "grid_distance": num(self.grid_distance),
            "critical_distance": num(self.critical_distance),
            "critical_width": num(self.critical_width),
            "critical_xy": [float(v) for v in self.critical_xy],
            "error": num(self.error),
            "boundary_distance": num(self.boundary_distance),
            "seen_motion": {key: [int(i) for i in val] for key, val in self.seen_motion.items()},
            "seen_type": self.seen_type,
            "match": bool(self.match),
            "match_or_neighbour": bool(self.match_or_neighbour),
            "dragged": [int(i) for i in self.dragged],
            "match_loaded": bool(self.match_loaded),
            "direction_errors_deg": {str(i): float(np.degrees(a)) for i, a in self.direction_errors.items()},
            "sliding_onset_distance": num(self.sliding_onset_distance),
            "n_trials": int(self.n_trials),
            "twist_status": self.twist_status,
            "twist_motion": None if self.twist_motion is None
            else {key: [int(i) for i in val] for key, val in self.twist_motion.items()},
            "twist_seen_motion": None if self.twist_seen_motion is None
            else {key: [int(i) for i in val] for key, val in self.twist_seen_motion.items()},
            "match_twist": bool(self.match_twist),
            "match_twist_kinematic": bool(self.match_twist_kinematic),
            "direction_errors_twist_deg": {str(i): float(np.degrees(a)) for i, a in self.direction_errors_twist.items()},
        }


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """All rays of :func:`experiment`, with the prediction they are compared to.

    Attributes
    ----------
    contacts : Contacts
    region : Region
        The predicted region (``poise.region``).
    start : ndarray, shape (2,)
        Where every ray starts [m].
    rays : tuple of RayResult
    params : dict
        The protocol's and the simulator's parameters.
    """

    contacts: Contacts
    region: object
    start: np.ndarray
    rays: tuple
    params: dict = field(default_factory=dict)

    @property
    def summary(self) -> dict:
        """Counts and error statistics over the rays (distances in metres)."""
        rays = self.rays
        err = np.array([abs(r.error) for r in rays]) if rays else np.zeros(0)
        bd = np.array([abs(r.boundary_distance) for r in rays]) if rays else np.zeros(0)
        return {
            "rays": len(rays),
            "rest_inside": int(sum(r.rest_inside.at_rest for r in rays)),
            "moved_outside": int(sum(r.moved_outside.moved for r in rays)),
            "max_abs_error": float(err.max()) if len(err) else float("nan"),
            "median_abs_error": float(np.median(err)) if len(err) else float("nan"),
            "max_abs_boundary_distance": float(bd.max()) if len(bd) else float("nan"),
            "median_abs_boundary_distance": float(np.median(bd)) if len(bd) else float("nan"),
            "within_1mm": int(sum(abs(r.error) <= 1e-3 for r in rays)),
            "motion_match": int(sum(r.match for r in rays)),
            "motion_match_or_neighbour": int(sum(r.match_or_neighbour for r in rays)),
            "motion_match_loaded": int(sum(r.match_loaded for r in rays)),
            "motion_match_twist": int(sum(r.match_twist for r in rays)),
            "motion_match_twist_kinematic": int(sum(r.match_twist_kinematic for r in rays)),
            "max_creep_inside": float(max((r.rest_inside.creep for r in rays), default=float("nan"))),
            "trials": int(sum(r.n_trials for r in rays)),
        }

    def to_dict(self) -> dict:
        return {
            "contacts": {
                "points": np.asarray(self.contacts.points).tolist(),
                "normals": np.asarray(self.contacts.normals).tolist(),
                "mu": np.asarray(self.contacts.mu).tolist(),
                "name": self.contacts.name,
            },
            "start": [float(v) for v in self.start],
            "params": {
                key: (val if not isinstance(val, np.ndarray) else val.tolist()) for key, val in self.params.items()
            },
            "summary": self.summary,
            "rays": [r.to_dict() for r in self.rays],
        }

    def csv_rows(self) -> list[dict]:
        """One row per ray with :data:`CSV_COLUMNS` (lengths in metres)."""
        rows = []
        for r in self.rays:
            cx, cy = r.critical_xy
            gx, gy = r.grid_xy
            rows.append(
                {
                    "x": cx,
                    "y": cy,
                    "mode": r.seen_type,
                    "ray_deg": float(np.degrees(r.angle)),
                    "critical_distance": r.critical_distance,
                    "predicted_distance": r.predicted_distance,
                    "error": r.error,
                    "boundary_distance": r.boundary_distance,
                    "grid_distance": r.grid_distance,
                    "grid_x": gx,
                    "grid_y": gy,
                    "predicted_x": r.predicted_xy[0],
                    "predicted_y": r.predicted_xy[1],
                    "predicted_type": r.predicted_type,
                    "predicted_motion": motion_text(r.predicted_motion, names=True),
                    "seen_motion": motion_text(r.seen_motion, names=True),
                    "match": int(r.match),
                    "direction_error_deg": float(np.degrees(max(r.direction_errors.values())))
                    if r.direction_errors
                    else float("nan"),
                    "near_junction": int(r.near_junction),
                    "rest_inside": int(r.rest_inside.at_rest),
                    "moved_outside": int(r.moved_outside.moved),
                    "sliding_onset_distance": r.sliding_onset_distance,
                    "creep_inside": r.rest_inside.creep,
                    "n_trials": r.n_trials,
                    "twist_status": r.twist_status,
                    "twist_motion": motion_text(r.twist_predicted_motion, names=True),
                    "match_twist": int(r.match_twist),
                    "direction_error_twist_deg": float(np.degrees(max(r.direction_errors_twist.values())))
                    if r.direction_errors_twist
                    else float("nan"),
                }
            )
        return rows


def write_csv(result: ExperimentResult, path_or_file) -> None:
    """Write :meth:`ExperimentResult.csv_rows` as CSV (header :data:`CSV_COLUMNS`; metres).

    The first three columns ``x, y, mode`` are what the Fig. 5 overlay reads: the critical CoM and
    the boundary type its onset motion belongs to.
    """

    def fmt(v):
        if isinstance(v, float):
            return "nan" if not math.isfinite(v) else f"{v:.9g}"
        return v

    own = isinstance(path_or_file, (str, bytes)) or hasattr(path_or_file, "__fspath__")
    fh = open(path_or_file, "w", newline="") if own else path_or_file
    try:
        writer = csv.DictWriter(fh, fieldnames=list(CSV_COLUMNS))
        writer.writeheader()
        for row in result.csv_rows():
            writer.writerow({key: fmt(val) for key, val in row.items()})
    finally:
        if own:
            fh.close()


def format_table(result: ExperimentResult) -> str:
    """A plain-text table, one line per ray (distances in millimetres), and a summary line."""
    out = io.StringIO()
    head = (
        f"{'ray':>5} {'pred mm':>8} {'crit mm':>8} {'err mm':>7} {'grid mm':>7} {'.97':>4} {'1.03':>4}  "
        f"{'predicted':<10} {'twist motion':<24} {'seen motion':<24} {'twist':<5} {'set':<5} {'dir deg':>7} "
        f"{'onset mm':>9}"
    )
    out.write(head + "\n")
    out.write("-" * len(head) + "\n")
    for r in result.rays:
        sc = f"{r.sliding_onset_distance * 1e3:9.3f}" if math.isfinite(r.sliding_onset_distance) else f"{'-':>9}"
        match = "yes" if r.match else ("nbr" if r.match_or_neighbour else "NO")
        tmatch = "yes" if r.match_twist else "NO"
        de = r.direction_errors_twist or r.direction_errors
        dtext = f"{np.degrees(max(de.values())):7.1f}" if de else f"{'-':>7}"
        out.write(
            f"{np.degrees(r.angle):5.0f} {r.predicted_distance * 1e3:8.3f} {r.critical_distance * 1e3:8.3f} "
            f"{r.error * 1e3:+7.3f} {r.grid_distance * 1e3:7.0f} {'rest' if r.rest_inside.at_rest else 'MOVE':>4} "
            f"{'move' if r.moved_outside.moved else 'REST':>4}  {r.predicted_type:<10} "
            f"{motion_text(r.twist_predicted_motion, names=True):<24} {motion_text(r.seen_motion, names=True):<24} "
            f"{tmatch:<5} {match:<5} {dtext} {sc}\n"
        )
    s = result.summary
    out.write(
        f"rays {s['rays']}: at rest at {result.params.get('bracket', (0.97, 1.03))[0]:g} x predicted: {s['rest_inside']}, "
        f"moving at {result.params.get('bracket', (0.97, 1.03))[1]:g} x: {s['moved_outside']}, "
        f"|error| max {s['max_abs_error'] * 1e3:.3f} mm median {s['median_abs_error'] * 1e3:.3f} mm, "
        f"within 1 mm: {s['within_1mm']}, motion matches: {s['motion_match_twist']} with the onset twist "
        f"({s['motion_match_twist_kinematic']} reading any lift speed as a lift), {s['motion_match']} with the active set "
        f"({s['motion_match_or_neighbour']} counting junction neighbours, {s['motion_match_loaded']} counting "
        f"unloaded feet dragged along as lifted), trials {s['trials']}\n"
    )
    return out.getvalue()


# -- prediction ---------------------------------------------------------------------------------
