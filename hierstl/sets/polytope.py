"""Convex polyhedra in H-representation ``{x : A x ≤ b}`` with V-representation on demand.

Rows are normalized to unit Euclidean norm on construction (see :mod:`.tolerance`), so offsets
and slacks are distances. In dimension 2 every operation has a closed form (vertex enumeration
by clipping each constraint line, Minkowski sum by merging edge normals, projection of points on
edges) and no optimization problem is solved; in dimensions ≥ 3 we use HiGHS linear programs and
qhull. The numeric kernels on arrays live in :mod:`hierstl.sets._representation`.

One class, one module: the methods that read or fill the set's cache (vertices, emptiness,
boundedness, bounds, affine hull, volume, projection data) are written here; the longer
computations are pure functions of the set's public API in the helper modules
``_polytope_construction``, ``_polytope_queries``, ``_polytope_algebra`` and
``_polytope_metric``, which import this module for typing only and build their results
through ``type(P)``'s public constructors. :class:`~hierstl.sets.union.PolytopeUnion` is built
from polytopes (its module imports this one), so the few methods that accept or return a union
import it when called.

Polyhedra may be unbounded (half-spaces, cylinders from singular preimages); methods that need a
bounded set (``vertices``, ``volume``, ``sample``, ``plot``) say so with a ``ValueError``.
Lower-dimensional ("flat") sets are represented with pairs of opposite rows and handled by
reducing to their affine hull.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, overload

import numpy as np

from hierstl._validation import (
    as_float_array,
    check_finite,
    check_memory,
    integer_at_least,
    readonly,
    same_dimension,
)
from hierstl.errors import ArgumentError, ArgumentTypeError

from . import _planar
from . import _polytope_algebra as algebra
from . import _polytope_construction as construction
from . import _polytope_metric as metric
from . import _polytope_queries as polytope_queries
from . import _representation as rep
from ._set_interface import interface_doc, points_argument
from .approximation import Approximation, combine, flip
from .tolerance import check_offsets, slack, within_range

if TYPE_CHECKING:
    from .ball import Ball
    from .union import PolytopeUnion

__all__ = ["Polytope", "convex_hull"]


def _union_class() -> type[PolytopeUnion]:
    from .union import PolytopeUnion  # union.py imports this module: resolved at call time

    return PolytopeUnion


_SHAPE_ERRORS = """
    Raises
    ------
    ValueError
        Wrong dimension or non-finite entries.
    """


def _in_dimension(summary: str, result: str) -> Any:
    """The docstring of a constructor ``(dim, approximation)`` of one set of ``ℝ^dim``."""

    def apply(fn: Any) -> Any:
        fn.__doc__ = f"""{summary}

        Parameters
        ----------
        dim : int
            The dimension.
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            {result}
        """
        return fn

    return apply


def _dimension(dim: Any, approximation: Any, where: str) -> int:
    """The checked arguments ``dim`` (an integer ≥ 1) and ``approximation`` of ``where``."""
    if not isinstance(approximation, Approximation):
        raise ArgumentTypeError(
            f"{where}: argument approximation must be an Approximation, got {approximation!r}")
    dim = integer_at_least(dim, f"{where}: argument dim", 1)
    check_memory(16.0 * dim, f"{where}: argument dim", f"a set in {dim} dimensions")
    return dim


def _ball_class() -> type[Ball]:
    from .ball import Ball  # ball.py imports this module: resolved at call time

    return Ball


@dataclass(frozen=True, eq=False)
class Polytope:
    """A convex polyhedron ``{x ∈ ℝⁿ : A x ≤ b}``, usually bounded (a polytope).

    Parameters
    ----------
    A
        Constraint normals, shape ``(m, n)``; ``m = 0`` is the whole space ``ℝⁿ``. Rows are
        normalized to unit norm; zero rows ``0 ≤ b_i`` are dropped (or make the set empty).
    b
        Offsets, shape ``(m,)``. ``+inf`` drops the row, ``-inf`` makes the set empty.
    approximation
        How this set relates to the set it stands for (:class:`Approximation`).

    Notes
    -----
    ``==`` is identity; use :meth:`equals` for set equality. Arrays are read-only. Every
    set-valued method returns a new object whose ``approximation`` follows the rules of
    :mod:`.approximation`; exact algorithms keep the operands' flags.
    """

    A: np.ndarray
    b: np.ndarray
    approximation: Approximation = Approximation.EXACT
    #: Derived facts (vertices, emptiness, boundedness, …) computed once; set by the constructors.
    _cache: dict[str, Any] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        A, b, empty = construction.validated_rows(self.A, self.b, self.approximation)
        object.__setattr__(self, "A", readonly(A, copy=False))
        object.__setattr__(self, "b", readonly(b, copy=False))
        object.__setattr__(self, "_cache", {"empty": True} if empty else {})

    # -- construction ---------------------------------------------------------------------------

    @classmethod
    def _raw(
        cls,
        A: np.ndarray,
        b: np.ndarray,
        approximation: Approximation = Approximation.EXACT,
        vertices: np.ndarray | None = None,
        **cache: Any,
    ) -> Polytope:
        """Internal constructor for rows that are already unit-normalized (no copying)."""
        obj = object.__new__(cls)
        object.__setattr__(obj, "A", readonly(A, copy=False))
        object.__setattr__(obj, "b", readonly(b, copy=False))
        object.__setattr__(obj, "approximation", approximation)
        c: dict[str, Any] = dict(cache)
        if vertices is not None:
            c["vertices"] = readonly(vertices, copy=False)
            c["empty"] = len(vertices) == 0
            c["bounded"] = True
        object.__setattr__(obj, "_cache", c)
        return obj

    def _cached(self, key: str, compute: Any) -> Any:
        """``compute(self)``, stored in the cache under ``key`` on first use."""
        c = self._cache
        if key not in c:
            c[key] = compute(self)
        return c[key]

    @classmethod
    def from_normalized(
        cls,
        A: Any,
        b: Any,
        approximation: Approximation = Approximation.EXACT,
        vertices: Any = None,
        *,
        check: bool = True,
    ) -> Polytope:
        """Trusted constructor for an H-representation whose rows are already unit-normalized.

        Unlike ``Polytope(A, b)`` it neither re-normalizes nor drops rows (no zero rows, no
        infinite offsets are expected), and it can take the set's vertices, which are then
        cached as its V-representation (so :meth:`vertices` does not enumerate them again).
        Use it for rows produced by an exact computation that normalizes them (e.g. a closed-form
        planar engine); anything else should go through ``Polytope(A, b)``.

        Parameters
        ----------
        A
            Unit-norm rows, shape ``(m, n)`` with ``n >= 1``.
        b
            Finite offsets, shape ``(m,)``.
        approximation
            Soundness flag of the set (:class:`Approximation`); kept as given.
        vertices
            Optional vertices, shape ``(k, n)``; they must be exactly the vertices of
            ``{A x ≤ b}`` (``k = 0`` declares the set empty, ``k >= 1`` declares it bounded).
            **Not verified** (that would cost a vertex enumeration): a wrong array gives wrong
            answers from every method that uses the V-representation.
        check
            When ``True`` (default), cheap ``O(m n)`` checks run: shapes, finiteness, and unit
            row norms (``| ‖a_i‖ − 1 | ≤ UNIT_ROW``, :mod:`.tolerance`); each failure is a
            ``ValueError`` naming the argument and row; offsets beyond ``MAX_COORDINATE`` are a
            :class:`~hierstl.errors.SetPrecisionError`. ``False`` skips them (for hot loops
            whose rows are unit by construction); the shapes of ``A``, ``b`` and
            ``vertices`` are still checked.

        Returns
        -------
        Polytope
            Owning read-only copies of the arrays (the caller's arrays are not frozen).
        """
        A, b, V = construction.normalized_arrays(A, b, approximation, vertices, check)
        return cls._raw(A, b, approximation, V)

    @classmethod
    def box(cls, lo: Any, hi: Any, approximation: Approximation = Approximation.EXACT) -> Polytope:
        """The box ``{x : lo ≤ x ≤ hi}`` (infinite bounds allowed; ``lo ≤ hi`` required).

        Parameters
        ----------
        lo, hi : array_like
            Lower and upper bounds ``(n,)`` (infinite entries allowed).
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            The box.

        Raises
        ------
        ValueError
            Shapes differ, a bound is NaN, or ``lo > hi`` somewhere.
        """
        return construction.box(cls, lo, hi, approximation)

    @classmethod
    def from_vertices(cls, V: Any, approximation: Approximation = Approximation.EXACT) -> Polytope:
        """Convex hull of points ``V`` of shape ``(p, n)`` (lower-dimensional hulls allowed).

        Parameters
        ----------
        V : array_like
            Points ``(p, n)``, p ≥ 1.
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            Their convex hull.

        Raises
        ------
        ValueError
            No points, or non-finite entries.
        """
        return construction.from_vertices(cls, V, approximation)

    @classmethod
    @_in_dimension("The whole space ``ℝ^dim`` (no rows).", "The whole space.")
    def full(cls, dim: int, approximation: Approximation = Approximation.EXACT) -> Polytope:
        dim = _dimension(dim, approximation, "Polytope.full")
        return cls._raw(np.zeros((0, dim)), np.zeros(0), approximation, empty=False, bounded=False)

    @classmethod
    @_in_dimension("The empty set in ``ℝ^dim`` (canonical rows ``x₁ ≤ −1, −x₁ ≤ −1``).",
                   "The empty set.")
    def empty(cls, dim: int, approximation: Approximation = Approximation.EXACT) -> Polytope:
        dim = _dimension(dim, approximation, "Polytope.empty")
        A, b = rep.empty_rows(dim)
        return cls._raw(A, b, approximation, np.empty((0, dim)))

    @classmethod
    def point(cls, x: Any, approximation: Approximation = Approximation.EXACT) -> Polytope:
        """The singleton ``{x}``.

        Parameters
        ----------
        x : array_like
            The point ``(n,)``.
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            ``{x}``.
        """
        x = as_float_array(x, "point: x")
        if x.ndim > 1 or x.size == 0:
            raise ArgumentError(f"point: x must have shape (n,) with n >= 1, got {x.shape}")
        x = x.reshape(-1)
        check_finite(x, "point: x")
        check_offsets(x, "point: x")
        return cls.from_vertices(x.reshape(1, -1), approximation)

    @interface_doc(
        "Polytope",
        "The same set carrying another flag (shares arrays and cached data).",
    )
    def with_approximation(self, approximation: Approximation) -> Polytope:
        _dimension(self.dim, approximation, "with_approximation")
        obj: Polytope = self._raw(self.A, self.b, approximation)
        obj._cache.update(self._cache)
        obj._cache.pop("qp", None)
        return obj

    # -- basic queries --------------------------------------------------------------------------

    @property
    def dim(self) -> int:
        """Ambient dimension ``n``."""
        return int(self.A.shape[1])

    @property
    def n_constraints(self) -> int:
        """Number of rows ``m`` of the stored H-representation."""
        return int(self.A.shape[0])

    def __repr__(self) -> str:
        return (
            f"Polytope(dim={self.dim}, rows={self.n_constraints}, "
            f"approximation={self.approximation.name})"
        )

    def is_empty(self) -> bool:
        """Whether the set is empty (to the tolerance of :mod:`.tolerance`)."""
        c = self._cache
        if "empty" not in c:
            if self.dim == 2 and rep.recession_trivial(self.A):
                c["bounded"] = True
                c["empty"] = len(self.vertices()) == 0
            else:
                c["empty"] = rep.is_empty(self.A, self.b)
        return c["empty"]

    def is_bounded(self) -> bool:
        """Whether the set is bounded (the empty set is bounded)."""
        c = self._cache
        if "bounded" not in c:
            c["bounded"] = rep.recession_trivial(self.A) or self.is_empty()
        return c["bounded"]

    def vertices(self) -> np.ndarray:
        """Vertices, shape ``(k, n)``; counter-clockwise in 2-D; ``(0, n)`` when empty.

        Raises
        ------
        ValueError
            If the set is unbounded.
        """
        c = self._cache
        if "vertices" not in c:
            if c.get("empty"):
                c["vertices"] = readonly(np.empty((0, self.dim)), copy=False)
            else:
                c["vertices"] = readonly(polytope_queries.vertices(self), copy=False)
                c["empty"] = len(c["vertices"]) == 0
        return c["vertices"]

    def _cheap_vertices(self) -> np.ndarray | None:
        """The vertices if cached or cheap to enumerate (bounded, dimension ≤ 6), else None."""
        if "vertices" in self._cache:
            return self._cache["vertices"]
        if self.dim <= 6 and self.is_bounded():
            return self.vertices()
        return None

    def _planar_edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Edge data of a bounded nonempty 2-D set (cached), else ``None``."""
        c = self._cache
        if "edges" not in c:
            planar = self.dim == 2 and self.is_bounded() and not self.is_empty()
            c["edges"] = _planar.edge_data(self.vertices()) if planar else None
        return c["edges"]

    def _rows_transposed(self) -> np.ndarray:
        c = self._cache
        if "At" not in c:
            c["At"] = np.ascontiguousarray(self.A.T)
        return c["At"]

    def _tolerant_offsets(self) -> np.ndarray:
        """``b + slack(b)`` (:mod:`.tolerance`), the offsets membership is tested against."""
        c = self._cache
        if "b_tol" not in c:
            c["b_tol"] = self.b + slack(self.b)
        return c["b_tol"]

    @interface_doc("Polytope", """
        Membership of points, batched: shape ``(n,)`` → bool, ``(..., n)`` → bool array.

        To the slack of the tolerance policy (:mod:`.tolerance`); in 2-D: Euclidean distance to
        the polygon at most the slack.""")
    def contains(self, points: Any) -> np.ndarray | bool:
        known_empty = bool(self._cache.get("empty"))
        return polytope_queries.contains(self, points, known_empty, self._rows_transposed(),
                                self._tolerant_offsets(),
                                None if known_empty else self._planar_edges())

    @interface_doc("Polytope", """
        Support function ``h(d) = sup_{x∈P} d·x``, batched over rows of ``directions``.

        ``-inf`` for the empty set, ``+inf`` in unbounded directions. Exact (vertices in 2-D
        and for cached vertex sets, HiGHS otherwise).""")
    def support(self, directions: Any) -> np.ndarray | float:
        return polytope_queries.support(self, directions, None if self.is_empty() else
                               self._cheap_vertices())

    # -- binary operations ----------------------------------------------------------------------

    @overload
    def intersect(self, other: Polytope) -> Polytope: ...

    @overload
    def intersect(self, other: PolytopeUnion) -> PolytopeUnion: ...

    @overload
    def intersect(self, other: Polytope | PolytopeUnion) -> Polytope | PolytopeUnion: ...

    @interface_doc("Polytope or PolytopeUnion",
                   "``P ∩ Q`` (exact; monotone in both). With a union, returns a union.",
                   _SHAPE_ERRORS)
    def intersect(self, other: Polytope | PolytopeUnion) -> Polytope | PolytopeUnion:
        if isinstance(other, _union_class()):
            return other.intersect(self)
        if not isinstance(other, Polytope):
            raise ArgumentTypeError(
                f"intersect: expected Polytope or PolytopeUnion, got {type(other)}"
            )
        same_dimension(other, self.dim, "intersect")
        flag = combine(self.approximation, other.approximation)
        if self._cache.get("empty") or other._cache.get("empty"):
            return self.empty(self.dim, flag)
        return self._raw(np.vstack((self.A, other.A)), np.concatenate((self.b, other.b)), flag)

    @interface_doc("Polytope", """
        ``P ⊕ Q = {p + q}`` (exact; monotone in both).

        2-D: merge of edge sequences. Bounded n-D: hull of vertex sums (qhull). Unbounded:
        Fourier–Motzkin projection of the lifted set. A :class:`Ball` is not a polytope: use
        ``ball.outer_polytope(n)`` or ``ball.inner_polytope(n)`` explicitly.""", """
        Raises
        ------
        TypeError
            ``other`` is not a polytope.
        SetTooLargeError
            The n-D candidate points would exceed the dense-array cap.
        """, other="Polytope")
    @within_range("minkowski_sum")
    def minkowski_sum(self, other: Polytope) -> Polytope:
        return algebra.minkowski_sum(self, other)

    def pontryagin_difference(self, other: Polytope | Ball) -> Polytope:
        """``P ⊖ Q = {x : x + Q ⊆ P}`` with rows ``b_i − h_Q(a_i)`` (exact for any H-rep of P).

        Monotone in ``P``, antitone in ``Q`` (the flag of ``Q`` is flipped). ``Q`` may be a
        :class:`Polytope` or a :class:`Ball` (``h(d) = c·d + r‖d‖``) or anything with ``dim`` and
        ``support``.

        Parameters
        ----------
        other : Polytope or Ball
            The set eroded by (anything with ``dim`` and ``support``).

        Returns
        -------
        Polytope
            ``P ⊖ Q``.
        """
        return algebra.pontryagin_difference(self, other)

    @interface_doc("Polytope", """
        ``{M x + c : x ∈ P}`` for ``M`` of shape ``(k, n)`` (exact, singular maps included).

        Invertible square ``M``: rows ``A M⁻¹``. Bounded sets: hull of mapped vertices (a singular
        map gives a lower-dimensional image, stored with opposite row pairs). Unbounded sets:
        Fourier–Motzkin elimination of the kernel directions.""", _SHAPE_ERRORS)
    @within_range("affine_image")
    def affine_image(self, M: Any, c: Any = None) -> Polytope:
        return algebra.affine_image(self, M, c, self._cache.get("vertices"))

    @interface_doc("Polytope", """
        ``{x : M x + c ∈ P}`` for ``M`` of shape ``(n, k)``: rows ``A M``, offsets ``b − A c``.

        Exact for any ``M``; a singular ``M`` gives an unbounded (cylindrical) set.""",
                   _SHAPE_ERRORS)
    @within_range("preimage", by_offsets=False)
    def preimage(self, M: Any, c: Any = None) -> Polytope:
        return algebra.preimage(self, M, c, self._cache.get("vertices"),
                                bool(self._cache.get("empty")))

    @interface_doc("Polytope", "``P + t`` (exact).")
    @within_range("translate")
    def translate(self, t: Any) -> Polytope:
        return algebra.translate(self, t, self._cache.get("vertices"))

    @interface_doc(
        "Polytope",
        "Projection onto the coordinates ``dims`` (in that order); exact.",
        """
        Raises
        ------
        ValueError
            An index out of range or repeated.
        """)
    @within_range("project")
    def project(self, dims: Sequence[int]) -> Polytope:
        return algebra.project(self, dims)

    @within_range("convex_hull")
    def convex_hull(self, *others: Polytope) -> Polytope:
        """Convex hull of this and other bounded polytopes (exact, monotone).

        Parameters
        ----------
        *others : Polytope
            More bounded polytopes of the same dimension.

        Returns
        -------
        Polytope
            The hull.

        Raises
        ------
        ValueError
            An unbounded set or another dimension.
        """
        return algebra.convex_hull(self, *others)

    @interface_doc("bool", """
        ``P ⊆ Q`` to tolerance; ``Q`` a :class:`Polytope`, :class:`PolytopeUnion` or Ball.

        For a union, parts of ``P`` outside ``Q`` thinner than ``10·slack(scale)`` are ignored
        (``strict=True``: thinner than ``slack(scale)``), see :meth:`difference`.

        Polytope: ``h_P(a_j) ≤ b_j`` for every row of ``Q``. Union: ``P`` minus the pieces is
        empty (exact for full-dimensional ``P``; lower-dimensional ``P`` is reduced to its
        affine hull first). Ball: every vertex of ``P`` is in the ball.""",
                   other="Polytope, PolytopeUnion or Ball")
    def is_subset(self, other: Polytope | PolytopeUnion | Ball, strict: bool = False) -> bool:
        same_dimension(other, self.dim, "is_subset")
        if isinstance(other, Polytope):
            return algebra.subset_of_polytope(self, other)
        if self.is_empty():
            return True
        if isinstance(other, _ball_class()):
            return self.is_bounded() and bool(np.all(other.contains(self.vertices())))
        if isinstance(other, _union_class()):
            return algebra.subset_of_pieces(self, other.pieces, strict)
        raise ArgumentTypeError(f"is_subset: unsupported operand {type(other).__name__}")

    @interface_doc("bool", "Set equality to tolerance (mutual containment).", other="Polytope")
    def equals(self, other: Polytope) -> bool:
        return self.is_subset(other) and other.is_subset(self)

    @interface_doc("PolytopeUnion", """
        ``cl(P \\ Q)`` as a union of polytopes with pairwise disjoint interiors.

        Pieces ``P ∩ {a_j x ≥ b_j} ∩ {a_i x ≤ b_i, i < j}`` over the irredundant rows of ``Q``
        that cut ``P``; pieces without interior (inradius-like width ``2·area/perimeter`` in 2-D,
        Chebyshev radius otherwise, below ``10·slack(scale)``) are dropped. For full-dimensional
        ``P`` the result is the closure of ``P \\ Q`` up to such slivers (flag: ``P``'s, combined
        with ``Q``'s flipped); for lower-dimensional ``P`` it is computed in ``P``'s affine hull.
        A row of ``Q`` cuts ``P`` when ``P`` crosses it by more than the slack. With
        ``keep_thin=True`` every row that ``P`` crosses by more than the rounding cuts and every
        nonempty piece is kept: the result then covers ``P \\ Q`` with no tolerance loss
        (possibly plus lower-dimensional pieces on ``∂Q``), the sound side when the difference
        is subtracted again (union ⊖).""")
    def difference(
        self, other: Polytope | PolytopeUnion, keep_thin: bool = False, *, _width: float = 10.0
    ) -> PolytopeUnion:
        union = _union_class()
        same_dimension(other, self.dim, "difference")
        if isinstance(other, union):
            flag = combine(self.approximation, flip(other.approximation))
            pieces = [self]
            for q in other.pieces:
                pieces = [r for p in pieces for r in p.difference(q, keep_thin, _width=_width)]
            return union(tuple(p.with_approximation(flag) for p in pieces), self.dim, flag)
        if not isinstance(other, Polytope):
            raise ArgumentTypeError(f"difference: unsupported operand {type(other).__name__}")
        flag = combine(self.approximation, flip(other.approximation))
        pieces = algebra.difference_pieces(self, other, keep_thin, _width, flag)
        return union(tuple(pieces), self.dim, flag)

    def is_full_dimensional(self) -> bool:
        """Whether the set has nonempty interior."""
        return polytope_queries.has_interior(self)

    def affine_hull(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The affine hull of a lower-dimensional set, ``None`` for a full-dimensional one.

        Returns
        -------
        tuple of numpy.ndarray or None
            ``(x0, N)`` with the set inside ``{x0 + N t}`` (``N`` orthonormal columns, none for
            a point), or ``None`` when the set has interior (cached).
        """
        return self._cached("affine_hull", polytope_queries.affine_hull)

    def chebyshev_ball(self) -> Ball:
        """The largest inscribed ball (Chebyshev center and radius; radius 0 for flat sets).

        Raises
        ------
        ValueError
            If the set is empty or unbounded (infinite radius).
        """
        x, r = metric.chebyshev_center(self)
        return _ball_class()(x, r, self.approximation)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Coordinate bounds ``(lo, hi)`` (may be infinite for unbounded sets; cached)."""
        c = self._cache
        if "bounds" not in c:
            V = self._cheap_vertices()
            c["bounds"] = (V.min(axis=0), V.max(axis=0)) if V is not None and len(V) else (
                polytope_queries.bounds_lp(self))
        return c["bounds"]

    def bounding_box(self) -> Polytope:
        """Smallest axis-aligned box containing the set (exact; keeps the flag)."""
        if self.is_empty():
            return self.empty(self.dim, self.approximation)
        lo, hi = self.bounds()
        return self.box(lo, hi, self.approximation)

    def remove_redundancy(self) -> Polytope:
        """The same set with an irredundant H-representation.

        2-D bounded: rows from the CCW vertex cycle. n-D bounded full-dimensional: the
        irredundant rows are the vertices of the dual hull ``{a_i / (b_i − a_i·c)}`` (qhull).
        Otherwise one LP per row.
        """
        if self.is_empty():
            return self.empty(self.dim, self.approximation)
        if self._cache.get("irredundant"):
            return self
        A, b, V = polytope_queries.irredundant_rows(self)
        V = self._cache.get("vertices") if V is None else V
        return self._raw(A, b, self.approximation, V, irredundant=True)

    def volume(self) -> float:
        """Lebesgue volume (area in 2-D); 0 for flat/empty sets, ``inf`` if unbounded (cached)."""
        return self._cached("volume", metric.volume)

    @interface_doc(
        "Polytope",
        "``n`` independent uniform samples, by rejection in the bounding box.",
        """
        Raises
        ------
        ValueError
            For empty, unbounded or lower-dimensional sets (uniform measure undefined), or if the
            acceptance rate is below ``MIN_ACCEPTANCE`` (:mod:`.tolerance`).
        """)
    def sample(self, n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
        return metric.sample(self, n, rng)

    @interface_doc("Polytope", """
        Euclidean projection onto the set, batched: ``(n,)`` → ``(n,)``, ``(…, n)`` → ``(…, n)``.

        2-D bounded: exact closed form (points inside are returned; otherwise the nearest of the
        projections on the edge segments). 1-D: clipping. Otherwise a QP (Clarabel through a
        cached parametrized cvxpy problem, built once per polytope).""")
    def closest_point(self, points: Any) -> np.ndarray:
        p = points_argument(points, "closest_point: points", self.dim, finite=True)
        edges = self._cache.get("edges", False)
        if edges is False:
            edges = self._planar_edges() if self.dim == 2 else None
        if edges is not None and p.ndim == 1:  # 2-D, bounded, nonempty: closed form
            return _planar.closest_point_single(
                edges, self._rows_transposed(), self._tolerant_offsets(), p
            )
        pts = p.reshape(-1, self.dim)
        if edges is not None:
            out = _planar.closest_point(edges, self._rows_transposed(), self._tolerant_offsets(),
                                        pts)
        elif self.is_empty():
            raise ArgumentError("closest_point: the polytope is empty")
        elif self.dim == 1:
            out = metric.clip_interval(self, pts)
        else:
            out = metric.closest_qp(self, pts, self._cached("qp", metric.projection_qp))
        return out.reshape(p.shape)

    @interface_doc("Polytope", """
        Draw a bounded 2-D polytope on matplotlib axes (imported lazily); returns the patch.

        Keyword arguments go to :class:`matplotlib.patches.Polygon` (defaults: translucent face,
        edge drawn). Segments and points are drawn as lines/markers.""", """
        Returns
        -------
        matplotlib.artist.Artist
            The patch or line.

        Raises
        ------
        ValueError
            Not 2-D or unbounded.
        """)
    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        from .drawing import plot_polytope

        return plot_polytope(self, ax, **kwargs)


def convex_hull(*sets: Polytope) -> Polytope:
    """Convex hull of bounded polytopes (exact).

    Parameters
    ----------
    *sets : Polytope
        Bounded polytopes of one dimension (at least one).

    Returns
    -------
    Polytope
        Their hull.

    Raises
    ------
    ValueError
        No set given.
    """
    if not sets:
        raise ArgumentError("convex_hull: need at least one set")
    return sets[0].convex_hull(*sets[1:])
