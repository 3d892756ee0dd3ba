"""The tube-based temporal logic tree (tTLT): Definition 2.3, construction, online synthesis.

* :mod:`hierstl.ttlt.tree` — tube and operator nodes, the tree, text form and plots;
* :mod:`hierstl.ttlt.atoms` — predicates and state formulas as sets (leaves);
* :mod:`hierstl.ttlt.construct` — construction by backward reachability (reconstruction of
  tTLT-Construction of [27]; the leak-free sequenced conjunction
  and the branches of a top-level disjunction are ours);
* :mod:`hierstl.ttlt.online` — feasible input sets U(z_k, k), choice rules, task tracking.
"""

from .atoms import LeafSet, UnsupportedFormulaError, atom_set, lift, state_formula_set
from .construct import (
    BackwardModel,
    DisjunctionPlan,
    OverlapError,
    Plan,
    TaskPlan,
    construct,
    construct_abstract,
    construct_concrete,
    default_domain,
    explain_unsatisfiable,
)
from .tree import EMPTY, TTLT, Operator, OperatorKind, Tube, piece_count

__all__ = [
    "EMPTY",
    "TTLT",
    "BackwardModel",
    "DisjunctionPlan",
    "LeafSet",
    "Operator",
    "OperatorKind",
    "OverlapError",
    "Plan",
    "TaskPlan",
    "Tube",
    "UnsupportedFormulaError",
    "atom_set",
    "construct",
    "construct_abstract",
    "construct_concrete",
    "default_domain",
    "explain_unsatisfiable",
    "lift",
    "piece_count",
    "state_formula_set",
]
