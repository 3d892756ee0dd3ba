"""Signal temporal logic: syntax (PNF grammar (2)), predicates, parser, semantics, φ^ε.

Bottom layer: of the rest of :mod:`hierstl` it imports only the bottom helpers
(:mod:`hierstl.errors`, :mod:`hierstl._validation`, :mod:`hierstl._memo`,
:mod:`hierstl._docstrings`). See

* :mod:`hierstl.stl.syntax` — formula nodes, PNF conversion (with ``Release``), tightening;
* :mod:`hierstl.stl.predicates` — predicate functions g_μ with Lipschitz constants;
* :mod:`hierstl.stl.parse` — the text syntax and :class:`ParseError`;
* :mod:`hierstl.stl.semantics` — Definitions 2.1 and 2.2 on sampled finite traces.
"""

from .parse import normalize_predicates, parse
from .predicates import (
    AffineFunction,
    CallableFunction,
    NormBallFunction,
    PredicateFunction,
    RegionFunction,
)
from .printing import format_formula
from .semantics import robustness, satisfied, time_tolerance, window_indices
from .syntax import (
    Always,
    And,
    Atom,
    BinaryTemporal,
    Eventually,
    FalseFormula,
    Formula,
    Interval,
    Junction,
    Not,
    Or,
    Release,
    TrueFormula,
    UnaryTemporal,
    Until,
    to_pnf,
)

__all__ = [
    "AffineFunction",
    "Always",
    "And",
    "Atom",
    "BinaryTemporal",
    "CallableFunction",
    "Eventually",
    "FalseFormula",
    "Formula",
    "Interval",
    "Junction",
    "normalize_predicates",
    "NormBallFunction",
    "Not",
    "Or",
    "PredicateFunction",
    "RegionFunction",
    "Release",
    "TrueFormula",
    "UnaryTemporal",
    "Until",
    "format_formula",
    "parse",
    "robustness",
    "satisfied",
    "time_tolerance",
    "to_pnf",
    "window_indices",
]
