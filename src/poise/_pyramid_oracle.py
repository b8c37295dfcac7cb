"""The support oracle of the iterative projection with m-sided friction pyramids (private): one
HiGHS linear program per stance, re-solved with new costs for each direction. Its regions bracket
the exact one from inside (inscribed pyramids) and outside (circumscribed ones); see
:mod:`poise._oracle` for the exact cones.
"""

from __future__ import annotations

import numpy as np

from ._conic import ForceModel, csc
from ._oracle import _Batch
from .contacts import Contacts


class _PyramidOracle:
    """Support queries with m-sided friction pyramids: one HiGHS LP, re-solved with new costs."""

    def __init__(self, contacts: Contacts, cone: str, sides: int, box: np.ndarray | None = None):
        import highspy

        self.highspy = highspy
        self.model = model = ForceModel(contacts, cone, sides)
        self.norm = model.norm
        self.contacts = contacts
        h = highspy.Highs()
        # quiet: HiGHS otherwise prints its banner on stdout, which would corrupt `--json -`
        h.setOptionValue("output_flag", False)
        h.setOptionValue("log_to_console", False)
        n = model.nvar
        inf = highspy.kHighsInf
        rows = [model.balance]
        lo_rows = [model.target]
        hi_rows = [model.target]
        if box is not None:
            lo = model.norm.xy_from_world(box[0])
            hi = model.norm.xy_from_world(box[1])
            rows.append(model.psi)
            lo_rows.append(lo)
            hi_rows.append(hi)
        if len(model.limited):  # force limits: the sum of a contact's edge weights is its f.n
            rows.append(model.limit_rows)
            lo_rows.append(np.full(len(model.limited), -inf))
            hi_rows.append(model.limit_rhs)
        a = np.vstack(rows)
        lp = highspy.HighsLp()
        lp.num_col_ = n
        lp.num_row_ = a.shape[0]
        lp.col_cost_ = np.zeros(n)
        lp.col_lower_ = np.zeros(n)
        lp.col_upper_ = np.full(n, inf)
        lp.row_lower_ = np.concatenate(lo_rows)
        lp.row_upper_ = np.concatenate(hi_rows)
        m = csc(a)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = m.indptr
        lp.a_matrix_.index_ = m.indices
        lp.a_matrix_.value_ = m.data
        lp.sense_ = highspy.ObjSense.kMaximize
        h.passModel(lp)
        self.h = h
        self.idx = np.arange(n, dtype=np.int32)
        self.n_solves = 0

    def _one(self, d: np.ndarray):
        hs = self.highspy
        model = self.model
        self.h.changeColsCost(len(self.idx), self.idx, d @ model.psi)
        self.h.run()
        self.n_solves += 1
        st = self.h.getModelStatus()
        if st == hs.HighsModelStatus.kOptimal:
            v = np.maximum(np.asarray(self.h.getSolution().col_value), 0.0)
            return "optimal", v, self.h.getInfo().objective_function_value
        if st == hs.HighsModelStatus.kInfeasible:
            return "infeasible", None, None
        if st in (hs.HighsModelStatus.kUnbounded, hs.HighsModelStatus.kUnboundedOrInfeasible):
            if st == hs.HighsModelStatus.kUnboundedOrInfeasible:
                # decide with a feasibility solve (zero cost)
                self.h.changeColsCost(len(self.idx), self.idx, np.zeros(len(self.idx)))
                self.h.run()
                if self.h.getModelStatus() == hs.HighsModelStatus.kInfeasible:
                    return "infeasible", None, None
            return "unbounded", None, None
        return "failed", None, None

    def query_many(self, dirs: np.ndarray, seeds=None) -> _Batch:
        model = self.model
        n = len(dirs)
        status = []
        xy = np.full((n, 2), np.nan)
        upper = np.full(n, np.inf)
        forces = np.full((n, model.k, 3), np.nan)
        for j, d in enumerate(dirs):
            st, v, obj = self._one(d)
            status.append(st)
            if st != "optimal":
                continue
            forces[j] = model.forces(v)
            xy[j] = model.psi @ v
            # simplex optima are exact up to rounding; widen by a few ulps of the (unit) size
            upper[j] = max(float(obj), float(d @ xy[j])) + 1e-12
        return _Batch(status, xy, upper, forces)
