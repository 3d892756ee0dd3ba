"""The specification shapes of issue 12 (stlpy's benchmark scenarios as a user writes them) on a
fixed workspace of Section V's Σ′₁ (our layout: X = [0, 20] × [0, 12], obstacle O)."""

from __future__ import annotations

from hierstl.sets import Polytope

LAYOUT = {
    "X": ((0.0, 0.0), (20.0, 12.0)),
    "O": ((8.0, 4.0), (12.0, 8.0)),
    "T1": ((13.0, 8.0), (15.0, 10.0)),
    "T2": ((3.0, 8.0), (5.0, 10.0)),
    "Goal": ((16.0, 1.0), (18.0, 3.0)),
    "A1": ((1.0, 9.0), (3.0, 11.0)), "A2": ((13.0, 1.0), (15.0, 3.0)),
    "B1": ((6.0, 1.0), (8.0, 3.0)), "B2": ((17.0, 9.0), (19.0, 11.0)),
    "C1": ((9.0, 9.0), (11.0, 11.0)), "C2": ((1.0, 4.0), (3.0, 6.0)),
    "D1": ((12.5, 0.0), (13.5, 4.0)), "K1": ((5.0, 9.0), (7.0, 11.0)),
    "D2": ((14.5, 0.0), (15.5, 4.0)), "K2": ((16.0, 9.0), (18.0, 11.0)),
}

SHAPES = {
    "reach_avoid": "G[0,20](X & !O) & F[0,20] Goal",
    "either_or": "F[0,17.5](G[0,2.5] T1 | G[0,2.5] T2) & G[0,20](X & !O) & F[0,20] Goal",
    "reach_then": "F[0,20](T1 & F[0,5] Goal)",
    "recurrence": "G[0,20] F[0,5] T1",
    "multitarget": ("G[0,30](X & !O) & F[0,30](A1|A2) & F[0,30](B1|B2) & F[0,30](C1|C2) & "
                    "F[0,30] T1 & F[0,30] T2"),
    "door_puzzle": "G[0,30](X & !O) & (!D1 U[0,30] K1) & (!D2 U[0,30] K2) & F[0,30] Goal",
}

#: A start state inside every shape's satisfiable set (checked by the tests).
Z0 = {
    "reach_avoid": (12.0, 2.0), "either_or": (6.0, 8.0), "reach_then": (8.0, 8.0),
    "recurrence": (4.0, 7.0), "multitarget": (4.0, 7.0), "door_puzzle": (2.0, 2.0),
}


def regions() -> dict[str, Polytope]:
    """The regions as boxes."""
    return {k: Polytope.box(lo, hi) for k, (lo, hi) in LAYOUT.items()}
