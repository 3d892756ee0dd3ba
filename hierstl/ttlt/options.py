"""The options of one tTLT construction, as one frozen record threaded through every call.

:func:`hierstl.ttlt.construct` takes them as keyword arguments (documented there), checks them
once (:meth:`ConstructionOptions.checked`) and passes the record down to the sequenced and the
general construction.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hierstl.errors import ArgumentError
from hierstl.sets import Polytope

from .size import MAX_HORIZON

__all__ = ["MAX_BRANCHES", "MAX_TUBES", "OVERLAP_MODES", "ConstructionOptions"]

#: Default of ``construct(max_branches=...)``: most branches of the sequenced construction.
MAX_BRANCHES = 24
#: Default of ``construct(max_tubes=...)``: most tubes (step sets) of either construction.
MAX_TUBES = 20000
#: The values of ``construct(overlap=...)``.
OVERLAP_MODES = ("auto", "subsets", "orders", "refuse", "intersect")
_ENGINES = ("auto", "sets", "planar")


@dataclass(frozen=True)
class ConstructionOptions:
    """What :func:`hierstl.ttlt.construct` was asked for (see its parameters).

    Attributes
    ----------
    domain : Polytope or None
        Bounded output-space polytope for complements (resolved by ``construct``).
    ball_facets : int
        Facets of the polygons replacing norm balls.
    overlap : str
        One of :data:`OVERLAP_MODES`.
    invariant_max_iter : int
        Iteration cap of invariant sets and unbounded reach fixpoints.
    engine : str
        ``"auto"``, ``"sets"`` or ``"planar"``.
    max_branches : int
        Most branches of the sequenced construction.
    max_tubes : int
        Most tubes (step sets) of either construction.
    max_horizon : int
        Most steps the construction looks ahead.
    """

    domain: Polytope | None = None
    ball_facets: int = 64
    overlap: str = "auto"
    invariant_max_iter: int = 500
    engine: str = "auto"
    max_branches: int = MAX_BRANCHES
    max_tubes: int = MAX_TUBES
    max_horizon: int = MAX_HORIZON

    def checked(self, n_y: int, n_u: int) -> ConstructionOptions:
        """The options validated for a model with ``n_y`` outputs and ``n_u`` inputs (integers
        normalized to ``int``); ``ValueError`` naming the argument otherwise.

        Parameters
        ----------
        n_y : int
            Output dimension of the model.
        n_u : int
            Input dimension of the model.

        Returns
        -------
        ConstructionOptions
        """
        if self.overlap not in OVERLAP_MODES:
            raise ArgumentError("construct: overlap must be 'auto', 'subsets', 'orders', 'refuse' "
                             f"or 'intersect', got {self.overlap!r}")
        min_facets = max(3, 2 * n_y, 2 * n_u)
        if not _is_int(self.ball_facets) or self.ball_facets < min_facets:
            raise ArgumentError(f"construct: argument ball_facets must be an integer >= "
                             f"{min_facets} (facets of the polygons replacing norm balls), got "
                             f"{self.ball_facets!r}")
        if self.domain is not None and (not isinstance(self.domain, Polytope)
                                        or self.domain.dim != n_y):
            raise ArgumentError(f"construct: domain must be a Polytope of dimension n_y = {n_y}")
        if self.engine not in _ENGINES:
            raise ArgumentError("construct: engine must be 'auto', 'sets' or 'planar', got "
                             f"{self.engine!r}")
        for name in ("max_branches", "max_tubes", "max_horizon"):
            val = getattr(self, name)
            if not _is_int(val) or val < 1:
                raise ArgumentError(f"construct: {name} must be an integer >= 1, got {val!r}")
        return replace(self, ball_facets=int(self.ball_facets),
                       max_branches=int(self.max_branches), max_tubes=int(self.max_tubes),
                       max_horizon=int(self.max_horizon))


def _is_int(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | np.integer)
