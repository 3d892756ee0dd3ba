"""Checks of Definitions 3.1–3.3 and Theorem 3.1 (Yu & Dimarogonas), each with a frozen report.

Every check returns a :class:`CheckReport` (or a :class:`CompositeReport` of several) with a
:class:`Verdict` — ``CERTIFIED`` (an exact bound or a sound upper bound, said which),
``FALSIFIED`` (a witness confirmed through the real maps) or ``INCONCLUSIVE``. Exact
certification is available when Σ and Σ′ carry :class:`~hierstl.sets.affine.AffineDynamics` and
the interface is an :class:`~hierstl.interface.AffineInterface`; anything else (general callables)
is searched for counterexamples.

Modules, by concern:

* :mod:`~hierstl.relation.reports` — verdicts, witnesses and reports;
* :mod:`~hierstl.relation.functions` — class-K∞ functions and ``V = ‖S(x − Pz)‖`` (Def. 3.2);
* :mod:`~hierstl.relation.supremum` — exact / bracketed suprema over sums of linear images;
* :mod:`~hierstl.relation.affine_pair` — the error dynamics of an affine triple;
* :mod:`~hierstl.relation.readings` — common arguments and the disturbance readings;
* :mod:`~hierstl.relation.witness` — counterexample search and witness confirmation;
* :mod:`~hierstl.relation.admissibility` — Definition 3.1;
* :mod:`~hierstl.relation.simulation_function` — Definition 3.2, inequalities (5) and (6);
* :mod:`~hierstl.relation.simulation_relation` — Definition 3.3;
* :mod:`~hierstl.relation.theorem31` — Theorem 3.1, inequality (7).

The paper's example systems are in :mod:`hierstl.examples` (``example41_systems``,
``section5_systems``).
"""

from .admissibility import check_admissibility, literal_admissibility_witness
from .functions import KFunction, KLike, LinearK, NormSimulationFunction, as_kinf
from .reports import TOL, CheckReport, CompositeReport, Verdict, Witness, conjoin_verdicts
from .simulation_function import check_simulation_function
from .simulation_relation import check_relation
from .supremum import N_CIRCLE, NormSup, Term, max_linear, max_norm
from .theorem31 import check_theorem31

__all__ = [
    "N_CIRCLE",
    "TOL",
    "CheckReport",
    "CompositeReport",
    "KFunction",
    "KLike",
    "LinearK",
    "NormSimulationFunction",
    "NormSup",
    "Term",
    "Verdict",
    "Witness",
    "as_kinf",
    "check_admissibility",
    "check_relation",
    "check_simulation_function",
    "check_theorem31",
    "conjoin_verdicts",
    "literal_admissibility_witness",
    "max_linear",
    "max_norm",
]
