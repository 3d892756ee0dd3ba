"""The specification shapes of stlpy's benchmark scenarios, on the Section V workspace.

The general tTLT construction is shown on the kinds of formula stlpy's benchmarks use — reach
and avoid, either-or, a sequence, recurrence, many targets in any order, doors and keys — as a
user writes them, over one layout of boxes in the Section V workspace
``X = [0, 20] × [0, 12]`` with the obstacle ``O = [8, 12] × [4, 8]``. The layout and the initial
states are ours (each initial state is one from which the shape is satisfiable on Σ′₁ with
ε = 0.6); the shapes follow the structure of stlpy's scenarios, not their geometry.
"""

from __future__ import annotations

from hierstl.sets import Polytope

__all__ = ["LAYOUT", "SHAPES", "shape_regions"]

#: Name → (lower corner, upper corner) of each box of the layout.
LAYOUT: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "X": ((0.0, 0.0), (20.0, 12.0)), "O": ((8.0, 4.0), (12.0, 8.0)),
    "T1": ((13.0, 8.0), (15.0, 10.0)), "T2": ((3.0, 8.0), (5.0, 10.0)),
    "Goal": ((16.0, 1.0), (18.0, 3.0)),
    "A1": ((1.0, 9.0), (3.0, 11.0)), "A2": ((13.0, 1.0), (15.0, 3.0)),
    "B1": ((6.0, 1.0), (8.0, 3.0)), "B2": ((17.0, 9.0), (19.0, 11.0)),
    "C1": ((9.0, 9.0), (11.0, 11.0)), "C2": ((1.0, 4.0), (3.0, 6.0)),
    "D1": ((12.5, 0.0), (13.5, 4.0)), "K1": ((5.0, 9.0), (7.0, 11.0)),
    "D2": ((14.5, 0.0), (15.5, 4.0)), "K2": ((16.0, 9.0), (18.0, 11.0)),
}

#: Shape name → (formula text over the regions of :data:`LAYOUT`, initial state z₀).
SHAPES: dict[str, tuple[str, tuple[float, float]]] = {
    "ReachAvoid": ("G[0,20](X & !O) & F[0,20] Goal", (12.0, 2.0)),
    "EitherOr": ("F[0,17.5](G[0,2.5] T1 | G[0,2.5] T2) & G[0,20](X & !O) & F[0,20] Goal",
                 (6.0, 8.0)),
    "reach A, then B within 5 s": ("F[0,20](T1 & F[0,5] Goal)", (8.0, 8.0)),
    "recurrence": ("G[0,20] F[0,5] T1", (4.0, 7.0)),
    "RandomMultitarget (5 groups)": (
        "G[0,30](X & !O) & F[0,30](A1|A2) & F[0,30](B1|B2) & F[0,30](C1|C2) & F[0,30] T1 & "
        "F[0,30] T2", (4.0, 7.0)),
    "DoorPuzzle (2 doors)": (
        "G[0,30](X & !O) & (!D1 U[0,30] K1) & (!D2 U[0,30] K2) & F[0,30] Goal", (2.0, 2.0)),
}


def shape_regions() -> dict[str, Polytope]:
    """The boxes of :data:`LAYOUT` as polytopes, by name.

    Returns
    -------
    dict of str to Polytope
    """
    return {name: Polytope.box(lo, hi) for name, (lo, hi) in LAYOUT.items()}
