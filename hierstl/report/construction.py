"""The tTLT construction as the computation chapter shows it: what it builds and what it refuses
(in its own words), and how its cost grows with the window length."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

from .book_table import Table
from .environment import median_seconds

__all__ = ["ConstructionGrowth", "construction_growth", "construction_support"]


@dataclass(frozen=True)
class ConstructionGrowth:
    """Algorithm 1 on ``F_[0,b] S1`` alone and with ``G_[0,∞)(X ∧ ¬O)``, for growing ``b``.

    ``*_facets`` count the facets of the root set at ``k = 0`` (summed over its convex pieces):
    the cost of a backward step follows them.

    Attributes
    ----------
    windows : tuple of float
        The window ends ``b`` in seconds.
    reach_seconds : tuple of float
        Median seconds of Algorithm 1 on ``F_[0,b] S1`` alone.
    reach_safe_seconds : tuple of float
        Median seconds with the safety conjunct ``G_[0,∞)(X ∧ ¬O)``.
    reach_facets : tuple of int
        Facets of the root set at ``k = 0`` of ``F_[0,b] S1`` alone.
    reach_safe_facets : tuple of int
        Facets of the root set at ``k = 0`` with the safety conjunct.
    """

    windows: tuple[float, ...]
    reach_seconds: tuple[float, ...]
    reach_safe_seconds: tuple[float, ...]
    reach_facets: tuple[int, ...]
    reach_safe_facets: tuple[int, ...]

    def table(self) -> Table:
        """One row per window end ``b``."""
        rows = [(f"{b:g}", f"{1e3 * t1:.2f}", f"{f1}", f"{1e3 * t2:.2f}", f"{f2}")
                for b, t1, f1, t2, f2 in zip(self.windows, self.reach_seconds, self.reach_facets,
                                             self.reach_safe_seconds, self.reach_safe_facets,
                                             strict=True)]
        return Table(("b (s)", "F alone (ms)", "facets at k = 0", "with G(X ∧ ¬O) (ms)",
                      "facets at k = 0"), rows, title="Algorithm 1 against the window length")


def _root_facets(tree: Any) -> int:
    return int(sum(len(piece.b) for piece in tree.root.at(0).pieces))


def construction_growth(scenario: Any, windows: Sequence[float], *, repeat: int = 5
                        ) -> ConstructionGrowth:
    """Time Algorithm 1 (:func:`hierstl.hierarchy.initialize`) on ``F_[0,b] S1`` with and without
    the safety conjunct, and count the facets of each root set.

    Parameters
    ----------
    scenario : Scenario
        Supplies the abstract system, ε and the regions ``S1``, ``X`` and ``O``.
    windows : sequence of float
        The window ends ``b`` in seconds.
    repeat : int, default 5
        Timed repeats of each construction (the median is taken).

    Returns
    -------
    ConstructionGrowth

    Raises
    ------
    ValueError
        If ``repeat`` is not a positive integer.
    """
    from hierstl.hierarchy import initialize
    from hierstl.stl import parse

    out: dict[str, list[Any]] = {"t1": [], "t2": [], "f1": [], "f2": []}
    for b in windows:
        for key, text in (("1", f"F[0,{b:g}] S1"), ("2", f"G[0,inf)(X & !O) & F[0,{b:g}] S1")):
            formula = parse(text, predicates=scenario.regions)
            out["t" + key].append(median_seconds(
                partial(initialize, scenario.abstract, formula, scenario.eps), repeat=repeat))
            out["f" + key].append(_root_facets(initialize(scenario.abstract, formula,
                                                          scenario.eps)))
    return ConstructionGrowth(tuple(float(b) for b in windows), tuple(out["t1"]),
                              tuple(out["t2"]), tuple(out["f1"]), tuple(out["f2"]))


def construction_support(abstract: Any, eps: float, formulas: Sequence[str],
                         predicates: Mapping[str, Any]) -> Table:
    """Which formulas the tTLT construction builds and which it refuses, in its own words.

    Each formula is parsed and handed to :func:`hierstl.hierarchy.initialize`; the row shows
    the tree's guarantee (EXACT, INNER …) or the construction's refusal message, so a chapter
    states what the construction supports by running it, not by describing it.

    Parameters
    ----------
    abstract : AbstractSystem
        The system the trees are built on.
    eps : float
        The precision ε the formulas are tightened by.
    formulas : sequence of str
        Formula texts (parsed with ``predicates``).
    predicates : Mapping of str to Polytope
        The named regions the formulas use.

    Returns
    -------
    Table
        Columns formula, built, what the construction says.
    """
    from hierstl.errors import HierstlError
    from hierstl.hierarchy import initialize
    from hierstl.stl import parse

    rows = []
    for text in formulas:
        try:
            tree = initialize(abstract, parse(text, predicates=predicates), eps)
        except HierstlError as exc:
            rows.append((text, "refused", f"{type(exc).__name__}: {exc}"))
        else:
            rows.append((text, "built", f"{tree.approximation.name}: {tree.guarantee}"))
    return Table(("formula", "built", "what the construction says"), rows)
