"""One HiGHS instance holding the model of a :class:`~hierstl.milp.encoding.ModelBuilder`.

The MILPs built column by column in :mod:`hierstl.milp.encoding` (and by the stlpy interop's
plans) reach HiGHS the same way: a column-wise sparse matrix, ±inf bounds as HiGHS' infinity,
integrality per column, and options set by name. :func:`highs_model` does that once.
"""

from __future__ import annotations

from typing import Any

import highspy
import numpy as np

from .encoding import ModelBuilder
from .program import new_highs

__all__ = ["highs_model"]


def highs_model(builder: ModelBuilder, options: dict[str, Any]) -> highspy.Highs:
    """A silent HiGHS instance with the builder's model passed and ``options`` set.

    Parameters
    ----------
    builder : ModelBuilder
        Columns (bounds, cost, integrality) and rows (bounds, coefficients).
    options : dict
        HiGHS option names and values (``{"time_limit": 60.0, "threads": 1}``, …).

    Returns
    -------
    highspy.Highs
        Ready to ``run()``.

    Raises
    ------
    RuntimeError
        HiGHS refused an option or the model.
    """
    A = builder.matrix()
    inf = highspy.kHighsInf
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = builder.n_cols, builder.n_rows
    lp.col_cost_ = np.asarray(builder.cost, float)

    def finite(v: list[float]) -> np.ndarray:
        return np.clip(np.asarray(v, float), -inf, inf)

    lp.col_lower_, lp.col_upper_ = finite(builder.lb), finite(builder.ub)
    lp.row_lower_, lp.row_upper_ = finite(builder.row_lo), finite(builder.row_hi)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = A.indptr.astype(np.int32)
    lp.a_matrix_.index_ = A.indices.astype(np.int32)
    lp.a_matrix_.value_ = A.data
    lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = builder.n_cols, builder.n_rows
    lp.integrality_ = [highspy.HighsVarType.kInteger if i else highspy.HighsVarType.kContinuous
                       for i in builder.integer]
    h = new_highs()
    for key, val in options.items():
        if h.setOptionValue(key, val) == highspy.HighsStatus.kError:
            raise RuntimeError(f"highs_model: HiGHS refused option {key} = {val!r}")
    if h.passModel(lp) == highspy.HighsStatus.kError:
        raise RuntimeError("highs_model: HiGHS refused the model")
    return h
