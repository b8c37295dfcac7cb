"""Terrain: height maps and triangle meshes, queried under each foot for a point and a normal.

A terrain answers, at horizontal positions ``(x, y)`` [m], the ground's height and its unit normal
(out of the ground, ``n_z > 0``); :meth:`Terrain.contacts` turns feet positions into
:class:`~poise.Contacts`. This is an adapter: every result of poise then comes from the contacts.

- :class:`HeightMap`: a regular grid of heights, interpolated bicubically (default, continuous
  normals) or bilinearly; normals from the interpolant's gradient, ``n = (-h_x, -h_y, 1) / |.|``.
- :class:`Mesh`: a triangle mesh, cast from above: the highest face over ``(x, y)`` gives the point
  and that face's normal. :meth:`Mesh.load` reads STL/OBJ/PLY files through trimesh (extra
  ``terrain``); building a mesh from arrays needs nothing beyond numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .contacts import Contacts, _as_float_array
from .errors import InputError, MissingExtraError

__all__ = ["Terrain", "HeightMap", "Mesh", "load_terrain"]


def _xy(feet_xy) -> np.ndarray:
    xy = _as_float_array("feet_xy", feet_xy, "(k, 2)")
    if xy.shape == (2,):
        xy = xy[None]
    if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) == 0:
        raise InputError(f"feet_xy must have shape (k, 2) (horizontal positions [m]), got {xy.shape}")
    if not np.isfinite(xy).all():
        raise InputError(f"feet_xy must be finite, got {xy.tolist()}")
    return xy


class Terrain:
    """Base class: a surface ``z = h(x, y)`` queried for points and normals."""

    def query(self, feet_xy):
        """Ground points and normals under horizontal positions.

        Parameters
        ----------
        feet_xy : array_like, shape (k, 2)
            Horizontal positions [m].

        Returns
        -------
        points : ndarray, shape (k, 3)
            ``(x, y, h(x, y))`` [m].
        normals : ndarray, shape (k, 3)
            Unit normals out of the ground (``n_z > 0``).

        Raises
        ------
        InputError
            A position outside the terrain.
        """
        xy = _xy(feet_xy)
        z, n = self._query(xy)
        return np.column_stack([xy, z]), n

    def height(self, feet_xy) -> np.ndarray:
        """Ground heights under horizontal positions, shape (k,) [m]."""
        return self.query(feet_xy)[0][:, 2]

    def normal(self, feet_xy) -> np.ndarray:
        """Unit ground normals under horizontal positions, shape (k, 3)."""
        return self.query(feet_xy)[1]

    def contacts(self, feet_xy, mu, *, name: str = "") -> Contacts:
        """The stance of feet at these horizontal positions: ground points, ground normals, ``mu``.

        Parameters
        ----------
        feet_xy : array_like, shape (k, 2)
            Horizontal foot positions [m].
        mu : float or array_like of shape (k,)
            Friction coefficients [-].
        name : str, optional

        Returns
        -------
        Contacts
        """
        points, normals = self.query(feet_xy)
        return Contacts(points, normals, mu, name=name)

    def _query(self, xy):  # pragma: no cover - abstract
        raise NotImplementedError


@dataclass(frozen=True, eq=False)
class HeightMap(Terrain):
    """A height map: ``heights[i, j]`` is the ground's height at ``origin + (i dx, j dy)``.

    Parameters
    ----------
    heights : array_like, shape (nx, ny)
        Heights [m]; the first index runs along ``x`` and the second along ``y``
        (``np.meshgrid(xs, ys, indexing="ij")`` order; an image whose rows are ``y`` is its transpose).
    spacing : float or (float, float)
        Grid spacing ``dx`` (and ``dy``) [m], > 0.
    origin : (float, float), optional
        World position of ``heights[0, 0]`` [m], default ``(0, 0)``.
    interpolation : {"bicubic", "bilinear"}, optional
        ``"bicubic"`` (default): an interpolating cubic spline, continuous normals (needs at least
        4 samples along each axis). ``"bilinear"``: follows the samples without overshoot (better
        for steps), but normals jump across grid lines.

    Raises
    ------
    InputError
        Bad shapes, a non-finite height, a spacing that is not positive, too few samples.

    Examples
    --------
    >>> import numpy as np, poise
    >>> x = np.arange(5) * 0.1
    >>> hm = poise.terrain.HeightMap(np.add.outer(0.5 * x, 0 * x), spacing=0.1)  # a 26.6 deg ramp
    >>> np.round(hm.normal([[0.2, 0.2]]), 4).tolist() == [[-0.4472, 0.0, 0.8944]]
    True
    """

    heights: np.ndarray = field(repr=False)
    spacing: object
    origin: object = (0.0, 0.0)
    interpolation: str = "bicubic"
    _spline: object = field(init=False, repr=False)

    def __post_init__(self):
        h = _as_float_array("heights", self.heights, "(nx, ny)")
        if h.ndim != 2:
            raise InputError(f"heights must be a 2-D array of shape (nx, ny), got shape {h.shape}")
        if not np.isfinite(h).all():
            i, j = np.argwhere(~np.isfinite(h))[0]
            raise InputError(f"heights[{i}, {j}] = {h[i, j]} is not finite: fill holes in the map first")
        sp = _as_float_array("spacing", self.spacing, "() or (2,)")
        sp = np.full(2, float(sp)) if sp.ndim == 0 else sp
        if sp.shape != (2,) or not np.isfinite(sp).all() or (sp <= 0).any():
            raise InputError(f"spacing must be a number or two numbers > 0 [m], got {self.spacing!r}")
        org = _as_float_array("origin", self.origin, "(2,)")
        if org.shape != (2,) or not np.isfinite(org).all():
            raise InputError(f"origin must be two finite numbers [m], got {self.origin!r}")
        if self.interpolation not in ("bicubic", "bilinear"):
            raise InputError(f"interpolation must be 'bicubic' or 'bilinear', got {self.interpolation!r}")
        order = 3 if self.interpolation == "bicubic" else 1
        if min(h.shape) < order + 1:
            raise InputError(
                f"a {self.interpolation} height map needs at least {order + 1} samples along each axis, got {h.shape}"
            )
        spline = None
        if order == 3:
            from scipy.interpolate import RectBivariateSpline

            xs = org[0] + sp[0] * np.arange(h.shape[0])
            ys = org[1] + sp[1] * np.arange(h.shape[1])
            spline = RectBivariateSpline(xs, ys, h, kx=3, ky=3, s=0)
        for arr in (h, sp, org):
            arr.setflags(write=False)
        object.__setattr__(self, "heights", h)
        object.__setattr__(self, "spacing", sp)
        object.__setattr__(self, "origin", org)
        object.__setattr__(self, "_spline", spline)

    @property
    def extent(self) -> np.ndarray:
        """``[[x_min, x_max], [y_min, y_max]]`` [m]."""
        far = self.origin + self.spacing * (np.array(self.heights.shape) - 1)
        return np.column_stack([self.origin, far])

    @classmethod
    def load(cls, path, spacing, origin=(0.0, 0.0), interpolation: str = "bicubic") -> HeightMap:
        """A height map from a ``.npy`` file (a 2-D float array, see the class for its layout)."""
        from pathlib import Path

        p = Path(path)
        if not p.is_file():
            raise InputError(f"height map file {str(p)!r} does not exist")
        if p.suffix.lower() != ".npy":
            raise InputError(f"{p}: a height map must be a .npy file (numpy.save of a 2-D array), got {p.suffix!r}")
        try:
            heights = np.load(p, allow_pickle=False)
        except (ValueError, OSError) as exc:
            raise InputError(f"{p}: not a readable .npy array: {exc}") from None
        return cls(heights, spacing, origin, interpolation)

    def _query(self, xy):
        ext = self.extent
        # a rounding-level tolerance so that the map's own corners are inside
        slack = 1e-9 * self.spacing
        out = (xy < ext[:, 0] - slack) | (xy > ext[:, 1] + slack)
        if out.any():
            i = int(np.flatnonzero(out.any(axis=1))[0])
            raise InputError(
                f"position {xy[i].tolist()} is outside the height map, which covers x in "
                f"[{ext[0, 0]:g}, {ext[0, 1]:g}] and y in [{ext[1, 0]:g}, {ext[1, 1]:g}] m"
            )
        x = np.clip(xy[:, 0], *ext[0])
        y = np.clip(xy[:, 1], *ext[1])
        if self._spline is None:
            z, hx, hy = self._bilinear(x, y)
        else:
            z = self._spline.ev(x, y)
            hx = self._spline.ev(x, y, dx=1)
            hy = self._spline.ev(x, y, dy=1)
        n = np.column_stack([-hx, -hy, np.ones_like(hx)])
        return z, n / np.linalg.norm(n, axis=1, keepdims=True)


    def _bilinear(self, x, y):
        """Height and gradient of the bilinear interpolant (FITPACK gives no first derivative at order 1)."""
        h = self.heights
        u = (x - self.origin[0]) / self.spacing[0]
        v = (y - self.origin[1]) / self.spacing[1]
        i = np.clip(np.floor(u).astype(int), 0, h.shape[0] - 2)
        j = np.clip(np.floor(v).astype(int), 0, h.shape[1] - 2)
        t, s = u - i, v - j
        h00, h10, h01, h11 = h[i, j], h[i + 1, j], h[i, j + 1], h[i + 1, j + 1]
        z = (1 - t) * (1 - s) * h00 + t * (1 - s) * h10 + (1 - t) * s * h01 + t * s * h11
        hx = ((1 - s) * (h10 - h00) + s * (h11 - h01)) / self.spacing[0]
        hy = ((1 - t) * (h01 - h00) + t * (h11 - h10)) / self.spacing[1]
        return z, hx, hy


@dataclass(frozen=True, eq=False)
class Mesh(Terrain):
    """A triangle-mesh terrain, cast from above.

    Parameters
    ----------
    vertices : array_like, shape (v, 3)
        Vertex positions [m].
    faces : array_like of int, shape (f, 3)
        Vertex indices of each triangle. Winding does not matter: the normal is oriented up.

    Notes
    -----
    A vertical ray from above ``(x, y)`` meets the highest face whose horizontal projection
    contains ``(x, y)``; the point is there and the normal is that face's. Vertical faces are never
    hit. On an edge shared by two faces one of them is taken.
    """

    vertices: np.ndarray = field(repr=False)
    faces: np.ndarray = field(repr=False)
    _tri: np.ndarray = field(init=False, repr=False)
    _normals: np.ndarray = field(init=False, repr=False)
    _boxes: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        v = _as_float_array("vertices", self.vertices, "(v, 3)")
        if v.ndim != 2 or v.shape[1] != 3 or len(v) < 3 or not np.isfinite(v).all():
            raise InputError(f"vertices must be finite with shape (v, 3), v >= 3, got shape {v.shape}")
        try:
            f = np.asarray(self.faces)
        except (TypeError, ValueError):
            raise InputError(f"faces must be integers with shape (f, 3), got {self.faces!r}") from None
        if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0 or f.dtype.kind not in "iu":
            raise InputError(f"faces must be integers with shape (f, 3), got shape {f.shape} of {f.dtype}")
        if f.min() < 0 or f.max() >= len(v):
            raise InputError(f"faces index vertices 0..{len(v) - 1}, got indices {int(f.min())}..{int(f.max())}")
        tri = v[f]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n *= np.where(n[:, 2] < 0, -1.0, 1.0)[:, None]
        norm = np.linalg.norm(n, axis=1)
        keep = n[:, 2] > 1e-12 * np.maximum(norm, 1e-300)  # vertical or degenerate faces are never hit
        if not keep.any():
            raise InputError("the mesh has no face that a vertical ray can hit (all are vertical or degenerate)")
        tri, n = tri[keep], n[keep] / norm[keep, None]
        for arr in (v, f, tri, n):
            arr.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)
        object.__setattr__(self, "_tri", tri)
        object.__setattr__(self, "_normals", n)
        # each face's horizontal bounding box, rows x_min, y_min, x_max, y_max (contiguous rows: a
        # reduction over a length-2 axis of an (f, 2) array is far slower in numpy)
        lo, hi = tri[:, :, :2].min(axis=1), tri[:, :, :2].max(axis=1)
        object.__setattr__(self, "_boxes", np.ascontiguousarray(np.vstack([lo.T, hi.T])))

    @classmethod
    def load(cls, path) -> Mesh:
        """A mesh file (STL, OBJ, PLY, ... anything trimesh reads; extra ``terrain``)."""
        from pathlib import Path

        p = Path(path)
        if not p.is_file():
            raise InputError(f"mesh file {str(p)!r} does not exist")
        try:
            import trimesh
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise MissingExtraError("reading mesh files needs trimesh: pip install poise[terrain]") from exc
        try:
            mesh = trimesh.load(p, force="mesh")
        except Exception as exc:  # trimesh raises many kinds for unreadable files
            raise InputError(f"{p}: not a mesh trimesh can read: {exc}") from None
        if not hasattr(mesh, "faces") or len(mesh.faces) == 0:
            raise InputError(f"{p}: the file holds no triangles")
        return cls(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64))

    def _query(self, xy):
        tri = self._tri
        box = self._boxes
        eps = 1e-12
        z = np.empty(len(xy))
        face = np.empty(len(xy), dtype=int)
        for i, p in enumerate(xy):
            # faces whose horizontal bounding box holds the point, then the barycentric test on those
            cand = np.flatnonzero(
                (box[0] <= p[0] + eps) & (box[1] <= p[1] + eps) & (box[2] >= p[0] - eps) & (box[3] >= p[1] - eps)
            )
            a, b, c = tri[cand, 0], tri[cand, 1], tri[cand, 2]
            d = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
            px, py = p[0] - a[:, 0], p[1] - a[:, 1]
            u = (px * (c[:, 1] - a[:, 1]) - py * (c[:, 0] - a[:, 0])) / d
            w = (py * (b[:, 0] - a[:, 0]) - px * (b[:, 1] - a[:, 1])) / d
            hit = (u >= -eps) & (w >= -eps) & (u + w <= 1 + eps)
            if not hit.any():
                lo_all, hi_all = self.vertices[:, :2].min(axis=0), self.vertices[:, :2].max(axis=0)
                raise InputError(
                    f"position {p.tolist()} is off the mesh: no face lies under it (the mesh spans "
                    f"x in [{lo_all[0]:g}, {hi_all[0]:g}] and y in [{lo_all[1]:g}, {hi_all[1]:g}] m)"
                )
            zs = (a[:, 2] + u * (b[:, 2] - a[:, 2]) + w * (c[:, 2] - a[:, 2]))[hit]
            best = int(np.argmax(zs))  # the highest face: the first one a ray from above meets
            z[i] = zs[best]
            face[i] = cand[hit][best]
        return z, self._normals[face].copy()


def load_terrain(spec: dict, *, base_dir=None, source: str = "terrain") -> Terrain:
    """A terrain from a scene file's ``"terrain"`` entry.

    ``{"heightmap": "file.npy", "spacing": dx or [dx, dy], "origin": [x0, y0], "interpolation":
    "bicubic"}`` (origin and interpolation optional) or ``{"mesh": "file.stl"}``; relative paths are
    resolved from ``base_dir`` (the scene file's folder).
    """
    from pathlib import Path

    if not isinstance(spec, dict):
        raise InputError(f"{source}: 'terrain' must be a mapping with 'heightmap' or 'mesh', got {spec!r}")
    kinds = [k for k in ("heightmap", "mesh") if k in spec]
    if len(kinds) != 1:
        raise InputError(f"{source}: 'terrain' needs exactly one of 'heightmap' or 'mesh', got keys {sorted(spec)}")
    kind = kinds[0]
    allowed = {"heightmap", "spacing", "origin", "interpolation"} if kind == "heightmap" else {"mesh"}
    unknown = set(spec) - allowed
    if unknown:
        raise InputError(f"{source}: terrain has unknown key(s) {sorted(unknown)}; a {kind} terrain has only {sorted(allowed)}")
    file = spec[kind]
    if not isinstance(file, str):
        raise InputError(f"{source}: terrain.{kind} must be a file name, got {file!r}")
    path = Path(file)
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    try:
        if kind == "mesh":
            return Mesh.load(path)
        if "spacing" not in spec:
            raise InputError("a height map needs 'spacing' (the grid step [m], one number or [dx, dy])")
        return HeightMap.load(
            path, spec["spacing"], spec.get("origin", (0.0, 0.0)), spec.get("interpolation", "bicubic")
        )
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
