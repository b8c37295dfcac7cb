"""The contact model: points, normals, friction, tangent frames, and the geometry of a stance.

Conventions (see ``docs/conventions.md``): world frame with ``z`` up, ``e = (0, 0, 1)``; the
normal ``n_i`` of contact ``i`` points out of the terrain into the body; the friction cone is
``C_i = {f : f.n_i >= 0, (f.s_i)^2 + (f.t_i)^2 <= (mu_i f.n_i)^2}`` with ``{s_i, t_i, n_i}`` a
right-handed orthonormal frame (paper eq. 2). The tangent frame is built internally and no result
of poise depends on its choice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._polygon import convex_hull
from .errors import InputError

__all__ = [
    "Contacts",
    "tangent_frames",
    "support_polygon",
    "base_plane",
    "tame_margins",
    "is_tame",
    "quasi_flat",
    "region_inside_support_polygon",
    "support_polygon_inside_region",
]

E_Z = np.array([0.0, 0.0, 1.0])

#: Two contacts closer than this (relative to the stance's size, and at least 1e-9 m) are the same
#: contact given twice: an error, since the model would be singular.
COINCIDENT_TOL = 1e-9


#: Friction coefficients outside ``[MIN_MU, MAX_MU]`` are refused: below 1e-9 the cones are
#: rounding-thin (the conic solvers fail or the regions come out wrong: a "degenerate" region whose
#: vertices the point test rejects was seen at 1e-12), above 1e9 they square to beyond double range
#: in places (1e155 overflowed) and the solvers fail from 1e12 on. 1e3 already means "never slides".
MIN_MU = 1e-9
MAX_MU = 1e9


#: Coordinates beyond this [m] are refused: far beyond any stance, and squared lengths would overflow.
MAX_COORDINATE = 1e9


def _as_float_array(name: str, value, shape_text: str) -> np.ndarray:
    """A float copy of user input (the caller's array is never touched), refusing booleans,
    complex numbers and text rather than silently converting them."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers with shape {shape_text}, got {value!r}") from exc
    if raw.dtype.kind in "bcUS":
        kind = {"b": "booleans", "c": "complex numbers", "U": "text", "S": "text"}[raw.dtype.kind]
        raise InputError(f"{name} must be real numbers with shape {shape_text}, got {kind}: {value!r}")
    try:
        return np.array(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers with shape {shape_text}, got {value!r}") from exc


def tangent_frames(normals: np.ndarray, angle: float | np.ndarray = 0.0):
    """Unit tangents ``s, t`` with ``{s, t, n}`` right-handed orthonormal (``s x t = n``).

    Parameters
    ----------
    normals : ndarray, shape (k, 3)
        Unit normals.
    angle : float or ndarray of shape (k,), optional
        Rotation of ``s`` about ``n`` away from the default choice [rad]. Results of poise do not
        depend on it; it exists so that this independence can be tested.

    Returns
    -------
    s, t : ndarray, shape (k, 3)
    """
    n = np.asarray(normals, dtype=float)
    # Start from the world axis least aligned with n, so the cross product is well conditioned.
    axis = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    s = np.cross(axis, n)
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    t = np.cross(n, s)
    angle = np.broadcast_to(np.asarray(angle, dtype=float), (n.shape[0],))[:, None]
    s, t = np.cos(angle) * s + np.sin(angle) * t, -np.sin(angle) * s + np.cos(angle) * t
    return s, t


@dataclass(frozen=True, eq=False)
class Contacts:
    """Frictional point contacts of a stance, validated at construction.

    Parameters
    ----------
    points : array_like, shape (k, 3)
        Contact positions ``x_i`` in the world frame [m].
    normals : array_like, shape (k, 3)
        Contact normals ``n_i``, out of the terrain into the body. Normalized on input.
    mu : float or array_like of shape (k,)
        Coulomb coefficients ``1e-9 <= mu_i <= 1e9`` [-] (:data:`MIN_MU`, :data:`MAX_MU`), one for all
        contacts or one per contact.
    name : str, optional
        A label carried into results and pictures.
    max_normal_force : float or array_like of shape (k,), optional
        Keyword only. Actuation limits ``f_i . n_i <= max_normal_force[i] * W`` in units of the weight
        ``W`` [-] (``inf`` for an unlimited contact). Default ``None``: no limits. Because the limit is
        a fraction of the weight, the region does not change with ``W``; a limit of ``F_max`` newtons
        is ``F_max / W``, so a heavier body gets a smaller fraction (docs/conventions.md).
    torsional : float or array_like of shape (k,), optional
        Keyword only. Soft-finger contacts: a length ``e_i >= 0`` [m] with
        ``|(f.s_i, f.t_i, tau_i / e_i)| <= mu_i f.n_i``, ``tau_i`` [N m] the torque the contact
        transmits about its normal (``e_i = 0``: a point contact). Default ``None``: point contacts.

    Attributes
    ----------
    points, normals : ndarray, shape (k, 3)
        Read-only copies; ``normals`` has unit rows.
    mu : ndarray, shape (k,)
    max_normal_force, torsional : ndarray of shape (k,) or None
        As given (validated, read-only); ``None`` when not given.
    tangent_s, tangent_t : ndarray, shape (k, 3)
        The internal tangent frame (``s x t = n``).

    Raises
    ------
    InputError
        Empty input, wrong shapes, NaN or inf, a zero normal, ``mu`` outside ``[1e-9, 1e9]``, or two coincident
        contacts. The message says what was received and what is expected.

    Examples
    --------
    >>> import poise
    >>> c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
    >>> c.k, bool(c.is_tame), c.quasi_flat.tolist()
    (3, True, [True, True, True])
    """

    points: np.ndarray
    normals: np.ndarray
    mu: np.ndarray
    name: str = ""
    tangent_s: np.ndarray = field(init=False, repr=False)
    tangent_t: np.ndarray = field(init=False, repr=False)
    _frame_angle: float | np.ndarray = field(default=0.0, repr=False, compare=False)
    max_normal_force: np.ndarray | None = field(default=None, kw_only=True)
    torsional: np.ndarray | None = field(default=None, kw_only=True)

    def __post_init__(self):
        points = _as_float_array("points", self.points, "(k, 3)")
        normals = _as_float_array("normals", self.normals, "(k, 3)")
        if points.ndim == 1 and points.shape == (3,):
            points = points[None, :]
        if normals.ndim == 1 and normals.shape == (3,):
            normals = normals[None, :]
        if points.size == 0:
            raise InputError("no contacts given: points must have shape (k, 3) with k >= 1, got an empty array")
        if points.ndim != 2 or points.shape[1] != 3:
            raise InputError(f"points must have shape (k, 3), got {points.shape}")
        k = points.shape[0]
        if normals.shape != (k, 3):
            raise InputError(f"normals must have shape (k, 3) = ({k}, 3) to match points, got {normals.shape}")
        for label, arr in (("points", points), ("normals", normals)):
            bad = ~np.isfinite(arr).all(axis=1)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise InputError(f"{label}[{i}] = {arr[i].tolist()} is not finite: every coordinate must be a finite number")
        if (np.abs(points) > MAX_COORDINATE).any():
            i = int(np.flatnonzero((np.abs(points) > MAX_COORDINATE).any(axis=1))[0])
            raise InputError(
                f"points[{i}] = {points[i].tolist()} is farther than {MAX_COORDINATE:g} m from the origin: "
                "give positions in metres near the stance"
            )
        # scale each normal by its largest entry first, so huge or tiny inputs normalize cleanly
        big = np.abs(normals).max(axis=1)
        if (big == 0).any():
            i = int(np.flatnonzero(big == 0)[0])
            raise InputError(f"normals[{i}] = {normals[i].tolist()} is zero: each normal needs a direction (it is normalized on input)")
        normals = normals / big[:, None]
        normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
        mu = _as_float_array("mu", self.mu, "() or (k,)")
        if mu.ndim == 0:
            mu = np.full(k, float(mu))
        if mu.shape != (k,):
            raise InputError(f"mu must be a number or have shape (k,) = ({k},), got shape {mu.shape}")
        if not np.isfinite(mu).all() or (mu <= 0).any():
            i = int(np.flatnonzero(~np.isfinite(mu) | (mu <= 0))[0])
            raise InputError(f"mu[{i}] = {float(mu[i])}: every friction coefficient must be a finite number > 0")
        if ((mu < MIN_MU) | (mu > MAX_MU)).any():
            i = int(np.flatnonzero((mu < MIN_MU) | (mu > MAX_MU))[0])
            raise InputError(
                f"mu[{i}] = {float(mu[i])} is outside [{MIN_MU:g}, {MAX_MU:g}], where poise's solvers are accurate: "
                "give a friction coefficient in that range (e.g. 1e-3 for nearly frictionless, 1e3 for never sliding)"
            )
        extent = np.ptp(points, axis=0)
        scale = max(1.0, float(extent.max()))
        # (the horizontal extent of :attr:`scale`, from the same numbers: asked by every region)
        object.__setattr__(self, "_extent_xy", float(extent[:2].max()))
        if k > 1:
            pair = _coincident_pair(points, COINCIDENT_TOL * scale)
            if pair is not None:
                i, j = pair
                raise InputError(
                    f"contacts {i} and {j} coincide (both at {points[i].tolist()}): give each contact once, "
                    "or merge them into one contact"
                )
        limits = _per_contact("max_normal_force", self.max_normal_force, k, lower=0.0, strict=True, allow_inf=True,
                              unit="in units of the weight, e.g. 0.6 (inf for an unlimited contact)")
        tors = _per_contact("torsional", self.torsional, k, lower=0.0, strict=False, allow_inf=False,
                            unit="[m], a length such as 0.01 (0 for a point contact)")
        for arr in (limits, tors):
            if arr is not None:
                arr.setflags(write=False)
        object.__setattr__(self, "max_normal_force", limits)
        object.__setattr__(self, "torsional", tors)
        s, t = tangent_frames(normals, self._frame_angle)
        for arr in (points, normals, mu, s, t):
            arr.setflags(write=False)
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "normals", normals)
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "tangent_s", s)
        object.__setattr__(self, "tangent_t", t)
        object.__setattr__(self, "name", str(self.name))

    # -- construction helpers -------------------------------------------------------------
    @property
    def k(self) -> int:
        """Number of contacts."""
        return self.points.shape[0]

    def with_mu(self, mu) -> Contacts:
        """The same contacts with other friction coefficients (scalar or ``(k,)``)."""
        return Contacts(self.points, self.normals, mu, name=self.name, _frame_angle=self._frame_angle, **self._extras())

    def with_tangent_rotation(self, angle) -> Contacts:
        """The same contacts with the tangent frames turned by ``angle`` [rad] about each normal.

        No result of poise may change; this exists to check that.
        """
        return Contacts(self.points, self.normals, self.mu, name=self.name, _frame_angle=angle, **self._extras())

    def transformed(self, rotation=None, translation=(0.0, 0.0, 0.0)) -> Contacts:
        """Contacts moved rigidly: ``x -> R x + t``, ``n -> R n`` (``R`` a 3x3 rotation, default identity)."""
        rot = np.eye(3) if rotation is None else _as_float_array("rotation", rotation, "(3, 3)")
        if rot.shape != (3, 3) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) or np.linalg.det(rot) < 0:
            raise InputError(f"rotation must be a 3x3 rotation matrix (orthonormal, determinant +1), got {rot.tolist()}")
        translation = _as_float_array("translation", translation, "(3,)")
        if translation.shape != (3,) or not np.isfinite(translation).all():
            raise InputError(f"translation must be 3 finite numbers [m], got {translation.tolist()}")
        return Contacts(
            self.points @ rot.T + np.asarray(translation, dtype=float),
            self.normals @ rot.T,
            self.mu,
            name=self.name,
            **self._extras(),
        )

    def permuted(self, order) -> Contacts:
        """The same contacts relabelled: new contact ``j`` is old contact ``order[j]``.

        ``order`` must be a permutation of ``0 .. k-1`` (InputError otherwise).
        """
        raw = np.asarray(order)
        if raw.dtype.kind not in "iu" or raw.shape != (self.k,) or sorted(raw.tolist()) != list(range(self.k)):
            raise InputError(f"order must be a permutation of 0..{self.k - 1} (each contact index once), got {order!r}")
        order = raw.astype(int)
        extras = {key: None if v is None else v[order] for key, v in self._extras().items()}
        return Contacts(self.points[order], self.normals[order], self.mu[order], name=self.name, **extras)

    def _extras(self) -> dict:
        """The optional per-contact physics (force limits, soft fingers), to carry into copies."""
        return {"max_normal_force": self.max_normal_force, "torsional": self.torsional}

    @property
    def has_force_limits(self) -> bool:
        """Whether some contact has a finite ``max_normal_force``."""
        return self.max_normal_force is not None and bool(np.isfinite(self.max_normal_force).any())

    @property
    def has_torsion(self) -> bool:
        """Whether some contact is a soft finger (``torsional > 0``)."""
        return self.torsional is not None and bool((self.torsional > 0).any())

    @property
    def point_contact_model(self) -> bool:
        """Whether these are plain Coulomb point contacts (no force limits, no soft fingers): the
        model of the paper, for which the analytic boundary and the dedicated solvers apply."""
        return not (self.has_force_limits or self.has_torsion)

    @classmethod
    def from_mujoco(cls, model, data, *, bodies=None, merge_distance: float = 1e-4, name: str = "") -> Contacts:
        """The stance of a MuJoCo simulation's active contacts (extra ``sim``).

        Normals point out of the terrain into the robot whichever geom comes first in MuJoCo's
        pair, ``mu`` is each contact's sliding coefficient, contacts closer than
        ``merge_distance`` [m] merge, and ``bodies`` (names or ids) keeps only the contacts that
        touch them. See :func:`poise.sim.contacts.contacts_from_mujoco` for the details and errors.
        """
        from .sim.contacts import contacts_from_mujoco

        return contacts_from_mujoco(model, data, bodies=bodies, merge_distance=merge_distance, name=name)

    @classmethod
    def from_soles(cls, centers, rotations, half_sizes, mu, *, name: str = "") -> Contacts:
        """Rectangular soles (feet with area) as their four corner contacts each.

        For a flat rigid patch with Coulomb friction (one normal, one ``mu``) this is exact, not an
        approximation: a force ``f`` applied at a point ``p = sum_c w_c p_c`` of the rectangle
        (``w_c >= 0``, ``sum w_c = 1``) has the wrench ``(f, p x f) = sum_c w_c (f, p_c x f)``,
        the corners' wrenches with the same cone (eq. 1, 2), so the patch's wrench set is the one
        of its corners.

        Parameters
        ----------
        centers : array_like, shape (m, 3) or (3,)
            Sole centres in the world frame [m].
        rotations : array_like, shape (m, 3, 3) or (3, 3), or None
            Sole orientations: columns are the sole's length axis, width axis and normal (out of
            the ground into the foot), world frame. ``None``: flat soles along the world axes.
        half_sizes : array_like, shape (m, 2) or (2,)
            Half length and half width of each sole [m], > 0.
        mu : float or array_like of shape (m,)
            Friction coefficient of each sole [-].

        Returns
        -------
        Contacts
            ``4 m`` contacts, sole ``j``'s corners at rows ``4 j .. 4 j + 3`` in the order
            ``(+x, +y), (-x, +y), (-x, -y), (+x, -y)`` of its own axes.

        Examples
        --------
        >>> import poise
        >>> c = poise.Contacts.from_soles([0, 0, 0], None, [0.1, 0.05], mu=0.5)
        >>> c.points[:, :2].tolist()
        [[0.1, 0.05], [-0.1, 0.05], [-0.1, -0.05], [0.1, -0.05]]
        """
        c = _as_float_array("centers", centers, "(m, 3)")
        c = c[None] if c.shape == (3,) else c
        if c.ndim != 2 or c.shape[1] != 3 or len(c) == 0:
            raise InputError(f"centers must have shape (m, 3), got {c.shape}")
        m = len(c)
        if rotations is None:
            r = np.broadcast_to(np.eye(3), (m, 3, 3))
        else:
            r = _as_float_array("rotations", rotations, "(m, 3, 3)")
            r = np.broadcast_to(r, (m, 3, 3)) if r.shape == (3, 3) else r
        if r.shape != (m, 3, 3):
            raise InputError(f"rotations must have shape (m, 3, 3) = ({m}, 3, 3) or (3, 3), got {r.shape}")
        for j in range(m):
            if not np.isfinite(r[j]).all() or not np.allclose(r[j].T @ r[j], np.eye(3), atol=1e-6) or np.linalg.det(r[j]) < 0:
                raise InputError(f"rotations[{j}] must be a rotation matrix (orthonormal columns, determinant +1), got {r[j].tolist()}")
        h = _as_float_array("half_sizes", half_sizes, "(m, 2)")
        h = np.broadcast_to(h, (m, 2)) if h.shape == (2,) else h
        if h.shape != (m, 2):
            raise InputError(f"half_sizes must have shape (m, 2) = ({m}, 2) or (2,), got {h.shape}")
        if not np.isfinite(h).all() or (h <= 0).any():
            raise InputError(f"half_sizes must be finite and > 0 [m], got {h.tolist()}")
        mu_arr = _as_float_array("mu", mu, "() or (m,)")
        mu_arr = np.full(m, float(mu_arr)) if mu_arr.ndim == 0 else mu_arr
        if mu_arr.shape != (m,):
            raise InputError(f"mu must be a number or have shape (m,) = ({m},), got {mu_arr.shape}")
        signs = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
        # corner = centre + sx * hx * X + sy * hy * Y, X and Y the sole's first two axes
        offsets = np.einsum("cs,js,jis->jci", signs, h, r[:, :, :2])
        points = (c[:, None, :] + offsets).reshape(-1, 3)
        normals = np.repeat(r[:, :, 2], 4, axis=0)
        return cls(points, normals, np.repeat(mu_arr, 4), name=name)

    # -- geometry ---------------------------------------------------------------------------
    @property
    def scale(self) -> float:
        """Size of the stance [m]: the largest horizontal extent, or 1 for a single contact."""
        if self.k <= 1:
            return 1.0
        ext = getattr(self, "_extent_xy", None)
        if ext is None:  # (an instance unpickled from before the attribute)
            ext = float(np.ptp(self.points[:, :2], axis=0).max())
        return ext if ext > 0 else 1.0

    @property
    def support_polygon(self) -> np.ndarray:
        """Convex hull of the contacts' horizontal projections, counter-clockwise, shape (p, 2)."""
        return support_polygon(self)

    @property
    def base_plane(self):
        """``(nu, point)`` of the plane through three contacts (``nu . e >= 0``), or ``None``."""
        return base_plane(self)

    @property
    def tame_margins(self):
        """Per-contact margin to tameness [rad] (positive means tame), or ``None``; see :func:`tame_margins`."""
        return tame_margins(self)

    @property
    def is_tame(self):
        """Definition 2 (and its k > 3 extension): ``True``, ``False``, or ``None`` when undefined."""
        return is_tame(self)

    @property
    def quasi_flat(self) -> np.ndarray:
        """Per contact, whether ``e`` lies in its friction cone, shape (k,) bool."""
        return quasi_flat(self)

    @property
    def is_collinear(self) -> bool:
        """Whether all contacts lie on one spatial line (or k <= 2). Unless that line is vertical,
        the region then lies on the line's horizontal projection (a point, a segment or a ray)."""
        return _collinear(self.points)

    def __repr__(self) -> str:  # a short, useful repr instead of the arrays' full text
        label = f" {self.name!r}" if self.name else ""
        return f"<Contacts{label} k={self.k} mu={np.round(self.mu, 4).tolist()}>"


def _per_contact(name: str, value, k: int, *, lower: float, strict: bool, allow_inf: bool, unit: str):
    """A validated per-contact array (k,) from a number or k numbers, or None."""
    if value is None:
        return None
    arr = _as_float_array(name, value, "() or (k,)")
    if arr.ndim == 0:
        arr = np.full(k, float(arr))
    if arr.shape != (k,):
        raise InputError(f"{name} must be a number or have shape (k,) = ({k},), got shape {arr.shape}")
    bad = np.isnan(arr) | (arr < lower) | ((arr <= lower) if strict else False) | (np.isinf(arr) & (not allow_inf))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        rel = ">" if strict else ">="
        raise InputError(f"{name}[{i}] = {float(arr[i])}: every value must be a {'' if allow_inf else 'finite '}number "
                         f"{rel} {lower:g}, {unit}")
    return arr


#: Contacts up to which :func:`_coincident_pair` compares every pair directly (a k x k matrix of
#: at most 64 kB) instead of building a k-d tree: importing ``scipy.spatial`` costs 0.2-0.4 s, which
#: every command line call and every first stance of a process would pay.
_PAIRS_DIRECT_MAX = 64


def _coincident_pair(points: np.ndarray, tol: float):
    """The first pair ``(i, j)``, ``i < j``, in lexicographic order, of points at most ``tol``
    apart, or None.

    Parameters
    ----------
    points : ndarray, shape (k, 3)
        Contact positions [m].
    tol : float
        Distance [m] at or below which two contacts coincide.

    Every pair directly up to :data:`_PAIRS_DIRECT_MAX` points, else a k-d tree (no k x k matrix;
    ``scipy.spatial.cKDTree.query_pairs``, the oracle of the direct test in the tests).
    """
    k = points.shape[0]
    if k <= _PAIRS_DIRECT_MAX:
        d = points[:, None, :] - points[None, :, :]
        close = np.triu(np.sqrt(np.einsum("ijk,ijk->ij", d, d)) <= tol, 1)
        if not close.any():
            return None
        i, j = np.unravel_index(int(np.argmax(close)), close.shape)  # the first in row-major order
        return int(i), int(j)
    from scipy.spatial import cKDTree

    pairs = cKDTree(points).query_pairs(tol, output_type="ndarray")
    if len(pairs) == 0:
        return None
    i, j = sorted(pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))][0].tolist())
    return int(i), int(j)


def _collinear(points: np.ndarray) -> bool:
    """Whether the second singular value of the edges from the first point is at most ``1e-9``
    times the first (or k <= 2)."""
    if points.shape[0] <= 2:
        return True
    if points.shape[0] == 3:  # (in closed form: the analytic route asks this of every tripod)
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = points.tolist()
        ux, uy, uz, vx, vy, vz = bx - ax, by - ay, bz - az, cx - ax, cy - ay, cz - az
        # of the 2 x 3 matrix [u; v]: s0 s1 = |u x v| and s0^2 + s1^2 = |u|^2 + |v|^2
        a2 = (uy * vz - uz * vy) ** 2 + (uz * vx - ux * vz) ** 2 + (ux * vy - uy * vx) ** 2
        s = ux * ux + uy * uy + uz * uz + vx * vx + vy * vy + vz * vz
        s1sq = 2.0 * a2 / (s + math.sqrt(max(s * s - 4.0 * a2, 0.0))) if s > 0 else 0.0
        return bool(math.sqrt(s1sq) <= 1e-9 * max(math.sqrt(max(s - s1sq, 0.0)), 1e-300))
    d = points[1:] - points[0]
    sv = np.linalg.svd(d, compute_uv=False)
    return bool(sv[1] <= 1e-9 * max(sv[0], 1e-300))


def _clearly_not_collinear(points: np.ndarray) -> bool:
    """Whether :func:`_collinear` ``(points)`` is certainly False, without its SVD (a cheap test for
    the per-call checks of :func:`poise.project`; False: not known, ask :func:`_collinear`).

    With ``l0 >= l1 >= l2`` the eigenvalues of ``G = d^T d`` (``d`` the same edges from the first
    point), ``M2 = l0 l1 + l0 l2 + l1 l2 <= 2 l1 trace(G)`` and ``l0 <= trace(G)``, so
    ``(s1 / s0)^2 = l1 / l0 >= M2 / (2 trace(G)^2)``. Where ``M2 > 1e-6 trace(G)^2`` (ten orders
    above its rounding, about ``eps trace(G)^2``) the ratio ``s1 / s0`` is above ``7e-4``, far above
    :func:`_collinear`'s ``1e-9``.
    """
    if points.shape[0] <= 3:
        return points.shape[0] == 3 and not _collinear(points)  # (closed form there)
    d = points[1:] - points[0]
    (a, b, c), (_, e, f), (_, _, g) = (d.T @ d).tolist()
    tr = a + e + g
    if not tr > 0:
        return False
    m2 = (a * e - b * b) + (a * g - c * c) + (e * g - f * f)
    return m2 > 1e-6 * tr * tr


def _require_contacts(contacts, name: str) -> None:
    """Raise :class:`InputError` unless ``contacts`` is a :class:`Contacts` (``name``: the caller)."""
    if not isinstance(contacts, Contacts):
        raise InputError(f"{name}() needs a poise.Contacts (build one with poise.Contacts(points, normals, mu) "
                         f"or poise.scene(name)), got {type(contacts).__name__}")


def support_polygon(contacts: Contacts) -> np.ndarray:
    """Convex hull of the horizontal projections ``x~_i``, counter-clockwise, shape (p, 2) [m].

    Degenerate stances give a segment (two points) or a point (one point).
    """
    _require_contacts(contacts, "support_polygon")
    return convex_hull(contacts.points[:, :2])


def base_plane(contacts: Contacts):
    """The base plane ``Delta`` through three contacts.

    Returns
    -------
    (nu, point) or None
        ``nu`` the unit normal with ``nu . e >= 0``, ``point`` a point of the plane (contact 0);
        ``None`` when ``k != 3`` or the contacts are collinear.
    """
    _require_contacts(contacts, "base_plane")
    if contacts.k != 3 or contacts.is_collinear:
        return None
    return _plane_normal(contacts.points), contacts.points[0].copy()


def _plane_normal(p3: np.ndarray) -> np.ndarray:
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = p3.tolist()
    ux, uy, uz, vx, vy, vz = bx - ax, by - ay, bz - az, cx - ax, cy - ay, cz - az
    nu = [uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx]  # u x v
    norm = math.sqrt(nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2])
    sign = -1.0 if nu[2] < 0 else 1.0
    return np.array([sign * v / norm for v in nu])


def _triplet_margins(points: np.ndarray, normals: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """``90 deg - angle(n_i, nu) - atan(mu_i)`` for the three contacts of one triplet [rad]."""
    nu = _plane_normal(points)
    ang = np.arccos(np.clip(normals @ nu, -1.0, 1.0))
    return np.pi / 2 - ang - np.arctan(mu)


def tame_margins(contacts: Contacts):
    """How far each contact is from breaking tameness [rad].

    For ``k = 3`` (Definition 2): ``90 deg - (angle(n_i, nu) + atan(mu_i))``; the arrangement is
    tame when every margin is positive. For ``k > 3`` (the paper's conclusion): with ``x_1..x_p``
    the contacts at the vertices of the support polygon in order, every triplet
    ``(x_i, x_i+1, x_j)``, ``x_j`` any other contact, must be tame; a contact's margin is the
    smallest over the triplets it belongs to. Triplets that are collinear are skipped.

    Returns
    -------
    ndarray of shape (k,) or None
        ``None`` when tameness is undefined (``k <= 2``, or collinear contacts).
    """
    _require_contacts(contacts, "tame_margins")
    if contacts.k < 3 or contacts.is_collinear:
        return None
    if contacts.k == 3:
        return _triplet_margins(contacts.points, contacts.normals, contacts.mu)
    hull_idx = _hull_indices(contacts.points[:, :2])
    margins = np.full(contacts.k, np.inf)
    p = len(hull_idx)
    for a in range(p):
        i, j = hull_idx[a], hull_idx[(a + 1) % p]
        for m in range(contacts.k):
            if m in (i, j):
                continue
            trip = [i, j, m]
            if _collinear(contacts.points[trip]):
                continue
            mm = _triplet_margins(contacts.points[trip], contacts.normals[trip], contacts.mu[trip])
            margins[trip] = np.minimum(margins[trip], mm)
    if not np.isfinite(margins).all():
        return None
    return margins


def _hull_indices(xy: np.ndarray) -> list[int]:
    hull = convex_hull(xy)
    idx = []
    for v in hull:
        idx.append(int(np.argmin(np.linalg.norm(xy - v, axis=1))))
    return idx


def is_tame(contacts: Contacts):
    """Whether the arrangement is tame: ``True``, ``False``, or ``None`` when undefined."""
    _require_contacts(contacts, "is_tame")
    m = tame_margins(contacts)
    if m is None:
        return None
    return bool((m > 0).all())


def quasi_flat(contacts: Contacts) -> np.ndarray:
    """Per contact, whether ``e`` lies in its friction cone: ``angle(n_i, e) <= atan(mu_i)``.

    Returns
    -------
    ndarray of bool, shape (k,)
    """
    _require_contacts(contacts, "quasi_flat")
    n = contacts.normals
    # e in C_i  <=>  |e_t| <= mu e.n  <=>  sqrt(1 - n_z^2) <= mu n_z
    return (n[:, 2] > 0) & (np.sqrt(np.clip(1 - n[:, 2] ** 2, 0, None)) <= contacts.mu * n[:, 2] * (1 + 1e-12))


def region_inside_support_polygon(contacts: Contacts) -> bool:
    """Prop. 3.1, first half: ``True`` when tameness guarantees ``R~ ⊆ P~``.

    ``False`` means the guarantee does not apply (the region may still lie inside).
    """
    _require_contacts(contacts, "region_inside_support_polygon")
    return bool(is_tame(contacts))


def support_polygon_inside_region(contacts: Contacts) -> bool:
    """Prop. 3.1, second half: ``True`` when every contact is quasi-flat, so ``P~ ⊆ R~``.

    Each quasi-flat contact balances the weight alone with a vertical force, so its whole
    vertical line is feasible and, by convexity, so is the support prism.
    """
    _require_contacts(contacts, "support_polygon_inside_region")
    return bool(quasi_flat(contacts).all())
