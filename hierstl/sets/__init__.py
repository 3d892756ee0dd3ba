"""Set layer: polytopes, unions, balls, controlled predecessors and invariant sets.

Bottom layer of :mod:`hierstl`: of the rest of the package it imports only the bottom helpers
:mod:`hierstl._validation` and :mod:`hierstl.errors`, nothing above. Every set-valued result
carries an :class:`Approximation` flag (EXACT / INNER / OUTER / UNKNOWN, rules in
:mod:`hierstl.sets.approximation`); one tolerance policy applies throughout
(:mod:`hierstl.sets.tolerance`).
"""

from .approximation import Approximation, combine, flip, require
from .ball import Ball
from .polytope import Polytope, convex_hull
from .reach import (
    Predecessor,
    backward_reachable_tube,
    controlled_predecessor,
    maximal_controlled_invariant,
)
from .union import PolytopeUnion

__all__ = [
    "Approximation",
    "Ball",
    "Polytope",
    "PolytopeUnion",
    "Predecessor",
    "backward_reachable_tube",
    "combine",
    "controlled_predecessor",
    "convex_hull",
    "flip",
    "maximal_controlled_invariant",
    "require",
]
