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
from .program import highs_lp, new_highs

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
    lp = highs_lp(builder.matrix(), np.asarray(builder.cost, float), np.asarray(builder.lb),
                  np.asarray(builder.ub), np.asarray(builder.row_lo),
                  np.asarray(builder.row_hi), np.asarray(builder.integer, bool))
    h = new_highs()
    for key, val in options.items():
        if h.setOptionValue(key, val) == highspy.HighsStatus.kError:
            raise RuntimeError(f"highs_model: HiGHS refused option {key} = {val!r}")
    if h.passModel(lp) == highspy.HighsStatus.kError:
        raise RuntimeError("highs_model: HiGHS refused the model")
    return h
