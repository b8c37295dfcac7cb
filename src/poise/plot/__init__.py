"""Pictures of a stance and its feasible CoM region, seen from above (matplotlib, ``poise[plot]``).

The last step of the pipeline contacts -> forces -> wrench conditions -> region -> picture:

- :func:`plot_region`: the top view of one region ``R~`` -- shaded, the support polygon ``P~``, the
  contacts, the boundary drawn by type as in the paper's Fig. 3 (two-contact segments thick, SSI
  segments dashed, SSS curves solid, with the motion each one starts), the horizontal projections
  of the friction cones as in Fig. 2(b)-(d), and a CoM with its equilibrium status.
- :func:`plot_stance`: the same without a region (contacts, support polygon, cones).
- :func:`figure`: the paper's Figs. 2, 3 and 5 from the built-in scenes.
- :func:`save_figure`: PNG, SVG or PDF by the file's suffix.

matplotlib is imported inside the functions, so ``import poise.plot`` works without it. No
function here calls ``plt.show()`` or changes matplotlib's global state; :func:`figure` builds
its figures without pyplot, so it also runs in scripts and servers without a display.

The package's modules: ``_base`` (styles, cone geometry), ``top`` (the top view), ``figures``
(saving, the measurement CSV, the paper's figures); everything public is imported here.
"""

from ._base import _BAND_FILL as _BAND_FILL  # (used by the tests and poise.view)
from ._base import _REGION_FILL as _REGION_FILL
from ._base import FIGURES, PIECE_STYLES, cone_generators, cone_top_view
from ._base import clip_to_box as clip_to_box
from .figures import figure, format_for, read_measurements, save_figure
from .frictionmap import friction_map
from .top import plot_region, plot_stance

__all__ = [
    "plot_region",
    "plot_stance",
    "figure",
    "save_figure",
    "read_measurements",
    "format_for",
    "cone_top_view",
    "cone_generators",
    "PIECE_STYLES",
    "FIGURES",
    "friction_map",
]

# the examples of the functions defined in the submodules run with ``doctest.testmod(poise.plot)``
__test__ = {"plot_stance": plot_stance, "plot_region": plot_region, "figure": figure, "save_figure": save_figure,
            "read_measurements": read_measurements, "format_for": format_for, "cone_top_view": cone_top_view,
            "cone_generators": cone_generators}
