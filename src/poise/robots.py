"""URDF robots through Pinocchio: a configuration and the names of the feet in contact -> a stance.

:func:`stance` loads a robot (a URDF file, or a robot shipped by ``example-robot-data`` such as
``"go2"``, ``"solo12"``, ``"anymal_c"`` or ``"talos"``), runs Pinocchio's forward kinematics at the
configuration ``q``, and returns the feet's contacts, the robot's center of mass and its mass. The
extra ``robots`` (``pin`` and ``example-robot-data``) is needed; both are imported inside the
functions.

Placing the feet on a terrain (the convention of this module, see ``docs/robots.md``): the robot is
translated vertically as a whole so that its feet are, on average, at the terrain's height (the mean
of the feet's heights over the terrain becomes zero); each foot is then taken at the terrain point
straight below or above it, with the terrain's normal there. The horizontal positions of the feet
and of the CoM are the forward kinematics' own; the CoM moves with the base. What each foot moved
(``offsets``) is checked against ``max_offset``, so a configuration that does not fit the terrain
is an error, not a silently different stance.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .contacts import Contacts, _as_float_array
from .errors import InputError, MissingExtraError

__all__ = ["stance", "Stance", "load_robot", "Robot", "ROBOTS"]

#: Robots shipped by example-robot-data: name -> (URDF, SRDF with reference configurations), paths
#: relative to its ``robots`` folder. All have a floating base.
ROBOTS = {
    "go2": ("go2_description/urdf/go2.urdf", "go2_description/srdf/go2.srdf"),
    "go1": ("go1_description/urdf/go1.urdf", "go1_description/srdf/go1.srdf"),
    "a1": ("a1_description/urdf/a1.urdf", "a1_description/srdf/a1.srdf"),
    "b1": ("b1_description/urdf/b1.urdf", "b1_description/srdf/b1.srdf"),
    "solo12": ("solo_description/robots/solo12.urdf", "solo_description/srdf/solo.srdf"),
    "anymal_c": ("anymal_c_simple_description/urdf/anymal.urdf", "anymal_c_simple_description/srdf/anymal.srdf"),
    "hyq": ("hyq_description/robots/hyq_no_sensors.urdf", "hyq_description/srdf/hyq.srdf"),
    "talos": ("talos_data/robots/talos_reduced.urdf", "talos_data/srdf/talos.srdf"),
    "g1": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", None),
}


def _pinocchio():
    try:
        import pinocchio
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingExtraError("URDF robots need Pinocchio: pip install poise[robots]") from exc
    return pinocchio


@functools.lru_cache(maxsize=1)
def _robots_folder() -> Path:
    """example-robot-data's ``robots`` folder.

    Its wheels (cmeel packages) install the data under ``cmeel.prefix/share/example-robot-data``
    and, in recent versions, no Python module: the folder is found from the installed files'
    metadata, and from the ``example_robot_data`` module where there is one.
    """
    from importlib import metadata

    marker = "share/example-robot-data/robots/"
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        dist = None
    if dist is not None:
        for f in dist.files or ():
            text = str(f).replace("\\", "/")
            if marker in text:
                folder = Path(dist.locate_file(text[: text.index(marker) + len(marker)]))
                if folder.is_dir():
                    return folder
    try:
        import example_robot_data

        base = Path(example_robot_data.getModelPath(ROBOTS["go2"][0]))
    except (ImportError, AttributeError, OSError, ValueError):
        base = None
    if base is not None:
        for folder in (base, base / "robots"):
            if (folder / ROBOTS["go2"][0]).is_file():
                return folder
    raise MissingExtraError("robots by name need example-robot-data and its robots folder: pip install poise[robots]")


@dataclass(frozen=True, eq=False)
class Robot:
    """A loaded robot model.

    Attributes
    ----------
    name : str
        The example-robot-data name, or the URDF file's stem.
    urdf : pathlib.Path
    model : pinocchio.Model
        With a free-flyer root joint: ``q = (x, y, z, qx, qy, qz, qw, joints...)``.
    references : dict
        Named reference configurations from the robot's SRDF (``"standing"``, ``"half_sitting"``).
    """

    name: str
    urdf: Path
    model: object
    references: dict

    @property
    def nq(self) -> int:
        """Length of a configuration vector."""
        return int(self.model.nq)

    @property
    def frames(self) -> list[str]:
        """Names of the model's frames."""
        return [f.name for f in self.model.frames]

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return float(_pinocchio().computeTotalMass(self.model))

    def configuration(self, q) -> np.ndarray:
        """A validated configuration: a reference name, or ``nq`` numbers (unit base quaternion)."""
        if isinstance(q, str):
            if q not in self.references:
                known = ", ".join(sorted(self.references)) or "none"
                raise InputError(f"robot {self.name!r} has no reference configuration {q!r} (it has: {known})")
            return np.array(self.references[q], dtype=float)
        arr = _as_float_array("q", q, f"({self.nq},)")
        if arr.shape != (self.nq,):
            raise InputError(
                f"q must have {self.nq} entries for {self.name!r} (base position 3, base quaternion "
                f"x y z w 4, then {self.nq - 7} joints), got shape {arr.shape}"
            )
        if not np.isfinite(arr).all():
            raise InputError(f"q must be finite, got {arr.tolist()}")
        norm = float(np.linalg.norm(arr[3:7]))
        if abs(norm - 1.0) > 1e-6:
            raise InputError(f"q[3:7] is the base quaternion (x, y, z, w) and must have norm 1, got norm {norm:g}")
        return arr


@functools.lru_cache(maxsize=16)
def _load(urdf: str, srdf: str | None, name: str) -> Robot:
    pin = _pinocchio()
    try:
        model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as exc:
        raise InputError(f"{urdf}: Pinocchio cannot read this URDF: {str(exc).strip().splitlines()[0]}") from None
    references = {}
    if srdf is not None and Path(srdf).is_file():
        try:
            pin.loadReferenceConfigurations(model, srdf, False)
            references = {item.key(): np.array(item.data(), dtype=float) for item in model.referenceConfigurations}
        except (RuntimeError, ValueError):  # a broken SRDF only loses the named configurations
            references = {}
    return Robot(name, Path(urdf), model, references)


def load_robot(robot) -> Robot:
    """A robot by example-robot-data name (see :data:`ROBOTS`) or URDF path, loaded once and cached.

    Raises
    ------
    InputError
        An unknown name, a missing or unreadable file.
    MissingExtraError
        Pinocchio or example-robot-data is not installed (``pip install poise[robots]``).
    """
    if isinstance(robot, Robot):
        return robot
    if not isinstance(robot, (str, Path)):
        raise InputError(f"robot must be a robot name or a URDF path, got {robot!r}")
    text = str(robot)
    if text in ROBOTS:
        folder = _robots_folder()
        urdf, srdf = ROBOTS[text]
        path = folder / urdf
        if not path.is_file():
            raise InputError(f"example-robot-data has no {urdf} (looked in {folder}); update example-robot-data")
        return _load(str(path), str(folder / srdf) if srdf else None, text)
    path = Path(text)
    if path.suffix.lower() != ".urdf":
        raise InputError(f"unknown robot {text!r}: give a URDF file (.urdf) or one of {', '.join(sorted(ROBOTS))}")
    if not path.is_file():
        raise InputError(f"URDF file {text!r} does not exist")
    srdf = path.with_suffix(".srdf")
    return _load(str(path.resolve()), str(srdf) if srdf.is_file() else None, path.stem)


@dataclass(frozen=True, eq=False)
class Stance:
    """A robot's stance: its contacts, its center of mass and its mass.

    Attributes
    ----------
    contacts : Contacts
        One contact per point foot, four per sole (see :meth:`poise.Contacts.from_soles`).
    com : ndarray, shape (3,)
        The robot's center of mass in the world frame [m] (after the base placement, if any).
    mass : float
        Total mass [kg].
    feet : tuple of str
        The foot frames, as given.
    contact_feet : tuple of str
        The foot frame of each contact, shape (k,): a point foot once, a sole four times in a row.
    q : ndarray, shape (nq,)
        The configuration used (before the base placement).
    offsets : ndarray, shape (len(feet),)
        How far each foot was moved vertically onto the terrain after the base placement [m]
        (zeros without a terrain).
    base_shift : float
        The vertical translation applied to the whole robot [m] (zero without a terrain).
    """

    contacts: Contacts
    com: np.ndarray
    mass: float
    feet: tuple
    contact_feet: tuple
    q: np.ndarray
    offsets: np.ndarray
    base_shift: float

    @property
    def com_xy(self) -> np.ndarray:
        """The CoM's horizontal position, shape (2,) [m]: what the region is a set of."""
        return self.com[:2].copy()


def stance(robot, q, feet, terrain=None, *, mu, normals=None, soles=None, max_offset: float | None = 0.03,
           name: str | None = None) -> Stance:
    """The stance of a URDF robot at configuration ``q`` with the given feet in contact.

    Parameters
    ----------
    robot : str, path-like or Robot
        A URDF path or an example-robot-data name (``"go2"``, ``"solo12"``, ``"anymal_c"``,
        ``"talos"``, ... see :data:`ROBOTS`). Loaded with a free-flyer base.
    q : array_like of shape (nq,) or str
        Pinocchio's configuration ``(x, y, z, qx, qy, qz, qw, joints...)`` [m, -, rad], or the name
        of a reference configuration in the robot's SRDF (``"standing"`` for go2, ``"half_sitting"``
        for talos).
    feet : sequence of str
        Frame names of the feet in contact; each frame's origin is the contact point (for a point
        foot) or the sole's centre.
    terrain : poise.terrain.Terrain, optional
        With a terrain the robot is placed on it (see the module's docstring) and the normals are
        the terrain's. Without one the feet stay where the kinematics puts them.
    mu : float or array_like of shape (len(feet),)
        Friction coefficient of each foot [-].
    normals : array_like of shape (3,) or (len(feet), 3), optional
        Without a terrain: the contact normals. Default: vertical for point feet, the sole frame's
        z axis for soles. Not allowed with a terrain.
    soles : (float, float) or dict, optional
        Feet with area: ``(half_length, half_width)`` [m] for every foot, or ``{frame: (hl, hw)}``
        for some of them; the sole lies along its frame's x and y axes (turned to the terrain's
        normal on a terrain) and becomes its four corners.
    max_offset : float or None, optional
        The most a foot may be moved onto the terrain after the base placement [m], default
        0.03. ``None`` accepts any offset.
    name : str, optional
        Label of the contacts (default: the robot's name).

    Returns
    -------
    Stance

    Raises
    ------
    InputError
        An unknown robot or frame, a malformed ``q``, a foot outside the terrain, a foot farther
        than ``max_offset`` from the terrain after the base placement.
    MissingExtraError
        Pinocchio or example-robot-data missing (``pip install poise[robots]``).
    """
    pin = _pinocchio()
    if max_offset is not None:
        try:
            max_offset = float(max_offset)
        except (TypeError, ValueError):
            raise InputError(f"max_offset must be a length >= 0 [m] or None, got {max_offset!r}") from None
        if not max_offset >= 0:  # NaN too: it would compare False with every offset
            raise InputError(f"max_offset must be a length >= 0 [m] or None, got {max_offset!r}")
    rob = load_robot(robot)
    qv = rob.configuration(q)
    if isinstance(feet, str):
        feet = [feet]
    feet = list(feet)
    if not feet:
        raise InputError("feet is empty: give the frame names of the feet in contact")
    if len(set(feet)) != len(feet):
        raise InputError(f"feet names a frame twice: {feet}")
    model = rob.model
    ids = []
    for f in feet:
        if not isinstance(f, str) or not model.existFrame(f):
            hint = [n for n in rob.frames if any(w in n.lower() for w in ("foot", "sole", "ankle"))]
            raise InputError(f"robot {rob.name!r} has no frame {f!r}; frames that look like feet: {', '.join(hint) or 'none'}")
        ids.append(model.getFrameId(f))
    mu_arr = _as_float_array("mu", mu, f"() or ({len(feet)},)")
    mu_arr = np.full(len(feet), float(mu_arr)) if mu_arr.ndim == 0 else mu_arr
    if mu_arr.shape != (len(feet),):
        raise InputError(f"mu must be a number or one per foot ({len(feet)}), got shape {mu_arr.shape}")
    sole_sizes = _sole_sizes(soles, feet)

    data = model.createData()
    pin.framesForwardKinematics(model, data, qv)
    com = np.array(pin.centerOfMass(model, data, qv), dtype=float)
    if not np.isfinite(com).all() or not rob.mass > 0:
        raise InputError(f"robot {rob.name!r} has no mass (total {rob.mass:g} kg): its centre of mass is undefined; "
                         "give its links <inertial> elements")
    positions = np.array([data.oMf[i].translation for i in ids], dtype=float)
    frames = np.array([data.oMf[i].rotation for i in ids], dtype=float)

    if terrain is not None:
        if normals is not None:
            raise InputError("give normals or a terrain, not both: on a terrain the normals are the terrain's")
        from .terrain import Terrain

        if not isinstance(terrain, Terrain):
            raise InputError(f"terrain must be a poise.terrain.HeightMap or Mesh, got {type(terrain).__name__}")
        try:
            ground, foot_normals = terrain.query(positions[:, :2])
        except InputError as exc:
            raise InputError(f"placing {rob.name!r} on the terrain: {exc}") from None
        gaps = positions[:, 2] - ground[:, 2]
        base_shift = -float(gaps.mean())
        offsets = -(gaps + base_shift)
        if max_offset is not None and np.abs(offsets).max() > max_offset:
            i = int(np.argmax(np.abs(offsets)))
            raise InputError(
                f"after placing {rob.name!r} on the terrain (base moved {base_shift:+.4f} m), foot {feet[i]!r} is "
                f"{-offsets[i]:+.4f} m from the ground, more than max_offset = {max_offset:g} m: give a "
                "configuration whose feet touch this terrain, or pass max_offset=None to project the feet anyway"
            )
        positions = ground
        com = com + np.array([0.0, 0.0, base_shift])
        # a sole keeps its heading and is turned about the smallest rotation onto the terrain's normal
        frames = np.array([_align(r, n) for r, n in zip(frames, foot_normals)])
    else:
        base_shift, offsets = 0.0, np.zeros(len(feet))
        if normals is None:
            foot_normals = np.array([r[:, 2] if sole_sizes[j] is not None else [0.0, 0.0, 1.0] for j, r in enumerate(frames)])
        else:
            nrm = _as_float_array("normals", normals, f"(3,) or ({len(feet)}, 3)")
            foot_normals = np.broadcast_to(nrm, (len(feet), 3)).copy() if nrm.shape == (3,) else nrm
            if foot_normals.shape != (len(feet), 3):
                raise InputError(f"normals must have shape (3,) or ({len(feet)}, 3), got {nrm.shape}")
            norms = np.linalg.norm(foot_normals, axis=1)
            if not np.isfinite(foot_normals).all() or (norms == 0).any():
                raise InputError(f"normals must be finite and nonzero, got {foot_normals.tolist()}")
            foot_normals = foot_normals / norms[:, None]
            frames = np.array([_align(r, n) for r, n in zip(frames, foot_normals)])

    pts, nrms, mus, labels = [], [], [], []
    for j, foot in enumerate(feet):
        if sole_sizes[j] is None:
            pts.append(positions[j][None])
            nrms.append(foot_normals[j][None])
            mus.append([mu_arr[j]])
            labels.append(foot)
        else:
            corners = Contacts.from_soles(positions[j], frames[j], sole_sizes[j], mu_arr[j])
            pts.append(corners.points)
            nrms.append(corners.normals)
            mus.append(corners.mu)
            labels.extend([foot] * 4)
    contacts = Contacts(np.vstack(pts), np.vstack(nrms), np.concatenate(mus), name=rob.name if name is None else name)
    for arr in (com, offsets, qv):
        arr.setflags(write=False)
    return Stance(contacts, com, rob.mass, tuple(feet), tuple(labels), qv, offsets, base_shift)


def _sole_sizes(soles, feet):
    if soles is None:
        return [None] * len(feet)
    if isinstance(soles, dict):
        unknown = set(soles) - set(feet)
        if unknown:
            raise InputError(f"soles names frames that are not among the feet: {sorted(unknown)}")
        return [None if f not in soles else _half_sizes(soles[f], f) for f in feet]
    return [_half_sizes(soles, f) for f in feet]


def _half_sizes(value, foot):
    h = _as_float_array(f"soles[{foot!r}]", value, "(2,)")
    if h.shape != (2,) or not np.isfinite(h).all() or (h <= 0).any():
        raise InputError(f"the sole of {foot!r} needs (half_length, half_width) > 0 [m], got {value!r}")
    return h


def _align(rotation: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """``rotation`` turned by the smallest rotation that takes its z axis onto ``normal``."""
    z = rotation[:, 2]
    axis = np.cross(z, normal)
    s, c = np.linalg.norm(axis), float(z @ normal)
    if s < 1e-12:
        if c > 0:
            return rotation.copy()
        # upside down: half a turn about the frame's x axis
        return rotation @ np.diag([1.0, -1.0, -1.0])
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    turn = np.eye(3) + s * kx + (1 - c) * kx @ kx  # Rodrigues
    return turn @ rotation
