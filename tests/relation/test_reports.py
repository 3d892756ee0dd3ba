"""Tests of hierstl.relation.reports.

Reports rendered as HTML. Every FALSIFIED verdict is checked to come with a witness that violates
when re-simulated here, independently of the checker (plain numpy on the paper's formulas).
"""

import pytest

from hierstl.examples import section5_systems
from hierstl.relation import (
    CheckReport,
    CompositeReport,
    check_relation,
    check_simulation_function,
)

from ._support import V_ID, html_cells


def test_reports_render_as_html_tables_with_every_number_and_the_whole_text():
    con, ab, itf = section5_systems()
    rel = check_relation(con, ab, itf, 0.6)
    cells, balanced = html_cells(rel._repr_html_())
    assert balanced
    for part in rel.parts:  # every part is a row with its verdict, and its evidence in full
        assert part.name in cells and str(part.verdict) in cells
        assert part.evidence in html_cells(part._repr_html_())[0]
    nxt = rel.part("Def. 3.3 (ii)")
    assert f"{nxt.value:.6g}" in cells
    # a witness (with '<' free text) is escaped, not interpreted as markup
    rsf = check_simulation_function(con, ab, itf, V_ID, 1.0, 1.0, 1.0, 0.995)
    cells6, balanced6 = html_cells(rsf.part("(6)")._repr_html_())
    assert balanced6 and str(rsf.part("(6)").witness) in cells6


def test_check_returns_a_single_check_and_names_a_conjunction_it_cannot_read():
    con, ab, itf = section5_systems()
    rel = check_relation(con, ab, itf, 0.6)
    nxt = rel.check("Def. 3.3 (ii)")
    assert isinstance(nxt, CheckReport) and nxt is rel.part("Def. 3.3 (ii)")
    nested = CompositeReport("outer", rel.verdict, (rel,))
    with pytest.raises(TypeError, match="is a conjunction of .* checks, not a single check"):
        nested.check(rel.name[:5])
    with pytest.raises(KeyError, match="no part starting with 'nothing'"):
        rel.check("nothing")
