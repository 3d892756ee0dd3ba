"""Predicates and state formulas as sets: the leaves of the tTLT.

An atom μ with robustness v(y) = ±g(y) − m (see :class:`hierstl.stl.Atom`) stands for the set
{y : v(y) ≥ 0} in the output space. This module turns atoms and *state formulas* (∧/∨ of atoms,
⊤, ⊥: formulas without temporal operators) into unions of polytopes, says for every result how it
relates to the true set, and lifts output sets to the state space through y = C x.

=========================  =====================================================  ==========
atom                       set                                                    flag
=========================  =====================================================  ==========
affine  a·y + b − m ≥ 0    half-space {−a·y ≤ b − m}                              EXACT
¬affine                    half-space {a·y ≤ −b − m}                              EXACT
region  min_i (b_i − A_i y)/‖A_i‖ − m ≥ 0    polytope {A_i y ≤ b_i − m‖A_i‖}      EXACT
¬region                    ⋃_i {A_i y ≥ b_i + m‖A_i‖} ∩ domain                    EXACT in
                                                                                  the domain
ball  r − ‖y − c‖ − m ≥ 0  inscribed n-gon of B(c, r − m)                         INNER
¬ball                      domain minus the circumscribed n-gon of B(c, r + m)   INNER
callable predicate         refused (no set representation)                        —
=========================  =====================================================  ==========

Strict atoms (``v > 0``, e.g. ¬μ produced by PNF conversion) are represented by their closure
{v ≥ 0}; the two differ only on the boundary {v = 0}. This matches the robust semantics
(ρ ≥ 0 ⇔ satisfaction, Definition 2.2 and the sentence after it), which is what every guarantee
of this package is stated in.

``domain`` is a bounded polytope in the output space (the workspace) used to bound
complements. States outside it are treated as violating the formula: exact when the formula
implies G_[0,∞)(y ∈ domain) (Section V: the domain is X^ε itself), an inner approximation
otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hierstl.errors import UnsupportedFormulaError
from hierstl.sets import Approximation, Ball, Polytope, PolytopeUnion, combine
from hierstl.stl import (
    AffineFunction,
    And,
    Atom,
    FalseFormula,
    Formula,
    NormBallFunction,
    Or,
    RegionFunction,
    TrueFormula,
    format_formula,
)

__all__ = [
    "LeafSet",
    "atom_set",
    "is_state_formula",
    "lift",
    "state_formula_set",
]

SetLike = Polytope | PolytopeUnion



@dataclass(frozen=True)
class LeafSet:
    """A set for a state formula, with its flag and the remarks that justify the flag.

    ``set`` is ``None`` for the whole space. ``notes`` hold one line per approximated atom
    (e.g. the Hausdorff bound of an inscribed polygon).

    Attributes
    ----------
    set : PolytopeUnion or None
        The set in the output space (``None``: the whole space).
    approximation : Approximation
        How ``set`` relates to the exact set of the formula (EXACT, INNER or OUTER).
    notes : tuple of str
        One remark per approximated atom.
    """

    set: PolytopeUnion | None
    approximation: Approximation
    notes: tuple[str, ...] = ()


def _text(f: Formula) -> str:
    try:
        return format_formula(f)
    except Exception:  # pragma: no cover - formatting is best effort
        return repr(f)


def is_state_formula(f: Formula) -> bool:
    """True for ⊤, ⊥, atoms and ∧/∨ of state formulas (no temporal operator).

    Parameters
    ----------
    f : Formula
        The formula.

    Returns
    -------
    bool
    """
    if isinstance(f, Atom | TrueFormula | FalseFormula):
        return True
    if isinstance(f, And | Or):
        return all(is_state_formula(c) for c in f.children)
    return False


def _union(pieces: list[Polytope], n: int, flag: Approximation) -> PolytopeUnion:
    pieces = [p for p in pieces if not p.is_empty()]
    return PolytopeUnion(tuple(pieces), n, flag)


def _pad(a: np.ndarray, n_y: int, who: str) -> np.ndarray:
    if a.shape[-1] > n_y:
        raise ValueError(f"{who}: predicate uses {a.shape[-1]} output components, n_y = {n_y}")
    if a.shape[-1] < n_y:
        pad = [(0, 0)] * (a.ndim - 1) + [(0, n_y - a.shape[-1])]
        a = np.pad(a, pad)
    return a


def _complement_in_domain(
    A: np.ndarray, b: np.ndarray, domain: Polytope | None, who: str
) -> list[Polytope]:
    """Pieces of {y : A_i y ≥ b_i for some i} ∩ domain (rows unit-norm)."""
    if domain is None:
        raise UnsupportedFormulaError(
            f"{who}: the complement of a region is a union of half-spaces and needs a bounded "
            "domain (workspace); pass domain= or add a conjunct G[0,inf)(y in X) with a bounded X"
        )
    out: list[Polytope] = []
    for i in range(A.shape[0]):
        half = Polytope(-A[i : i + 1], -b[i : i + 1])
        out.append(domain.intersect(half))
    return out


def atom_set(
    atom: Atom, n_y: int, domain: Polytope | None = None, ball_facets: int = 64
) -> LeafSet:
    """The set {y : v(y) ≥ 0} of an atom in the output space (table in the module docstring).

    Parameters
    ----------
    atom
        The atom (margin included, so atoms of φ^ε give the tightened sets).
    n_y
        Output dimension.
    domain
        Bounded output-space polytope for complements (see module docstring).
    ball_facets
        Number of facets of the polygons replacing norm balls.

    Raises
    ------
    UnsupportedFormulaError
        For predicates without a set representation, naming the atom.
    """
    who = f"atom {_text(atom)}"
    fn = atom.function
    m = float(atom.margin)
    if isinstance(fn, AffineFunction):
        a = _pad(np.asarray(fn.a, float), n_y, who)
        b = float(fn.b)
        if not np.any(a):  # constant predicate (exactly zero coefficients)
            ok = (-b - m >= 0) if atom.negated else (b - m >= 0)
            s = None if ok else PolytopeUnion((), n_y)
            return LeafSet(s, Approximation.EXACT)
        if atom.negated:
            P = Polytope(a[None, :], np.array([-b - m]))
        else:
            P = Polytope(-a[None, :], np.array([b - m]))
        return LeafSet(_union([P], n_y, Approximation.EXACT), Approximation.EXACT)
    if isinstance(fn, RegionFunction):
        An, bn = fn.normalized
        An = _pad(np.asarray(An, float), n_y, who)
        bn = np.asarray(bn, float)
        if not atom.negated:
            P = Polytope(An, bn - m)
            return LeafSet(_union([P], n_y, Approximation.EXACT), Approximation.EXACT)
        pieces = _complement_in_domain(An, bn + m, domain, who)
        return LeafSet(_union(pieces, n_y, Approximation.EXACT), Approximation.EXACT)
    if isinstance(fn, NormBallFunction):
        c = np.zeros(n_y) if fn.center is None else _pad(np.asarray(fn.center, float), n_y, who)
        if not atom.negated:
            r = fn.radius - m
            if r < 0:
                return LeafSet(PolytopeUnion((), n_y), Approximation.EXACT)
            if r == 0:
                return LeafSet(_union([Polytope.point(c)], n_y, Approximation.EXACT),
                               Approximation.EXACT)
            ball = Ball(c, r)
            P = ball.inner_polytope(ball_facets).with_approximation(Approximation.INNER)
            err = Ball.inner_error(r, ball_facets)
            note = (f"{who}: ball radius {r:g} replaced by its inscribed {ball_facets}-gon "
                    f"(INNER, Hausdorff error {err:.3g})")
            return LeafSet(_union([P], n_y, Approximation.INNER), Approximation.INNER, (note,))
        r = fn.radius + m  # ‖y − c‖ ≥ r
        if r <= 0:
            return LeafSet(None, Approximation.EXACT)
        outer = Ball(c, r).outer_polytope(ball_facets)
        pieces = _complement_in_domain(np.asarray(outer.A), np.asarray(outer.b), domain, who)
        err = Ball.outer_error(r, ball_facets)
        note = (f"{who}: complement of ball radius {r:g} replaced by the complement of its "
                f"circumscribed {ball_facets}-gon (INNER, Hausdorff error {err:.3g})")
        flag = Approximation.INNER
        return LeafSet(_union([p.with_approximation(flag) for p in pieces], n_y, flag), flag,
                       (note,))
    raise UnsupportedFormulaError(
        f"{who}: predicate {type(fn).__name__} has no set representation; use affine, region "
        "or norm-ball predicates"
    )


def _intersect(a: SetLike | None, b: SetLike | None) -> SetLike | None:
    if a is None:
        return b
    if b is None:
        return a
    r = a.intersect(b)
    return r.simplify() if isinstance(r, PolytopeUnion) else r


def state_formula_set(
    f: Formula, n_y: int, domain: Polytope | None = None, ball_facets: int = 64
) -> LeafSet:
    """Set of a state formula (∧ → intersection, ∨ → union, exact set operations).

    Parameters
    ----------
    f : Formula
        A state formula: ⊤, ⊥, an atom or ∧/∨ of state formulas.
    n_y : int
        Output dimension.
    domain : Polytope, optional
        Bounded output-space polytope for complements (see :func:`atom_set`).
    ball_facets : int, default 64
        Number of facets of the polygons replacing norm balls.

    Returns
    -------
    LeafSet
        The set, its approximation flag and the notes of its approximated atoms.

    Raises
    ------
    UnsupportedFormulaError
        If ``f`` contains a temporal operator (naming the subformula) or an unsupported atom.
    """
    if isinstance(f, TrueFormula):
        return LeafSet(None, Approximation.EXACT)
    if isinstance(f, FalseFormula):
        return LeafSet(PolytopeUnion((), n_y), Approximation.EXACT)
    if isinstance(f, Atom):
        return atom_set(f, n_y, domain, ball_facets)
    if isinstance(f, And | Or):
        parts = [state_formula_set(c, n_y, domain, ball_facets) for c in f.children]
        flag = combine(p.approximation for p in parts)
        notes = tuple(n for p in parts for n in p.notes)
        if isinstance(f, And):
            s: SetLike | None = None
            for p in parts:
                s = _intersect(s, p.set)
        else:
            given = [p.set for p in parts if p.set is not None]
            if len(given) < len(parts):  # a disjunct is the whole space
                s = None
            else:
                s = PolytopeUnion.of(given, n_y).simplify()
        if isinstance(s, Polytope):
            s = PolytopeUnion((s,), n_y, s.approximation)
        return LeafSet(s, flag, notes)
    raise UnsupportedFormulaError(
        f"subformula {_text(f)} is not a state formula (it contains a temporal operator) "
        "where one is required"
    )


def lift(s: SetLike | None, C: np.ndarray) -> PolytopeUnion | None:
    """Preimage {x : C x ∈ s} of an output-space set (exact); ``None`` stays the whole space.

    Parameters
    ----------
    s : Polytope or PolytopeUnion or None
        Set in the output space (``None``: the whole space).
    C : numpy.ndarray
        Output matrix ``(n_y, n_x)`` of y = C x.

    Returns
    -------
    PolytopeUnion or None
        The set in the state space (``s`` itself when ``C`` is the identity).
    """
    if s is None:
        return None
    C = np.asarray(C, float)
    if isinstance(s, Polytope):
        s = PolytopeUnion((s,), s.dim, s.approximation)
    if C.shape[0] == C.shape[1] and np.allclose(C, np.eye(C.shape[0])):
        return s
    return PolytopeUnion(tuple(p.preimage(C) for p in s.pieces), C.shape[1], s.approximation)
