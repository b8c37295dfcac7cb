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
    "robots",
    "terrain",
]
