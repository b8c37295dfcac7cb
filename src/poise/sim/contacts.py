"""Stances read from a running MuJoCo simulation: its active contacts, and a body's subtree CoM.

:func:`contacts_from_mujoco` turns ``data.contact`` into :class:`~poise.Contacts` (it is what
:meth:`poise.Contacts.from_mujoco` calls); :func:`com_from_mujoco` reads a body's subtree center of
mass and mass. MuJoCo is imported only inside them (the ``sim`` extra); they read ``model`` and
``data`` and change neither.

Which side is the robot: a geom belongs to the robot when its body moves, i.e. is not welded to
the world (``model.body_weldid[body] != 0``); with ``bodies`` given, the robot is the kinematic
trees those bodies belong to (``model.body_rootid``), so another free object, a box the robot
stands on, is terrain. The other geom of each contact is the terrain. MuJoCo's contact frame has the
normal in its first row, pointing from ``geom[0]`` to ``geom[1]`` (``mjContact.frame`` in
``mjdata.h``), so poise's normal, out of the terrain into the robot, is that row when the robot's
geom is ``geom[1]`` and its opposite when it is ``geom[0]``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..contacts import Contacts
from ..errors import InputError, MissingExtraError

__all__ = ["contacts_from_mujoco", "com_from_mujoco", "CenterOfMass"]


class CenterOfMass(NamedTuple):
    """A center of mass and the mass it carries (unpacks as ``com, mass = ...``).

    Attributes
    ----------
    com : ndarray, shape (3,)
        World position [m].
    mass : float
        [kg].
    """

    com: np.ndarray
    mass: float


def _mujoco():
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingExtraError("reading a MuJoCo simulation needs MuJoCo: pip install poise[sim]") from exc
    return mujoco


def _body_id(mujoco, model, body) -> int:
    if isinstance(body, (int, np.integer)) and not isinstance(body, bool):
        if not 0 <= int(body) < model.nbody:
            raise InputError(f"body id {int(body)} is out of range: the model has bodies 0..{model.nbody - 1}")
        return int(body)
    if not isinstance(body, str):
        raise InputError(f"a body is given by its name or id, got {body!r}")
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
    if bid < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, i) or f"#{i}" for i in range(model.nbody)]
        raise InputError(f"the model has no body named {body!r}; its bodies are {', '.join(names)}")
    return bid


def _body_name(mujoco, model, bid: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, bid) or f"body #{bid}"


def contacts_from_mujoco(model, data, *, bodies=None, merge_distance: float = 1e-4, name: str = "") -> Contacts:
    """The stance of a simulation's current active contacts.

    Parameters
    ----------
    model : mujoco.MjModel
    data : mujoco.MjData
        After ``mj_step`` or ``mj_forward``, so that ``data.contact`` is current.
    bodies : str, int or sequence of them, optional
        Keep only the contacts that touch these bodies (names or ids, e.g. the feet). The robot is
        then every body of the kinematic trees they belong to, and everything else is terrain.
        Default: every contact, the robot being every body not welded to the world.
    merge_distance : float, optional
        Contacts closer than this [m] become one: the mean position, the normalized mean normal
        and the smallest friction coefficient of the group (default 1e-4 m: MuJoCo reports a box
        face on a plane as four corners, never as coincident points, but mesh and height-field
        collisions can report near-duplicates, which would make the stance singular).
    name : str, optional
        Label of the returned contacts.

    Returns
    -------
    Contacts
        Positions ``data.contact.pos`` (the midpoint between the two surfaces) [m], normals out of
        the terrain into the robot, ``mu`` the contact's sliding coefficient ``friction[0]``.

    Raises
    ------
    InputError
        No active contact (after the body filter); a frictionless contact (``condim`` 1); a
        contact whose two geoms both belong to the robot; anisotropic sliding friction
        (``friction[0] != friction[1]``), which poise's isotropic cones cannot represent.
    MissingExtraError
        MuJoCo is not installed.

    Notes
    -----
    Contacts in MuJoCo's margin gap (``exclude != 0``) carry no force and are skipped. Torsional
    and rolling friction (``condim`` 4 and 6) are ignored: point contacts with Coulomb friction
    only, so the region is the one of that smaller force set. MuJoCo's pyramidal cones
    (``opt.cone`` = pyramidal) approximate the elliptic cone poise uses exactly.
    """
    mujoco = _mujoco()
    if not (np.isfinite(merge_distance) and merge_distance >= 0):
        raise InputError(f"merge_distance must be a finite number >= 0 [m], got {merge_distance!r}")
    geom_body = np.asarray(model.geom_bodyid)
    weld = np.asarray(model.body_weldid)
    root = np.asarray(model.body_rootid)
    if bodies is None:
        robot = None
    else:
        items = [bodies] if isinstance(bodies, (str, int, np.integer)) else list(bodies)
        if not items:
            raise InputError("bodies is empty: give at least one body name or id, or None for every contact")
        robot = {_body_id(mujoco, model, b) for b in items}
        if 0 in robot:
            raise InputError("bodies includes the world body: give the robot's bodies (e.g. its feet)")
        trees = {int(root[b]) for b in robot}

    def is_robot(geom: int) -> bool:
        b = int(geom_body[geom])
        if weld[b] == 0:  # the world and what is welded to it never move
            return False
        return bool(int(root[b]) in trees) if robot is not None else True

    def touches(geom: int) -> bool:
        return int(geom_body[geom]) in robot

    def geom_text(geom: int) -> str:
        g = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom) or f"#{geom}"
        return f"geom {g} (body {_body_name(mujoco, model, int(geom_body[geom]))})"

    points, normals, mus = [], [], []
    for i in range(data.ncon):
        c = data.contact[i]
        if c.exclude != 0:
            continue
        g0, g1 = int(c.geom[0]), int(c.geom[1])
        if g0 < 0 or g1 < 0:
            raise InputError(f"contact {i} involves a flex; only geom-geom contacts can be read")
        if robot is not None and not (touches(g0) or touches(g1)):
            continue
        r0, r1 = is_robot(g0), is_robot(g1)
        if r0 and r1:
            raise InputError(
                f"contact {i} is between {geom_text(g0)} and {geom_text(g1)}, both of the robot: a stance "
                "needs contacts with the terrain (give the robot's contacting bodies as bodies=..., or "
                "exclude that pair in the model)"
            )
        if not (r0 or r1):
            raise InputError(
                f"contact {i} is between {geom_text(g0)} and {geom_text(g1)}, neither of which moves: "
                "give the robot's bodies as bodies=..."
            )
        if c.dim == 1:
            raise InputError(
                f"contact {i} ({geom_text(g0)} - {geom_text(g1)}) is frictionless (condim 1): poise needs "
                "Coulomb friction; set condim >= 3 on these geoms"
            )
        mu_s, mu_t = float(c.friction[0]), float(c.friction[1])
        if not np.isclose(mu_s, mu_t, rtol=1e-9, atol=0.0):
            raise InputError(
                f"contact {i} ({geom_text(g0)} - {geom_text(g1)}) has anisotropic friction "
                f"({mu_s:g} and {mu_t:g}); poise's friction cones are isotropic"
            )
        if not mu_s > 0:
            raise InputError(
                f"contact {i} ({geom_text(g0)} - {geom_text(g1)}) has sliding friction {mu_s:g}: "
                "poise needs a coefficient > 0"
            )
        n = np.array(c.frame[:3], dtype=float)  # from geom[0] to geom[1]
        points.append(np.array(c.pos, dtype=float))
        normals.append(n if r1 else -n)
        mus.append(mu_s)
    if not points:
        which = "" if robot is None else f" touching {', '.join(_body_name(mujoco, model, b) for b in sorted(robot))}"
        raise InputError(
            f"the simulation has no active contact{which} (ncon = {data.ncon}): step it until the robot "
            "rests on the terrain (mujoco.mj_step), or call mujoco.mj_forward after setting qpos"
        )
    points, normals, mus = _merge(np.array(points), np.array(normals), np.array(mus), merge_distance)
    return Contacts(points, normals, mus, name=name)


def _merge(points, normals, mus, distance):
    """Groups of contacts closer than ``distance`` (transitively) become one."""
    if distance <= 0 or len(points) < 2:
        return points, normals, mus
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pairs = cKDTree(points).query_pairs(distance, output_type="ndarray")
    if len(pairs) == 0:
        return points, normals, mus
    k = len(points)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(k, k))
    ngroups, label = connected_components(graph, directed=False)
    out_p, out_n, out_m = [], [], []
    for g in range(ngroups):
        idx = np.flatnonzero(label == g)
        out_p.append(points[idx].mean(axis=0))
        n = normals[idx].sum(axis=0)
        norm = np.linalg.norm(n)
        if norm < 1e-9 * len(idx):
            raise InputError(
                f"contacts {idx.tolist()} lie within merge_distance = {distance:g} m but have opposite "
                "normals; lower merge_distance"
            )
        out_n.append(n / norm)
        out_m.append(mus[idx].min())
    return np.array(out_p), np.array(out_n), np.array(out_m)


def com_from_mujoco(model, data, body) -> CenterOfMass:
    """The center of mass and mass of a body's subtree (the body and all bodies below it).

    Parameters
    ----------
    model : mujoco.MjModel
    data : mujoco.MjData
        After ``mj_forward`` or ``mj_step`` (``data.subtree_com`` is computed there).
    body : str or int
        The body's name or id; the robot's root body gives the whole robot.

    Returns
    -------
    CenterOfMass
        ``com`` shape (3,) [m] from ``data.subtree_com``, ``mass`` [kg] from ``model.body_subtreemass``.
    """
    mujoco = _mujoco()
    bid = _body_id(mujoco, model, body)
    com = np.array(data.subtree_com[bid], dtype=float)
    mass = float(model.body_subtreemass[bid])
    if not mass > 0:
        raise InputError(f"body {_body_name(mujoco, model, bid)!r} and its subtree have no mass")
    return CenterOfMass(com, mass)
