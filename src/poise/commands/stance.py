"""``poise stance ROBOT --q Q --feet F1 F2 ... --out scene.json``: a robot's stance as a scene file."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

NAME = "stance"
HELP = "write the stance of a URDF robot (Pinocchio; a configuration, the feet in contact, a terrain) as a scene file"


def add_arguments(parser) -> None:
    parser.add_argument("robot", metavar="ROBOT", help="a URDF file or an example-robot-data name (go2, solo12, anymal_c, talos, ...)")
    parser.add_argument("--q", required=True, metavar="Q",
                        help="a JSON file with the configuration (a list of nq numbers, or {\"q\": [...]}), "
                        "or the name of one of the robot's reference configurations (e.g. standing, half_sitting)")
    parser.add_argument("--feet", required=True, nargs="+", metavar="FRAME", help="frame names of the feet in contact")
    parser.add_argument("--terrain", metavar="T", default=None,
                        help="a mesh file (.stl, .obj, .ply), a .npy height map (with --spacing), or a .json file "
                        "holding a scene file's terrain entry")
    parser.add_argument("--spacing", type=float, nargs="+", metavar="D", default=None, help="grid spacing of a .npy height map [m]")
    parser.add_argument("--origin", type=float, nargs=2, metavar=("X", "Y"), default=(0.0, 0.0),
                        help="world position of a .npy height map's first sample [m] (default 0 0)")
    parser.add_argument("--mu", type=float, default=0.6, metavar="MU", help="friction coefficient of every foot (default 0.6)")
    parser.add_argument("--sole", type=float, nargs=2, metavar=("HL", "HW"), default=None,
                        help="the feet are rectangular soles of this half length and half width [m]: four corner contacts each")
    parser.add_argument("--max-offset", type=float, default=0.03, metavar="M",
                        help="on a terrain: the most a foot may be moved onto the ground after the base placement [m] (default 0.03)")
    parser.add_argument("--out", required=True, metavar="OUT", help="the scene file to write (.json)")
    parser.add_argument("--force", action="store_true", help="replace OUT if it exists")


def _configuration(text: str):
    from ..errors import InputError

    p = Path(text)
    if not p.is_file():
        if p.suffix.lower() == ".json":
            raise InputError(f"--q {text}: no such file")
        return text  # a reference configuration's name
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"--q {text}: not valid JSON ({exc})") from None
    if isinstance(data, dict):
        if set(data) != {"q"}:
            raise InputError(f"--q {text}: a mapping must have the single key 'q', got {sorted(data)}")
        data = data["q"]
    if not (isinstance(data, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in data)):
        raise InputError(f"--q {text}: the configuration must be a list of numbers")
    return data


def _terrain(args):
    from ..errors import InputError
    from ..terrain import HeightMap, Mesh, load_terrain

    if args.terrain is None:
        return None
    p = Path(args.terrain)
    suffix = p.suffix.lower()
    if suffix == ".npy":
        if args.spacing is None:
            raise InputError("--terrain with a .npy height map needs --spacing D (or --spacing DX DY) [m]")
        spacing = args.spacing[0] if len(args.spacing) == 1 else args.spacing
        return HeightMap.load(p, spacing, args.origin)
    if suffix == ".json":
        if not p.is_file():
            raise InputError(f"--terrain {p}: no such file")
        try:
            spec = json.loads(p.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InputError(f"--terrain {p}: not valid JSON ({exc})") from None
        return load_terrain(spec, base_dir=p.parent, source=str(p))
    return Mesh.load(p)


def run(args) -> int:
    from .. import robots
    from .._io import check_output_path, write_text_atomic
    from ..errors import InputError
    from ..scenes import scene_to_dict

    if not (math.isfinite(args.mu) and args.mu > 0):
        raise InputError(f"--mu must be a positive number, got {args.mu!r}")
    if not (math.isfinite(args.max_offset) and args.max_offset >= 0):
        raise InputError(f"--max-offset must be a number >= 0 [m], got {args.max_offset!r}")
    if Path(args.out).suffix.lower() != ".json":
        raise InputError(f"--out {args.out}: the scene file must end in .json")
    inputs = [args.terrain, args.q if Path(args.q).is_file() else None, args.robot if Path(args.robot).is_file() else None]
    check_output_path(args.out, force=args.force, inputs=inputs)
    q = _configuration(args.q)
    terrain = _terrain(args)
    st = robots.stance(args.robot, q, args.feet, terrain, mu=args.mu, soles=args.sole, max_offset=args.max_offset)
    com = ", ".join(f"{v:.4f}" for v in st.com)
    description = (
        f"poise stance {args.robot} --q {args.q} --feet {' '.join(args.feet)}"
        + (f" --terrain {args.terrain}" if args.terrain else "")
        + f": robot CoM ({com}) m, mass {st.mass:.3f} kg"
        + (f", base moved {st.base_shift:+.4f} m onto the terrain" if terrain is not None else "")
    )
    data = scene_to_dict(st.contacts, description=description)
    write_text_atomic(args.out, json.dumps(data, indent=1) + "\n")
    sys.stdout.write(
        f"{st.contacts.k} contacts from {len(args.feet)} feet; CoM ({com}) m, mass {st.mass:.3f} kg\nwrote {args.out}\n"
    )
    return 0
