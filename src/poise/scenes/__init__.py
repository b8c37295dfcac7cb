"""Scene files and the built-in scenes.

A scene is a JSON (or YAML, same structure) file, lengths in metres::

    {"name": "my-stance",
     "description": "optional free text",
     "mu": 0.5,
     "contacts": [{"position": [x, y, z], "normal": [nx, ny, nz], "mu": 0.26}, ...]}

``mu`` at the top is the default friction coefficient; a contact's own ``mu`` overrides it (one of
the two must be given for each contact). A contact may also give ``max_normal_force`` (its force
limit in units of the weight; omitted: unlimited) and ``torsional`` (a soft finger's length [m];
omitted: 0, a point contact), as :class:`~poise.Contacts` takes them.

Instead of ``contacts``, a scene may give a terrain and the feet's horizontal positions; each foot
then stands on the terrain, with its normal (see :mod:`poise.terrain`)::

    {"name": "on-rubble", "mu": 0.6,
     "terrain": {"heightmap": "rubble.npy", "spacing": 0.02, "origin": [-1, -1]},
     "feet": [[0.25, 0.15], [-0.25, 0.15], [-0.25, -0.15], [0.25, -0.15]]}

``"terrain": {"mesh": "ground.stl"}`` reads a triangle mesh (extra ``terrain``). Relative file
names are resolved from the scene file's folder. Normals point out of the terrain into the body and are
normalized on reading. Unknown keys are an error, not ignored, so that a typo cannot silently
change a result.

Built-in scenes are the JSON files beside this module; :func:`list_scenes` names them.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np

from ..contacts import Contacts
from ..errors import InputError

__all__ = ["scene", "load_scene", "list_scenes", "parse_scene", "scene_to_dict", "describe_scene"]

_TOP_KEYS = {"name", "description", "mu", "contacts", "terrain", "feet"}
_CONTACT_KEYS = {"position", "normal", "mu", "max_normal_force", "torsional"}
#: Optional per-contact physics of a scene's contact: key -> value for a contact that omits it.
_EXTRA_DEFAULTS = {"max_normal_force": float("inf"), "torsional": 0.0}


def _builtin_files() -> dict[str, object]:
    files = {}
    for entry in resources.files(__name__).iterdir():
        if entry.name.endswith(".json"):
            files[entry.name[: -len(".json")]] = entry
    return files


def list_scenes() -> list[str]:
    """Names of the built-in scenes, sorted."""
    return sorted(_builtin_files())


def describe_scene(name: str) -> str:
    """The ``description`` of a built-in scene."""
    data = json.loads(_builtin_files()[name].read_text())
    return str(data.get("description", ""))


def parse_scene(data, *, source: str = "scene", base_dir=None) -> Contacts:
    """Build :class:`~poise.Contacts` from a scene's parsed structure (a dict), strictly validated.

    ``base_dir`` is the folder relative terrain file names are resolved from (the scene file's).
    """
    if not isinstance(data, dict):
        raise InputError(f"{source}: a scene must be a mapping with keys {sorted(_TOP_KEYS)}, got {type(data).__name__}")
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise InputError(f"{source}: unknown key(s) {sorted(unknown)}; a scene has only {sorted(_TOP_KEYS)}")
    if "terrain" in data or "feet" in data:
        return _parse_terrain_scene(data, source=source, base_dir=base_dir)
    contacts = data.get("contacts")
    if not isinstance(contacts, list) or not contacts:
        raise InputError(f"{source}: 'contacts' must be a non-empty list of {{'position', 'normal'[, 'mu']}} entries")
    default_mu = data.get("mu")
    points, normals, mus = [], [], []
    extras = {key: [] for key in _EXTRA_DEFAULTS}
    for i, c in enumerate(contacts):
        if not isinstance(c, dict):
            raise InputError(f"{source}: contacts[{i}] must be a mapping with 'position' and 'normal', got {c!r}")
        unknown = set(c) - _CONTACT_KEYS
        if unknown:
            raise InputError(f"{source}: contacts[{i}] has unknown key(s) {sorted(unknown)}; allowed: {sorted(_CONTACT_KEYS)}")
        for key in ("position", "normal"):
            if key not in c:
                raise InputError(f"{source}: contacts[{i}] is missing '{key}' (a list of 3 numbers)")
            v = c[key]
            if not (isinstance(v, list) and len(v) == 3 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)):
                raise InputError(f"{source}: contacts[{i}].{key} must be a list of 3 numbers, got {v!r}")
        mu = c.get("mu", default_mu)
        if mu is None:
            raise InputError(f"{source}: contacts[{i}] has no 'mu' and the scene has no top-level 'mu'")
        if not isinstance(mu, (int, float)) or isinstance(mu, bool):
            raise InputError(f"{source}: contacts[{i}].mu must be a number, got {mu!r}")
        for key, default in _EXTRA_DEFAULTS.items():
            v = c.get(key, default)
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise InputError(f"{source}: contacts[{i}].{key} must be a number, got {v!r}")
            extras[key].append(v)
        points.append(c["position"])
        normals.append(c["normal"])
        mus.append(mu)
    if default_mu is not None and (not isinstance(default_mu, (int, float)) or isinstance(default_mu, bool)):
        raise InputError(f"{source}: 'mu' must be a number, got {default_mu!r}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise InputError(f"{source}: 'name' must be a string, got {name!r}")
    given = {key: vals for key, vals in extras.items() if any(key in c for c in contacts)}
    try:
        return Contacts(points, normals, mus, name=name, **given)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None


def _parse_terrain_scene(data, *, source, base_dir) -> Contacts:
    from ..terrain import load_terrain

    if "contacts" in data:
        raise InputError(f"{source}: give either 'contacts' or 'terrain' with 'feet', not both")
    for key in ("terrain", "feet"):
        if key not in data:
            other = "feet" if key == "terrain" else "terrain"
            raise InputError(f"{source}: '{other}' needs '{key}' too ('terrain': a heightmap or mesh; 'feet': [[x, y], ...])")
    feet = data["feet"]
    if not (isinstance(feet, list) and feet and all(
        isinstance(f, list) and len(f) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in f)
        for f in feet
    )):
        raise InputError(f"{source}: 'feet' must be a non-empty list of [x, y] positions (numbers, metres), got {feet!r}")
    mu = data.get("mu")
    if mu is None or not isinstance(mu, (int, float)) or isinstance(mu, bool):
        raise InputError(f"{source}: a terrain scene needs a top-level 'mu' (a number), got {mu!r}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise InputError(f"{source}: 'name' must be a string, got {name!r}")
    terrain = load_terrain(data["terrain"], base_dir=base_dir, source=source)
    try:
        return terrain.contacts(feet, mu, name=name)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None


def load_scene(path) -> Contacts:
    """Read a scene file (``.json``, ``.yaml`` or ``.yml``)."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{str(path)!r} is a folder; give a scene file (.json, .yaml or .yml)")
    if not path.is_file():
        raise InputError(f"scene file {str(path)!r} does not exist (built-in scenes: {', '.join(list_scenes())})")
    suffix = path.suffix.lower()
    if suffix not in (".json", ".yaml", ".yml"):
        raise InputError(f"{path}: a scene file must end in .json, .yaml or .yml, got {suffix!r}")
    try:
        text = path.read_text(encoding="utf-8-sig")  # a byte order mark (Windows editors) is dropped
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start}); save the scene as UTF-8") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot be read: {exc.strerror}") from None
    data = read_text(text, "json" if suffix == ".json" else "yaml", source=path)
    return parse_scene(data, source=str(path), base_dir=path.parent)


def read_text(text: str, fmt: str, *, source) -> object:
    """Parse a scene's text (``fmt`` ``"json"`` or ``"yaml"``) into plain data, every failure an
    :class:`~poise.InputError` naming ``source`` and where the text is wrong.

    Keys given twice in one object are refused (the last one would win silently), and so is
    nesting beyond the parser's recursion limit.
    """
    if fmt == "json":
        try:
            return json.loads(text, object_pairs_hook=_no_duplicates(source))
        except json.JSONDecodeError as exc:
            raise InputError(f"{source}: not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}") from None
        except RecursionError:
            raise InputError(f"{source}: nested too deep to read (lists or objects inside each other beyond the "
                             "parser's recursion limit); a scene is a few levels deep") from None
    if fmt != "yaml":
        raise InputError(f"{source}: unknown scene format {fmt!r}; use 'json' or 'yaml'")
    import yaml

    try:
        return yaml.load(text, Loader=_strict_yaml_loader(source))  # noqa: S506 (a SafeLoader subclass)
    except yaml.MarkedYAMLError as exc:
        where = f" at line {exc.problem_mark.line + 1}, column {exc.problem_mark.column + 1}" if exc.problem_mark else ""
        raise InputError(f"{source}: not valid YAML: {exc.problem or exc.context}{where}") from None
    except yaml.YAMLError as exc:
        raise InputError(f"{source}: not valid YAML: {str(exc).splitlines()[0]}") from None
    except RecursionError:
        raise InputError(f"{source}: nested too deep to read (lists or mappings inside each other beyond the "
                         "parser's recursion limit); a scene is a few levels deep") from None


def _no_duplicates(path):
    """A JSON object hook that refuses a key given twice (the last one would win silently)."""

    def hook(pairs):
        seen = {}
        for key, value in pairs:
            if key in seen:
                raise InputError(f"{path}: key {key!r} is given twice in one object; keep one")
            seen[key] = value
        return seen

    return hook


def _strict_yaml_loader(path):
    """yaml.SafeLoader that refuses a key given twice in one mapping."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    def construct_mapping(loader, node, deep=False):
        keys = set()
        for key_node, _ in node.value:
            key = loader.construct_object(key_node, deep=deep)
            if key in keys:
                raise InputError(f"{path}: key {key!r} is given twice in one mapping (line {key_node.start_mark.line + 1}); keep one")
            keys.add(key)
        return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, construct_mapping)
    return Loader


def scene(name_or_path, *, mu=None) -> Contacts:
    """A built-in scene by name, or a scene file by path.

    Parameters
    ----------
    name_or_path : str or path-like
        A name from :func:`list_scenes` (``"paper-experiment"``, ...) or a file path.
    mu : float or array_like of shape (k,), optional
        Override every contact's friction coefficient.

    Examples
    --------
    >>> import poise
    >>> c = poise.scene("paper-experiment")
    >>> c.k, float(c.mu[0]), bool(c.is_tame), c.quasi_flat.tolist()
    (3, 0.26, True, [True, True, False])
    """
    files = _builtin_files()
    key = str(name_or_path)
    if key in files:
        contacts = parse_scene(json.loads(files[key].read_text()), source=f"built-in scene {key!r}")
    elif Path(key).suffix.lower() in (".json", ".yaml", ".yml") or Path(key).exists():
        contacts = load_scene(key)
    else:
        raise InputError(f"unknown scene {key!r}: give a built-in name ({', '.join(list_scenes())}) or a path to a .json/.yaml file")
    if mu is not None:
        contacts = contacts.with_mu(mu)
    return contacts


def scene_to_dict(contacts: Contacts, *, description: str = "") -> dict:
    """The scene-file structure of a set of contacts (inverse of :func:`parse_scene`)."""
    out = {"name": contacts.name}
    if description:
        out["description"] = description
    out["contacts"] = [
        {"position": [float(v) for v in p], "normal": [float(v) for v in n], "mu": float(m)}
        for p, n, m in zip(contacts.points, contacts.normals, contacts.mu)
    ]
    # force limits and soft fingers: per contact, omitted where they are the default (JSON has no inf)
    for key, default in _EXTRA_DEFAULTS.items():
        values = getattr(contacts, key)
        if values is None:
            continue
        for entry, v in zip(out["contacts"], values):
            if float(v) != default:
                entry[key] = float(v)
    return out


def _paper_experiment_contacts(mu: float = 0.26, *, lean: str = "inward", azimuth_deg: float = 20.0) -> Contacts:
    """The paper's Sec. 5 arrangement (used to write ``paper-experiment.json``)."""
    edge = 0.165
    radius = edge / np.sqrt(3.0)
    ang = np.deg2rad([210.0, 330.0, 90.0])  # x1, x2 at the bottom, x3 at the top
    pts = np.column_stack([radius * np.cos(ang), radius * np.sin(ang), np.zeros(3)])
    bis = -pts[2, :2] / np.linalg.norm(pts[2, :2])  # from x3 toward the centroid
    if lean == "outward":
        bis = -bis
    a = np.deg2rad(azimuth_deg)
    h = np.array([np.cos(a) * bis[0] - np.sin(a) * bis[1], np.sin(a) * bis[0] + np.cos(a) * bis[1]])
    tilt = np.deg2rad(30.0)
    n3 = np.array([np.sin(tilt) * h[0], np.sin(tilt) * h[1], np.cos(tilt)])
    normals = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], n3])
    return Contacts(pts, normals, mu, name="paper-experiment")
