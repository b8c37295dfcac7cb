"""poise: where may the center of mass be, for this stance on this frictional, uneven terrain?

The pipeline: contacts -> forces (eq. 1) -> wrench conditions -> region -> picture.

>>> import poise
>>> c = poise.scene("paper-experiment")
>>> r = poise.region(c)
>>> r.status
'bounded'
"""

from .api import region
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
from .equilibrium import EquilibriumResult, equilibrium
from .errors import InputError, MissingExtraError, NotTameError, PoiseError, PoiseWarning, SolverError
from .pieces import typed_pieces
from .projection import project
from .region import BoundaryPiece, Region, SupportPoint
from .scenes import list_scenes, load_scene, scene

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
    "InputError",
    "MissingExtraError",
    "NotTameError",
    "PoiseError",
    "PoiseWarning",
    "SolverError",
    "project",
    "typed_pieces",
    "region",
    "BoundaryPiece",
    "Region",
    "SupportPoint",
    "list_scenes",
    "load_scene",
    "scene",
]
