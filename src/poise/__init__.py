"""poise: where may the center of mass be, for this stance on this frictional, uneven terrain?

The pipeline: contacts -> forces (eq. 1) -> wrench conditions -> region -> picture.

>>> import poise
>>> c = poise.scene("paper-experiment")
>>> r = poise.region(c)
>>> r.status
'bounded'
"""

from . import robots, terrain
from .api import region
from .batch import StanceResult, regions
from .contacts import (
    Contacts,
    base_plane,
    is_tame,
    quasi_flat,
    region_inside_support_polygon,
    support_polygon,
    support_polygon_inside_region,
    tame_margins,
)
from .equilibrium import EquilibriumResult, equilibrium, equilibrium_many
from .errors import InputError, MissingExtraError, NotTameError, PoiseError, PoiseWarning, SolverError
from .friction import required_friction
from .motion import OnsetTwist, onset_twist
from .pieces import typed_pieces
from .projection import project
from .region import BoundaryPiece, Center, Nearest, Region, SupportPoint
from .scenes import list_scenes, load_scene, scene


def load_kernels() -> bool:
    """Load every compiled kernel now (numba, the ``fast`` extra): the analytic boundary's, the
    point tests', the numeric region's Newton solver, the polygon distances. Each is loaded from
    numba's cache, or compiled if it is not cached yet (several seconds each, once per install).

    Without this call a process starts on the numpy routes and loads the kernels once it has worked
    long enough for them to pay (about 0.2 s), compiling them in a background process the first
    time, so no call waits for a compile (``docs/conventions.md``, "When the compiled kernels are
    loaded"). Call it at the start of a long job to use the compiled routes from its first call.

    Returns
    -------
    bool
        Whether every kernel is compiled (False without numba, or with ``POISE_NUMBA=0``).
    """
    from . import _jit
    from .boundary import _kernels

    boundary = _kernels.kernel() is not None
    return _jit.load_all() and boundary


def com_from_mujoco(model, data, body):
    """A MuJoCo body's subtree center of mass and mass: see :func:`poise.sim.contacts.com_from_mujoco`."""
    from .sim.contacts import com_from_mujoco as _com

    return _com(model, data, body)


__version__ = "0.1.0"

__all__ = [
    "Contacts",
    "base_plane",
    "is_tame",
    "quasi_flat",
    "region_inside_support_polygon",
    "support_polygon",
    "support_polygon_inside_region",
    "tame_margins",
    "EquilibriumResult",
    "equilibrium",
    "equilibrium_many",
    "required_friction",
    "onset_twist",
    "OnsetTwist",
    "InputError",
    "MissingExtraError",
    "NotTameError",
    "PoiseError",
    "PoiseWarning",
    "SolverError",
    "project",
    "typed_pieces",
    "region",
    "regions",
    "StanceResult",
    "BoundaryPiece",
    "Region",
    "SupportPoint",
    "Center",
    "Nearest",
    "list_scenes",
    "load_scene",
    "scene",
    "com_from_mujoco",
    "load_kernels",
    "robots",
    "terrain",
]
