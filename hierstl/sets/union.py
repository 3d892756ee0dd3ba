"""Finite unions of convex polytopes, ``⋃ᵢ Pᵢ`` (possibly nonconvex, possibly empty)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl._validation import integer_at_least, same_dimension
from hierstl.errors import ArgumentError, ArgumentTypeError

from . import _planar
from . import _polytope_construction as construction
from . import _polytope_metric as metric
from ._set_interface import directions_argument, interface_doc, points_argument
from .approximation import Approximation, combine, flip
from .polytope import Polytope
from .tolerance import BOX_RTOL, VOLUME_ATOL, VOLUME_RTOL, slack

__all__ = ["PolytopeUnion"]


@dataclass(frozen=True, eq=False, init=False)
class PolytopeUnion:
    """A finite union of :class:`Polytope` pieces of one dimension.

    Parameters
    ----------
    pieces
        The polytopes (any iterable); may be empty (then ``dim`` is required).
    dim
        Ambient dimension; inferred from the pieces when omitted.
    approximation
        Flag of the union; by default the combination of the pieces' flags. The union's flag is
        the one that counts; piece flags are informative.

    Notes
    -----
    Pieces may overlap. ``==`` is identity; use :meth:`equals`. The attributes ``dim`` and
    ``approximation`` are always resolved (never ``None``).
    """

    pieces: tuple[Polytope, ...]
    dim: int
    approximation: Approximation

    def __init__(self, pieces: Iterable[Polytope] | Polytope, dim: int | None = None,
                 approximation: Approximation | None = None) -> None:
        pieces = tuple(pieces) if not isinstance(pieces, Polytope) else (pieces,)
        for i, p in enumerate(pieces):
            if not isinstance(p, Polytope):
                raise ArgumentTypeError(
                    f"PolytopeUnion: piece {i} is a {type(p).__name__}, not a Polytope"
                )
        dims = {p.dim for p in pieces}
        if dim is not None:
            dims.add(int(dim))
        if not dims:
            raise ArgumentError("PolytopeUnion: an empty union needs dim")
        if len(dims) > 1:
            bad = next(i for i, p in enumerate(pieces) if p.dim != pieces[0].dim)
            raise ArgumentError(
                f"PolytopeUnion: piece {bad} has dimension {pieces[bad].dim}, "
                f"piece 0 has {pieces[0].dim}"
            )
        flag = combine(p.approximation for p in pieces)
        if approximation is not None:
            if not isinstance(approximation, Approximation):
                raise ArgumentTypeError("PolytopeUnion: approximation must be an Approximation")
            flag = combine(flag, approximation)
        object.__setattr__(self, "pieces", pieces)
        object.__setattr__(self, "dim", dims.pop())
        object.__setattr__(self, "approximation", flag)

    @classmethod
    def of(cls, sets: Iterable[Polytope | PolytopeUnion], dim: int | None = None) -> PolytopeUnion:
        """Flatten polytopes and unions into one union.

        Parameters
        ----------
        sets : iterable of Polytope or PolytopeUnion
            The sets.
        dim : int, optional
            The dimension (needed when ``sets`` is empty).

        Returns
        -------
        PolytopeUnion
            Their union.

        Raises
        ------
        ValueError
            Mixed dimensions, or no set and no ``dim``.
        """
        pieces: list[Polytope] = []
        flags: list[Approximation] = []
        for s in sets:
            if isinstance(s, PolytopeUnion):
                pieces.extend(s.pieces)
                flags.append(s.approximation)
                dim = s.dim if dim is None else dim
            elif isinstance(s, Polytope):
                pieces.append(s)
                flags.append(s.approximation)
            else:
                raise ArgumentTypeError(f"PolytopeUnion.of: unsupported {type(s).__name__}")
        return cls(tuple(pieces), dim, combine(flags))

    def __repr__(self) -> str:
        return (
            f"PolytopeUnion(dim={self.dim}, pieces={len(self.pieces)}, "
            f"approximation={self.approximation.name})"
        )

    def __len__(self) -> int:
        return len(self.pieces)

    def __iter__(self):
        return iter(self.pieces)

    def _new(self, pieces: Sequence[Polytope], flag: Approximation | None = None) -> PolytopeUnion:
        return PolytopeUnion(tuple(pieces), self.dim, self.approximation if flag is None else flag)

    # -- queries -----------------------------------------------------------------------------------

    def is_empty(self) -> bool:
        """Whether every piece is empty."""
        return all(p.is_empty() for p in self.pieces)

    def is_bounded(self) -> bool:
        """Whether every piece is bounded."""
        return all(p.is_bounded() for p in self.pieces)

    @interface_doc(
        "PolytopeUnion",
        "Membership in some piece, batched like :meth:`Polytope.contains`.",
    )
    def contains(self, points: Any) -> np.ndarray | bool:
        p = points_argument(points, "contains: points", self.dim)
        out = np.zeros(p.shape[:-1], dtype=bool)
        for q in self.pieces:
            out |= q.contains(p)
        return bool(out) if p.ndim == 1 else out

    @interface_doc(
        "PolytopeUnion",
        "Support function (max over pieces; equals that of the convex hull).",
    )
    def support(self, directions: Any) -> np.ndarray | float:
        d = directions_argument(directions, "support: directions", self.dim)
        if not self.pieces:
            return -np.inf if d.ndim == 1 else np.full(d.shape[0], -np.inf)
        vals = [np.asarray(p.support(d), dtype=float) for p in self.pieces]
        out = np.max(np.stack(vals), axis=0)
        return float(out) if d.ndim == 1 else out

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Coordinate bounds ``(lo, hi)``."""
        E = np.eye(self.dim)
        return -np.asarray(self.support(-E)), np.asarray(self.support(E))

    def bounding_box(self) -> Polytope:
        """Smallest box containing the union."""
        if self.is_empty():
            return Polytope.empty(self.dim, self.approximation)
        lo, hi = self.bounds()
        return Polytope.box(lo, hi, self.approximation)

    def convex_hull(self) -> Polytope:
        """Convex hull of the union (exact)."""
        pieces = [p for p in self.pieces if not p.is_empty()]
        if not pieces:
            return Polytope.empty(self.dim, self.approximation)
        return pieces[0].convex_hull(*pieces[1:]).with_approximation(self.approximation)

    def is_convex(self) -> bool:
        """Whether the union equals its convex hull (to tolerance)."""
        pieces = [p for p in self.pieces if not p.is_empty()]
        if len(pieces) <= 1:
            return True
        return self.convex_hull().is_subset(self, strict=True)

    # -- set operations ----------------------------------------------------------------------------

    def _operand(self, other: Polytope | PolytopeUnion,
                 what: str) -> tuple[tuple[Polytope, ...], Approximation]:
        """The pieces of a second operand of ``what`` (checked to be of this dimension) and the
        flag of a result monotone in both operands."""
        same_dimension(other, self.dim, what)
        others = other.pieces if isinstance(other, PolytopeUnion) else (other,)
        return others, combine(self.approximation, other.approximation)

    @interface_doc(
        "PolytopeUnion", "``self ∪ other`` (exact; pieces concatenated, no simplification)."
    )
    def union(self, other: Polytope | PolytopeUnion) -> PolytopeUnion:
        same_dimension(other, self.dim, "union")
        return PolytopeUnion.of((self, other), self.dim)

    @interface_doc(
        "PolytopeUnion",
        "Intersection with a polytope or a union (pairwise; empty pieces dropped; exact).",
    )
    def intersect(self, other: Polytope | PolytopeUnion) -> PolytopeUnion:
        others, flag = self._operand(other, "intersect")
        mine = [p for p in self.pieces if not p.is_empty()]
        theirs = [q for q in others if not q.is_empty()]
        out = []
        if mine and theirs:
            L1, H1 = _bounds_arrays(mine)
            L2, H2 = _bounds_arrays(theirs)
            fin = np.concatenate((L1, H1, L2, H2)).ravel()
            fin = fin[np.isfinite(fin)]
            tol = _box_tol(fin)
            overlap = np.all(L1[:, None, :] <= H2[None, :, :] + tol, axis=2) & np.all(
                L2[None, :, :] <= H1[:, None, :] + tol, axis=2
            )
            for i, j in zip(*np.nonzero(overlap), strict=True):
                r = mine[i].intersect(theirs[j])
                if not r.is_empty():
                    out.append(r)
        return self._new(out, flag)

    @interface_doc("PolytopeUnion", "``(⋃Pᵢ) ⊕ (⋃Qⱼ) = ⋃ᵢⱼ Pᵢ ⊕ Qⱼ`` (exact).")
    def minkowski_sum(self, other: Polytope | PolytopeUnion) -> PolytopeUnion:
        others, flag = self._operand(other, "minkowski_sum")
        return self._new(
            [
                p.minkowski_sum(q)
                for p in self.pieces
                for q in others
                if not p.is_empty() and not q.is_empty()
            ],
            flag,
        )

    def _piecewise(self, method: str, dim: int, *args: Any) -> PolytopeUnion:
        """The union of ``piece.method(*args)`` over the pieces (exact when the method is), in
        dimension ``dim`` (the result's, needed when there is no piece)."""
        out = tuple(getattr(p, method)(*args) for p in self.pieces)
        return PolytopeUnion(out, out[0].dim if out else dim, self.approximation)

    @interface_doc("PolytopeUnion", "Piecewise affine image (exact).")
    def affine_image(self, M: Any, c: Any = None) -> PolytopeUnion:
        return self._piecewise("affine_image", np.shape(M)[0], M, c)

    @interface_doc("PolytopeUnion", "Piecewise preimage (exact).")
    def preimage(self, M: Any, c: Any = None) -> PolytopeUnion:
        return self._piecewise("preimage", np.shape(M)[1], M, c)

    @interface_doc("PolytopeUnion", "Piecewise translation (exact).")
    def translate(self, t: Any) -> PolytopeUnion:
        return self._piecewise("translate", self.dim, t)

    @interface_doc("PolytopeUnion", "Piecewise projection (exact).")
    def project(self, dims: Sequence[int]) -> PolytopeUnion:
        return self._piecewise("project", len(list(dims)), dims)

    @interface_doc(
        "PolytopeUnion",
        "Closure of ``self \\ other`` as a union (see :meth:`Polytope.difference`).",
    )
    def difference(self, other: Polytope | PolytopeUnion, keep_thin: bool = False) -> PolytopeUnion:
        same_dimension(other, self.dim, "difference")
        out: list[Polytope] = []
        for p in self.pieces:
            out.extend(p.difference(other, keep_thin).pieces)
        return self._new(out, combine(self.approximation, flip(other.approximation)))

    def pontryagin_difference(self, other: Any, method: str = "auto") -> PolytopeUnion:
        """``(⋃Pᵢ) ⊖ Q = {x : x + Q ⊆ ⋃Pᵢ}``; note ``⊖`` does not distribute over ``∪``.

        Parameters
        ----------
        other
            A :class:`Polytope` or :class:`~hierstl.sets.Ball` (anything with ``support``).
        method
            ``"auto"``: exact when the union is a single piece or convex (merged first), else
            ``"complement"``. ``"pieces"``: ``⋃(Pᵢ ⊖ Q)`` after :meth:`simplify` (cheap, INNER).
            ``"complement"``: with ``H`` the convex hull and ``C = cl(H \\ ⋃Pᵢ)``,
            ``(H ⊖ Q) \\ (C ⊕ (−Q))`` — a subset of the true set that misses at most its
            lower-dimensional parts (flagged INNER; needs a polytope ``Q``).

        Returns
        -------
        PolytopeUnion
            Flag: combination of the operands' (``Q`` flipped) and INNER when not exact.
        """
        same_dimension(other, self.dim, "pontryagin_difference")
        if method not in ("auto", "pieces", "complement"):
            raise ArgumentError(f"pontryagin_difference: unknown method {method!r}")
        base = combine(self.approximation, flip(other.approximation))
        U = self.simplify()
        pieces = [p for p in U.pieces if not p.is_empty()]
        if not pieces:
            return self._new([], base)
        if len(pieces) == 1 or (method == "auto" and U.is_convex()):
            H = pieces[0] if len(pieces) == 1 else U.convex_hull()
            r = H.pontryagin_difference(other)
            return self._new([] if r.is_empty() else [r], base)
        inner = combine(base, Approximation.INNER)
        if method == "pieces" or not isinstance(other, Polytope):
            out = [p.pontryagin_difference(other) for p in pieces]
            return self._new([r for r in out if not r.is_empty()], inner)
        H = U.convex_hull()
        HQ = H.pontryagin_difference(other)
        if HQ.is_empty():
            return self._new([], inner)
        C = H.difference(U, keep_thin=True)  # over-cover the complement: the sound side
        negQ = other.affine_image(-np.eye(self.dim))
        grown = PolytopeUnion(tuple(c.minkowski_sum(negQ) for c in C.pieces), self.dim)
        # every piece of (H ⊖ Q) \ grown, cut without slack, then the thin ones dropped: dropping
        # only shrinks the result, so it stays inside (U ⊖ Q) up to rounding
        rest = HQ.difference(grown, keep_thin=True).pieces
        res = self._new([p for p in rest if p.is_full_dimensional()]).simplify()
        return self._new(res.pieces, inner)

    @interface_doc(
        "bool", "Whether every piece is contained in ``other`` (see :meth:`Polytope.is_subset`)."
    )
    def is_subset(self, other: Polytope | PolytopeUnion, strict: bool = False) -> bool:
        return all(p.is_subset(other, strict) for p in self.pieces)

    @interface_doc("bool", "Set equality (mutual containment, to tolerance).")
    def equals(self, other: Polytope | PolytopeUnion) -> bool:
        return self.is_subset(other) and other.is_subset(self)

    def simplify(self) -> PolytopeUnion:
        """Same point set with fewer pieces (exact).

        Drops empty pieces and pieces contained in another piece, then repeatedly merges pairs
        whose convex hull equals their union (checked by volume, confirmed by containment of the
        hull in the pair).
        """
        ps = [p for p in self.pieces if not p.is_empty()]
        if len(ps) <= 1:
            return self._new(ps)
        # containment pruning: larger pieces first; nested bounding boxes are a necessary
        # condition, evaluated for all pairs at once
        vol = np.array([p.volume() if p.is_bounded() else np.inf for p in ps])
        LO, HI = _bounds_arrays(ps)
        inside = _box_inside_matrix(LO, HI, LO, HI)  # [i, j]: box i inside box j
        order = np.argsort(vol, kind="stable")[::-1]
        kept_idx: list[int] = []
        for i in order:
            cand = [j for j in kept_idx if inside[i, j]]
            if not any(ps[i].is_subset(ps[j]) for j in cand):
                kept_idx.append(int(i))
        planar = self.dim == 2
        # merging worklist: every pair inside `done` has been checked and is not mergeable
        queue = [ps[i] for i in kept_idx[::-1]]
        done: list[Polytope] = []
        d_lo = np.empty((0, self.dim))
        d_hi = np.empty((0, self.dim))
        while queue:
            c = queue.pop()
            vc = c.volume()
            lo, hi = c.bounds()
            tol = _box_tol(np.concatenate((lo, hi)))
            overlap = np.flatnonzero(
                np.all(d_lo <= hi + tol, axis=1) & np.all(lo <= d_hi + tol, axis=1)
            )
            merged = None
            for j in overlap:
                H = self._merge_pair(c, done[j], vc, planar)
                if H is not None:
                    merged = (int(j), H)
                    break
            if merged is None:
                done.append(c)
                d_lo, d_hi = np.vstack((d_lo, lo)), np.vstack((d_hi, hi))
                continue
            k, H = merged
            keep = np.ones(len(done), dtype=bool)
            keep[k] = False
            # the merged piece may contain others; it is checked against everything again
            for m in np.flatnonzero(keep):
                if _box_inside(done[m], H) and done[m].is_subset(H):
                    keep[m] = False
            done = [q for q, f in zip(done, keep, strict=True) if f]
            d_lo, d_hi = d_lo[keep], d_hi[keep]
            queue = [q for q in queue if not (_box_inside(q, H) and q.is_subset(H))]
            queue.append(H)
        kept = done
        return self._new(kept)

    def _merge_pair(self, P: Polytope, Q: Polytope, vp: float, planar: bool) -> Polytope | None:
        """``hull(P ∪ Q)`` if it equals ``P ∪ Q`` (volume test, confirmed by containment)."""
        if _boxes_disjoint(P, Q) or not (P.is_bounded() and Q.is_bounded()):
            return None
        vq = Q.volume()
        if planar:  # hull area in closed form before building anything
            Vh = _planar.hull(np.vstack((P.vertices(), Q.vertices())))
            vh = _planar.area(Vh)
        else:
            vh = P.convex_hull(Q).volume()
        slack_v = max(VOLUME_RTOL * vh, VOLUME_ATOL)
        if vh > vp + vq + slack_v:
            return None  # vol(P ∪ Q) <= vol P + vol Q < vol H
        inter = P.intersect(Q)
        vi = inter.volume() if not inter.is_empty() else 0.0
        if vh > vp + vq - vi + slack_v:
            return None
        flag = combine(P.approximation, Q.approximation)
        H = construction.from_ccw(Polytope, Vh, flag) if planar else P.convex_hull(Q)
        if not H.is_subset(PolytopeUnion((P, Q), self.dim), strict=True):
            return None
        return H.remove_redundancy().with_approximation(flag)

    def volume(self) -> float:
        """Volume of the union (pieces made interior-disjoint first)."""
        total = 0.0
        done: list[Polytope] = []
        for p in self.pieces:
            if p.is_empty():
                continue
            rest = p.difference(PolytopeUnion(tuple(done), self.dim)) if done else None
            total += p.volume() if rest is None else sum(q.volume() for q in rest.pieces)
            done.append(p)
        return float(total)

    @interface_doc(
        "PolytopeUnion",
        "Uniform samples on the union (rejection in the bounding box).",
        """
        Raises
        ------
        ValueError
            Empty or unbounded union, or too low an acceptance rate.
        """)
    def sample(self, n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
        n = integer_at_least(n, "sample: n", 0)
        rng = np.random.default_rng(rng)
        if self.is_empty():
            raise ArgumentError("sample: the union is empty")
        lo, hi = self.bounds()
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ArgumentError("sample: the union is unbounded")
        box_vol = float(np.prod(hi - lo))
        ratio = self.volume() / box_vol if box_vol > 0 else 0.0
        return metric.rejection_sample(self.contains, lo, hi, ratio, n, rng)

    @interface_doc(
        "PolytopeUnion",
        "Euclidean projection on the union (nearest of the pieces' projections), batched.",
    )
    def closest_point(self, points: Any) -> np.ndarray:
        p = points_argument(points, "closest_point: points", self.dim, finite=True)
        pieces = [q for q in self.pieces if not q.is_empty()]
        if not pieces:
            raise ArgumentError("closest_point: the union is empty")
        P = p.reshape(-1, self.dim)
        cands = np.stack([q.closest_point(P) for q in pieces])  # (k, m, n)
        d = np.linalg.norm(cands - P[None], axis=2)
        out = cands[np.argmin(d, axis=0), np.arange(len(P))]
        return out.reshape(p.shape)

    def remove_redundancy(self) -> PolytopeUnion:
        """Each piece with an irredundant H-representation."""
        return self._new([p.remove_redundancy() for p in self.pieces])

    @interface_doc("PolytopeUnion", "The same pieces with another flag.")
    def with_approximation(self, approximation: Approximation) -> PolytopeUnion:
        return PolytopeUnion(
            tuple(p.with_approximation(approximation) for p in self.pieces),
            self.dim,
            approximation,
        )

    @interface_doc(
        "PolytopeUnion",
        "Draw every piece (2-D) with the same style; returns the patches.",
        """
        Returns
        -------
        list
            The patches.
        """)
    def plot(self, ax: Any = None, **kwargs: Any) -> list[Any]:
        return [p.plot(ax, **kwargs) for p in self.pieces if not p.is_empty()]


def _box_tol(values: np.ndarray) -> float:
    """``BOX_RTOL·scale`` for the finite entries of bounding-box arrays (generous prefilters)."""
    vals = np.asarray(values, dtype=float).ravel()
    vals = vals[np.isfinite(vals)]
    return BOX_RTOL * max(1.0, float(np.max(np.abs(vals))) if vals.size else 1.0)


def _boxes_disjoint(P: Polytope, Q: Polytope) -> bool:
    """Cheap sufficient test for ``P ∩ Q = ∅`` (bounding boxes separated by more than the
    slack)."""
    (lo1, hi1), (lo2, hi2) = P.bounds(), Q.bounds()
    vals = np.concatenate((hi1, hi2))
    tol = float(slack(float(np.max(np.abs(vals))))) if np.all(np.isfinite(vals)) else float(
        slack(1.0))
    return bool(np.any(lo1 > hi2 + tol) or np.any(lo2 > hi1 + tol))


def _box_inside(P: Polytope, Q: Polytope) -> bool:
    """Cheap necessary condition for ``P ⊆ Q`` (bounding boxes nested, to ``BOX_RTOL·scale``)."""
    (lo1, hi1), (lo2, hi2) = P.bounds(), Q.bounds()
    tol = _box_tol(np.concatenate((lo1, hi1)))
    return bool(np.all(lo1 >= lo2 - tol) and np.all(hi1 <= hi2 + tol))


def _bounds_arrays(ps: Sequence[Polytope]) -> tuple[np.ndarray, np.ndarray]:
    b = [p.bounds() for p in ps]
    return np.array([x[0] for x in b]), np.array([x[1] for x in b])


def _box_inside_matrix(LO1, HI1, LO2, HI2) -> np.ndarray:
    """``[i, j]``: box i of the first family lies inside box j of the second (to
    ``BOX_RTOL·scale``)."""
    tol = _box_tol(np.concatenate((LO1, HI1, LO2, HI2)))
    return np.all(LO1[:, None, :] >= LO2[None, :, :] - tol, axis=2) & np.all(
        HI1[:, None, :] <= HI2[None, :, :] + tol, axis=2
    )
