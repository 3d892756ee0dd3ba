"""Convex polyhedra in H-representation ``{x : A x ≤ b}`` with V-representation on demand.

Rows are normalized to unit Euclidean norm on construction (see :mod:`.tolerance`), so offsets
and slacks are distances. In dimension 2 every operation has a closed form (vertex enumeration
by clipping each constraint line, Minkowski sum by merging edge normals, projection of points on
edges) and no optimization problem is solved; in dimensions ≥ 3 we use HiGHS linear programs and
qhull. The numeric kernels on arrays live in :mod:`hierstl.sets._representation`.

Polyhedra may be unbounded (half-spaces, cylinders from singular preimages); methods that need a
bounded set (``vertices``, ``volume``, ``sample``, ``plot``) say so with a ``ValueError``.
Lower-dimensional ("flat") sets are represented with pairs of opposite rows and handled by
reducing to their affine hull.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _polytope_algebra as algebra
from . import _polytope_construction as construction
from . import _polytope_metric as metric
from . import _polytope_queries as queries
from . import _representation as rep
from ._checks import as_float_array
from .approximation import Approximation
from .memory import SetTooLargeError

if TYPE_CHECKING:
    from .ball import Ball
    from .union import PolytopeUnion

__all__ = ["Polytope", "SetTooLargeError", "convex_hull"]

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

    def __post_init__(self) -> None:
        construction.validate(self)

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
        return construction.raw(cls, A, b, approximation, vertices, **cache)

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
            row norms (``| ‖a_i‖ − 1 | ≤ 1e-9``); each failure is a ``ValueError`` naming the
            argument and row. ``False`` skips them (for hot loops whose rows are unit by
            construction); the shapes of ``A``, ``b`` and ``vertices`` are still checked.

        Returns
        -------
        Polytope
            Owning read-only copies of the arrays (the caller's arrays are not frozen).
        """
        return construction.from_normalized(cls, A, b, approximation, vertices, check=check)

    @classmethod
    def _from_rows(cls, A, b, approximation=Approximation.EXACT, vertices=None) -> Polytope:
        return construction.from_rows(cls, A, b, approximation, vertices)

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
    def _from_ccw(cls, V: np.ndarray, approximation: Approximation) -> Polytope:
        return construction.from_ccw(cls, V, approximation)

    @classmethod
    def full(cls, dim: int, approximation: Approximation = Approximation.EXACT) -> Polytope:
        """The whole space ``ℝ^dim`` (no rows).

        Parameters
        ----------
        dim : int
            The dimension.
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            The whole space.
        """
        return cls._raw(
            np.zeros((0, int(dim))), np.zeros(0), approximation, empty=False, bounded=False
        )

    @classmethod
    def empty(cls, dim: int, approximation: Approximation = Approximation.EXACT) -> Polytope:
        """The empty set in ``ℝ^dim`` (canonical rows ``x₁ ≤ −1, −x₁ ≤ −1``).

        Parameters
        ----------
        dim : int
            The dimension.
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            The empty set.
        """
        A, b = rep.empty_rows(int(dim))
        return cls._raw(A, b, approximation, np.empty((0, int(dim))))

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
        x = as_float_array(x, "point: x").reshape(-1)
        return cls.from_vertices(x.reshape(1, -1), approximation)

    def with_approximation(self, approximation: Approximation) -> Polytope:
        """The same set carrying another flag (shares arrays and cached data).

        Parameters
        ----------
        approximation : Approximation
            The new flag.

        Returns
        -------
        Polytope
            The same set with that flag.
        """
        return construction.with_approximation(self, approximation)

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

    def _check_dim(self, other: Any, what: str) -> None:
        if getattr(other, "dim", None) != self.dim:
            raise ValueError(
                f"{what}: dimension mismatch, {self.dim} vs {getattr(other, 'dim', other)!r}"
            )

    def is_empty(self) -> bool:
        """Whether the set is empty (to the tolerance of :mod:`.tolerance`)."""
        return queries.is_empty(self)

    def is_bounded(self) -> bool:
        """Whether the set is bounded (the empty set is bounded)."""
        return queries.is_bounded(self)

    def vertices(self) -> np.ndarray:
        """Vertices, shape ``(k, n)``; counter-clockwise in 2-D; ``(0, n)`` when empty.

        Raises
        ------
        ValueError
            If the set is unbounded.
        """
        return queries.vertices(self)

    def contains(self, points: Any) -> np.ndarray | bool:
        """Membership of points, batched: shape ``(n,)`` → bool, ``(..., n)`` → bool array.

        Parameters
        ----------
        points : array_like
            One point ``(n,)`` or a batch ``(..., n)``.

        Returns
        -------
        bool or numpy.ndarray
            Membership (to the slack of the tolerance policy), shape ``(...)``.

        Raises
        ------
        ValueError
            Wrong dimension or non-finite entries.
        """
        return queries.contains(self, points)

    def support(self, directions: Any) -> np.ndarray | float:
        """Support function ``h(d) = sup_{x∈P} d·x``, batched over rows of ``directions``.

        ``-inf`` for the empty set, ``+inf`` in unbounded directions. Exact (vertices in 2-D
        and for cached vertex sets, HiGHS otherwise).

        Parameters
        ----------
        directions : array_like
            One direction ``(n,)`` or a batch ``(k, n)``.

        Returns
        -------
        float or numpy.ndarray
            ``h(d)`` per direction.
        """
        return queries.support(self, directions)

    # -- binary operations ----------------------------------------------------------------------

    def intersect(self, other: Polytope | PolytopeUnion) -> Polytope | PolytopeUnion:
        """``P ∩ Q`` (exact; monotone in both). With a union, returns a union.

        Parameters
        ----------
        other : Polytope or PolytopeUnion
            The second set.

        Returns
        -------
        Polytope or PolytopeUnion
            The intersection (a union if ``other`` is one).

        Raises
        ------
        ValueError
            Wrong dimension or non-finite entries.
        """
        return algebra.intersect(self, other)

    def minkowski_sum(self, other: Polytope) -> Polytope:
        """``P ⊕ Q = {p + q}`` (exact; monotone in both).

        2-D: merge of edge sequences. Bounded n-D: hull of vertex sums (qhull). Unbounded:
        Fourier–Motzkin projection of the lifted set. A :class:`Ball` is not a polytope: use
        ``ball.outer_polytope(n)`` or ``ball.inner_polytope(n)`` explicitly.

        Parameters
        ----------
        other : Polytope
            The second summand.

        Returns
        -------
        Polytope
            The sum.

        Raises
        ------
        TypeError
            ``other`` is not a polytope.
        SetTooLargeError
            The n-D candidate points would exceed the dense-array cap.
        """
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

    def affine_image(self, M: Any, c: Any = None) -> Polytope:
        """``{M x + c : x ∈ P}`` for ``M`` of shape ``(k, n)`` (exact, singular maps included).

        Invertible square ``M``: rows ``A M⁻¹``. Bounded sets: hull of mapped vertices (a singular
        map gives a lower-dimensional image, stored with opposite row pairs). Unbounded sets:
        Fourier–Motzkin elimination of the kernel directions.

        Parameters
        ----------
        M : array_like
            ``(k, n)`` matrix.
        c : array_like, optional
            Offset (default 0).

        Returns
        -------
        Polytope
            The image.

        Raises
        ------
        ValueError
            Wrong dimension or non-finite entries.
        """
        return algebra.affine_image(self, M, c)

    def preimage(self, M: Any, c: Any = None) -> Polytope:
        """``{x : M x + c ∈ P}`` for ``M`` of shape ``(n, k)``: rows ``A M``, offsets ``b − A c``.

        Exact for any ``M``; a singular ``M`` gives an unbounded (cylindrical) set.

        Parameters
        ----------
        M : array_like
            ``(n, k)`` matrix.
        c : array_like, optional
            Offset (default 0).

        Returns
        -------
        Polytope
            The preimage (in ``ℝᵏ``).

        Raises
        ------
        ValueError
            Wrong dimension or non-finite entries.
        """
        return algebra.preimage(self, M, c)

    def translate(self, t: Any) -> Polytope:
        """``P + t`` (exact).

        Parameters
        ----------
        t : array_like
            The translation ``(n,)``.

        Returns
        -------
        Polytope
            ``P + t``.
        """
        return algebra.translate(self, t)

    def project(self, dims: Sequence[int]) -> Polytope:
        """Projection onto the coordinates ``dims`` (in that order); exact.

        Parameters
        ----------
        dims : sequence of int
            The coordinates kept, in that order.

        Returns
        -------
        Polytope
            The projection.

        Raises
        ------
        ValueError
            An index out of range or repeated.
        """
        return algebra.project(self, dims)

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

    def is_subset(self, other: Polytope | PolytopeUnion | Ball, strict: bool = False) -> bool:
        """``P ⊆ Q`` to tolerance; ``Q`` a :class:`Polytope`, :class:`PolytopeUnion` or Ball.

        For a union, parts of ``P`` outside ``Q`` thinner than ``10·ATOL·scale`` are ignored
        (``strict=True``: thinner than ``ATOL·scale``), see :meth:`difference`.

        Polytope: ``h_P(a_j) ≤ b_j`` for every row of ``Q``. Union: ``P`` minus the pieces is
        empty (exact for full-dimensional ``P``; lower-dimensional ``P`` is reduced to its
        affine hull first). Ball: every vertex of ``P`` is in the ball.

        Parameters
        ----------
        other : Polytope, PolytopeUnion or Ball
            The candidate superset.
        strict : bool
            For a union: ignore only slivers thinner than ``ATOL·scale``.

        Returns
        -------
        bool
            Whether ``P ⊆ other`` to tolerance.
        """
        return algebra.is_subset(self, other, strict)

    def equals(self, other: Polytope) -> bool:
        """Set equality to tolerance (mutual containment).

        Parameters
        ----------
        other : Polytope
            The second set.

        Returns
        -------
        bool
            Whether the sets are equal to tolerance.
        """
        return queries.equals(self, other)

    def difference(
        self, other: Polytope | PolytopeUnion, keep_thin: bool = False, *, _width: float = 10.0
    ) -> PolytopeUnion:
        """``cl(P \\ Q)`` as a union of polytopes with pairwise disjoint interiors.

        Pieces ``P ∩ {a_j x ≥ b_j} ∩ {a_i x ≤ b_i, i < j}`` over the irredundant rows of ``Q``
        that cut ``P``; pieces without interior (inradius-like width ``2·area/perimeter`` in 2-D,
        Chebyshev radius otherwise, below ``10·ATOL·scale``) are dropped. For full-dimensional
        ``P`` the result is the closure of ``P \\ Q`` up to such slivers (flag: ``P``'s, combined
        with ``Q``'s flipped); for lower-dimensional ``P`` it is computed in ``P``'s affine hull.
        With ``keep_thin=True`` every nonempty piece is kept: the result then covers
        ``P \\ Q`` with no tolerance loss (possibly plus lower-dimensional pieces on ``∂Q``), the
        sound side when the difference is subtracted again (union ⊖).

        Parameters
        ----------
        other : Polytope or PolytopeUnion
            The set removed.
        keep_thin : bool
            Keep pieces without interior (default: drop them).

        Returns
        -------
        PolytopeUnion
            Pieces with pairwise disjoint interiors.
        """
        return algebra.difference(self, other, keep_thin, _width=_width)

    def is_full_dimensional(self) -> bool:
        """Whether the set has nonempty interior."""
        return queries.has_interior(self)

    def chebyshev_ball(self) -> Ball:
        """The largest inscribed ball (Chebyshev center and radius; radius 0 for flat sets).

        Raises
        ------
        ValueError
            If the set is empty or unbounded (infinite radius).
        """
        return metric.chebyshev_ball(self)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Coordinate bounds ``(lo, hi)`` (may be infinite for unbounded sets; cached)."""
        return queries.bounds(self)

    def bounding_box(self) -> Polytope:
        """Smallest axis-aligned box containing the set (exact; keeps the flag)."""
        return queries.bounding_box(self)

    def remove_redundancy(self) -> Polytope:
        """The same set with an irredundant H-representation.

        2-D bounded: rows from the CCW vertex cycle. n-D bounded full-dimensional: the
        irredundant rows are the vertices of the dual hull ``{a_i / (b_i − a_i·c)}`` (qhull).
        Otherwise one LP per row.
        """
        return queries.remove_redundancy(self)

    def volume(self) -> float:
        """Lebesgue volume (area in 2-D); 0 for flat/empty sets, ``inf`` if unbounded (cached)."""
        return metric.volume(self)

    def sample(self, n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """``n`` independent uniform samples, by rejection in the bounding box.

        Parameters
        ----------
        n
            Number of points.
        rng
            A ``numpy.random.Generator`` or a seed.

        Raises
        ------
        ValueError
            For empty, unbounded or lower-dimensional sets (uniform measure undefined), or if the
            acceptance rate is below 1e-6.
        """
        return metric.sample(self, n, rng)

    def closest_point(self, points: Any) -> np.ndarray:
        """Euclidean projection onto the set, batched: ``(n,)`` → ``(n,)``, ``(k, n)`` → ``(k, n)``.

        2-D bounded: exact closed form (points inside are returned; otherwise the nearest of the
        projections on the edge segments). 1-D: clipping. Otherwise a QP (Clarabel through a
        cached parametrized cvxpy problem, built once per polytope).

        Parameters
        ----------
        points : array_like
            One point ``(n,)`` or a batch ``(..., n)``.

        Returns
        -------
        numpy.ndarray
            The projections, same shape as ``points``.

        Raises
        ------
        ValueError
            Empty set, or wrong dimension.
        """
        return metric.closest_point(self, points)

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Draw a bounded 2-D polytope on matplotlib axes (imported lazily); returns the patch.

        Keyword arguments go to :class:`matplotlib.patches.Polygon` (defaults: translucent face,
        edge drawn). Segments and points are drawn as lines/markers.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on (default: the current axes).
        **kwargs
            Passed to matplotlib.

        Returns
        -------
        matplotlib.artist.Artist
            The patch or line.

        Raises
        ------
        ValueError
            Not 2-D or unbounded.
        """
        from .plotting import plot_polytope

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
        raise ValueError("convex_hull: need at least one set")
    return sets[0].convex_hull(*sets[1:])
