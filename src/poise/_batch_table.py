"""The rows of a batch as a pyarrow table (private; public through :mod:`poise.batch`).

pyarrow is imported inside the functions (the ``batch`` extra), so importing this module is light.
"""

from __future__ import annotations

import numpy as np

from .errors import MissingExtraError

__all__ = ["COLUMNS", "arrow_schema", "to_arrow"]


#: Columns of ``poise batch``'s output, in order (see :meth:`StanceResult.to_row`).
COLUMNS = (
    "index", "name", "source", "status", "method", "area", "area_outer", "gap", "hausdorff", "inner", "outer",
    "piece_types", "n_solves", "converged", "certified", "time", "error", "warnings",
)  # fmt: skip


def arrow_schema():
    """The :mod:`pyarrow` schema of ``poise batch``'s Parquet output (needs the ``batch`` extra).

    ``inner`` and ``outer`` are ``list<fixed_size_list<double, 2>>`` (a polygon's ``[x, y]``
    vertices [m]); the floats are null where :meth:`StanceResult.to_row` gives ``None``.
    """
    pa = _pyarrow()
    poly = pa.list_(pa.list_(pa.float64(), 2))
    return pa.schema(
        [
            ("index", pa.int64()), ("name", pa.string()), ("source", pa.string()), ("status", pa.string()),
            ("method", pa.string()), ("area", pa.float64()), ("area_outer", pa.float64()), ("gap", pa.float64()),
            ("hausdorff", pa.float64()), ("inner", poly), ("outer", poly), ("piece_types", pa.list_(pa.string())),
            ("n_solves", pa.int64()), ("converged", pa.bool_()), ("certified", pa.bool_()), ("time", pa.float64()),
            ("error", pa.string()), ("warnings", pa.list_(pa.string())),
        ]
    )  # fmt: skip


def to_arrow(results):
    """A :class:`pyarrow.Table` (schema :func:`arrow_schema`) of a sequence of :class:`StanceResult`,
    one row each, built from the arrays without a Python object per vertex."""
    pa = _pyarrow()
    results = list(results)

    def floats(name):
        v = np.array([getattr(r, name) for r in results], dtype=float)
        return pa.array(v, mask=~np.isfinite(v))

    def strings(name, *, null_empty=False):
        return pa.array([(getattr(r, name) or None) if null_empty else getattr(r, name) for r in results], pa.string())

    def polygons(name):
        polys = [getattr(r, name) for r in results]
        offsets = np.zeros(len(polys) + 1, dtype=np.int32)
        np.cumsum([len(p) for p in polys], out=offsets[1:])
        flat = np.concatenate([np.asarray(p, dtype=float).reshape(-1) for p in polys]) if polys else np.zeros(0)
        points = pa.FixedSizeListArray.from_arrays(pa.array(flat, pa.float64()), 2)
        return pa.ListArray.from_arrays(pa.array(offsets), points)

    columns = {
        "index": pa.array([r.index for r in results], pa.int64()),
        "name": strings("name"),
        "source": strings("source"),
        "status": strings("status"),
        "method": strings("method", null_empty=True),
        "area": floats("area"),
        "area_outer": floats("area_outer"),
        "gap": floats("gap"),
        "hausdorff": floats("hausdorff"),
        "inner": polygons("inner"),
        "outer": polygons("outer"),
        "piece_types": pa.array([list(r.piece_types) for r in results], pa.list_(pa.string())),
        "n_solves": pa.array([r.n_solves for r in results], pa.int64()),
        "converged": pa.array([r.converged for r in results], pa.bool_()),
        "certified": pa.array([r.certified for r in results], pa.bool_()),
        "time": pa.array([r.time for r in results], pa.float64()),
        "error": strings("error", null_empty=True),
        "warnings": pa.array([list(r.warnings) for r in results], pa.list_(pa.string())),
    }
    return pa.Table.from_arrays(list(columns.values()), schema=arrow_schema())


def _pyarrow():
    try:
        import pyarrow
    except ImportError:
        raise MissingExtraError('Parquet output needs pyarrow: pip install "poise[batch]"') from None
    return pyarrow
