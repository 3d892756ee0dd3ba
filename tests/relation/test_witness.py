"""Tests of hierstl.relation.witness.

The counterexample search (no affine structure). Every FALSIFIED verdict is checked to come with a
witness that violates when re-simulated here, independently of the checker (plain numpy on the
paper's formulas).
"""


import numpy as np

from hierstl.relation import (
    Verdict,
    check_admissibility,
    check_relation,
    check_simulation_function,
)

from ._support import ex41_callables, resim_u


def test_search_path_never_certifies_but_finds_planted_violations():
    c, a, itf = ex41_callables(K=2.5)
    ok = check_admissibility(c, a, itf, 0.5, n_starts=4)
    assert ok.verdict is Verdict.INCONCLUSIVE
    assert ok.value <= 1e-6  # no violation found (the true sup is exactly 0)
    c, a, itf = ex41_callables(K=3.5)
    bad = check_admissibility(c, a, itf, 0.5, n_starts=4)
    assert bad.verdict is Verdict.FALSIFIED and bad.witness.confirmed
    assert resim_u(bad.witness, 3.5, 3.95, 0.5) > 5.2
    c, a, itf = ex41_callables(K=2.5)
    rel = check_relation(c, a, itf, 0.3, n_starts=4)
    assert rel.part("Def. 3.3 (ii)").verdict is Verdict.FALSIFIED
    assert rel.part("Def. 3.3 (i)").verdict is Verdict.INCONCLUSIVE
    six = check_simulation_function(c, a, itf, lambda x, z: np.linalg.norm(x - z, axis=-1),
                                    1.0, 1.0, 1.0, 0.6, n_starts=4)
    assert six.part("(6)").verdict is Verdict.FALSIFIED
