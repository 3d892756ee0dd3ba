"""The tube-based temporal logic tree (tTLT): Definition 2.3, construction, online synthesis.

* :mod:`hierstl.ttlt.tree` — tube and operator nodes, the tree, text form and plots;
* :mod:`hierstl.ttlt.atoms` — predicates and state formulas as sets (leaves);
* :mod:`hierstl.ttlt.construct` — the entry point (Lemma 2.1 / Algorithm 1): construction by
  backward reachability (reconstruction of tTLT-Construction of [27]), split by concern into
  :mod:`~hierstl.ttlt.model` (the data of Pre), :mod:`~hierstl.ttlt.analysis` (formula
  analysis), :mod:`~hierstl.ttlt.conjunction` (the leak-free sequenced conjunction, ours),
  :mod:`~hierstl.ttlt.branches` (orders and disjunctions as branches),
  :mod:`~hierstl.ttlt.plan` (what the online synthesis reads), :mod:`~hierstl.ttlt.explain`
  (why a root set is empty; the errors are in :mod:`hierstl.errors`); the general construction
  for every other PNF formula in :mod:`~hierstl.ttlt.obligations` (tubes over modes of pending
  obligations) and :mod:`~hierstl.ttlt.general` (its tree and plan);
* :mod:`hierstl.ttlt.online` — feasible input sets U(z_k, k), choice rules, task tracking
  (compiled constraint sets in :mod:`hierstl.ttlt._compiled`);
* :mod:`hierstl.ttlt.options` — the options of one construction (one frozen record);
  :mod:`hierstl.ttlt.size` — the horizon cap and tube estimates checked before building.
"""

from .analysis import default_domain
from .atoms import LeafSet, atom_set, lift, state_formula_set
from .construct import construct, construct_abstract, construct_concrete
from .explain import contains_point, explain_unsatisfiable, is_empty_set
from .model import BackwardModel
from .options import MAX_BRANCHES, MAX_TUBES, ConstructionOptions
from .plan import DisjunctionPlan, ModePlan, Plan, TaskPlan
from .size import MAX_HORIZON
from .tree import TTLT, Operator, OperatorKind, Tube, piece_count

__all__ = [
    "MAX_BRANCHES",
    "MAX_HORIZON",
    "MAX_TUBES",
    "ConstructionOptions",
    "ModePlan",
    "TTLT",
    "BackwardModel",
    "DisjunctionPlan",
    "LeafSet",
    "Operator",
    "OperatorKind",
    "Plan",
    "TaskPlan",
    "Tube",
    "atom_set",
    "construct",
    "construct_abstract",
    "construct_concrete",
    "default_domain",
    "explain_unsatisfiable",
    "contains_point",
    "is_empty_set",
    "lift",
    "piece_count",
    "state_formula_set",
]
